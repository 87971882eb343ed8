"""
A Monte Carlo sweep on Dask
===========================

A Monte Carlo sweep of the aggregation protocol over s/r, on Dask, and its table in pandas.

``mode="local"`` (the default) starts a Dask LocalCluster with a worker a core; ``"serial"``
runs in this process. The sweep folder resumes: run it again and only missing tasks run.

Run:  python examples/04_sweep.py [serial|local]   (writes ./sweep/)
"""

import sys

from distswarm.experiments import SweepSpec, summarize, sweep

spec = SweepSpec(
    task="aggregation",
    grid={"s_over_r": [1.2, 1.5], "n": [6, 10]},
    fixed={"t_final": 60.0},
    replicas=4,
    seed=7,
    name="example",
)
if __name__ == "__main__":
    mode = sys.argv[1] if len(sys.argv) > 1 else "local"
    out = sweep(spec, "sweep", mode=mode, workers=2 if mode == "local" else None)
    print(f"{out.ran} tasks ran, {out.failed} failed; table in {out.out}/results.parquet")
    table = out.table
    print(table[["n", "s_over_r", "seed", "edges", "connected_kept"]].head())
    stats = summarize(table, ["n", "s_over_r"], {"connected_kept": "boolean", "edges": "float"})
    print(stats[["n", "s_over_r", "connected_kept_frac", "edges_mean"]])
