"""Benchmark: the same sweep serially and on a 2-worker LocalCluster.

Run from the repository root after installing distswarm:

    python benchmarks/sweep_bench.py [--replicas 20] [--workers 2]

Prints a Markdown table (wall time, tasks per second, speed-up) and checks
that both modes produced the same table.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

import pandas as pd

import distswarm
from distswarm.experiments import SweepSpec, sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--replicas", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    spec = SweepSpec(
        task="aggregation",
        grid={"s_over_r": [1.2, 1.5], "n": [25, 50]},
        replicas=args.replicas,
        seed=1,
        fixed={"tol": 1e-5},
    )
    n = len(spec.tasks())
    rows, tables = [], {}
    for mode in ("serial", "local"):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            out = sweep(spec, d, mode=mode, workers=args.workers if mode == "local" else None)
            wall = time.perf_counter() - t0
            tables[mode] = out.table
        rows.append((mode, wall))
    pd.testing.assert_frame_equal(tables["serial"], tables["local"])
    print(
        f"distswarm {distswarm.__version__}, Python {platform.python_version()}, "
        f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}; {n} aggregation tasks "
        f"(n in {{25, 50}}, s/r in {{1.2, 1.5}}, continuous time, tol 1e-5)\n"
    )
    print("| mode | workers | wall time (s) | tasks/s | speed-up |")
    print("| --- | --- | --- | --- | --- |")
    base = rows[0][1]
    for mode, wall in rows:
        w = 1 if mode == "serial" else args.workers
        print(f"| {mode} | {w} | {wall:.1f} | {n / wall:.2f} | {base / wall:.2f} |")
    print("\nboth modes gave the same table")


if __name__ == "__main__":
    main()
