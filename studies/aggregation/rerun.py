"""The aggregation study rerun on the compiled continuous runner (issue 15), task by task
against the run of 2026-12-13/14 on the solve_ivp runner.

    python studies/aggregation/rerun.py

Reads ``results.parquet`` (this folder's run, 2026-12-16) and
``results-2026-12-14-solve_ivp.parquet`` (the earlier one, same spec and seeds) and prints
how many tasks agree on each column, the largest differences of the float ones, and
whether each cell's fraction of runs that keep connectivity lies in the earlier run's
95 % Clopper-Pearson interval.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import beta

HERE = Path(__file__).parent
EXACT = [
    "status",
    "converged",
    "connected_kept",
    "connectivity_losses",
    "edges",
    "edge_switches",
    "rigid",
]
FLOAT = ["final_potential", "min_distance", "time_to_converge", "final_time"]


def main() -> None:
    new = pd.read_parquet(HERE / "results.parquet")
    old = pd.read_parquet(HERE / "results-2026-12-14-solve_ivp.parquet")
    m = old.merge(new, on=["n", "s_over_r", "seed"], suffixes=("_old", "_new"))
    print(f"tasks: {len(old)} before, {len(new)} now, {len(m)} matched by (n, s/r, seed)")
    for c in EXACT:
        same = int((m[c + "_old"].astype(str) == m[c + "_new"].astype(str)).sum())
        print(f"{c}: equal in {same} of {len(m)}")
    for c in FLOAT:
        d = (m[c + "_old"] - m[c + "_new"]).abs()
        q = np.nanquantile(d, [0.5, 0.99, 1.0])
        print(f"{c}: |difference| median {q[0]:.2g}, 99th percentile {q[1]:.2g}, max {q[2]:.2g}")
    conv = m[m.converged_old]
    dt = conv.time_to_converge_new - conv.time_to_converge_old
    print(
        f"convergence time: later now in {(dt > 0).mean():.1%} of {len(conv)} converged runs,"
        f" relative |difference| max {(dt / conv.time_to_converge_old).abs().max():.2g}"
    )
    inside = 0
    cells = old.groupby(["n", "s_over_r"]).connected_kept.agg(["sum", "count"])
    now = new.groupby(["n", "s_over_r"]).connected_kept.mean()
    for (n, ratio), (k, total) in cells.iterrows():
        lo = beta.ppf(0.025, k, total - k + 1) if k > 0 else 0.0
        hi = beta.ppf(0.975, k + 1, total - k) if k < total else 1.0
        inside += bool(lo <= now[(n, ratio)] <= hi)
    print(f"connectivity kept: {inside} of {len(cells)} cells inside the earlier 95 % interval")


if __name__ == "__main__":
    main()
