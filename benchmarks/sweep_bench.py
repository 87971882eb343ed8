"""Benchmark: the same sweep serially, on the default LocalCluster and on a running scheduler.

Run from the repository root after installing distswarm:

    python benchmarks/sweep_bench.py [--replicas 32] [--workers 2] [--threads-per-worker 1]

The sweep is 32 aggregation tasks (n = 25, s/r = 1.4, continuous time, t = 300).
Modes: ``serial`` (in this process), ``local`` (the default LocalCluster, its
start-up included) and ``scheduler`` (a ``dask scheduler`` and ``--workers``
``dask worker`` processes started by this script, with one thread each; their
start-up is not included, as with a user's running cluster). Each mode runs in
a fresh process. Prints a Markdown table (wall time, tasks per second, speed-up
over serial) and checks that every mode produced the same table.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time

import pandas as pd

OMP_WAIT_POLICY = os.environ.get("OMP_WAIT_POLICY")  # before distswarm.kernels sets its default

import distswarm  # noqa: E402

SPEC = {
    "task": "aggregation",
    "grid": {"n": [25]},
    # tol: the task default when the tables below were measured (now 1e-6, distswarm.params)
    "fixed": {"s_over_r": 1.4, "method": "continuous", "t_final": 300.0, "tol": 1e-5},
    "seed": 2026,
}


def _one(mode: str, out: str, replicas: int, workers: int, threads: int, scheduler: str | None):
    """Run one mode in this (fresh) process; print its wall time as JSON."""
    from distswarm.experiments import SweepSpec, sweep

    spec = SweepSpec(**SPEC, replicas=replicas)
    t0 = time.perf_counter()
    sweep(
        spec,
        out,
        mode=mode,
        workers=workers if mode == "local" else None,
        scheduler=scheduler,
        threads_per_worker=threads,
    )
    print(json.dumps({"wall": time.perf_counter() - t0}))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cluster(workers: int):
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    scheduler = [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1"]
    procs = [subprocess.Popen([*scheduler, "--port", str(port), "--no-dashboard"], **quiet)]
    for _ in range(workers):
        procs.append(subprocess.Popen([*worker, "--no-dashboard", "--host", "127.0.0.1"], **quiet))
    from dask.distributed import Client

    with Client(addr, timeout=60) as c:
        c.wait_for_workers(workers, timeout=120)
    return addr, procs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--replicas", type=int, default=32)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--threads-per-worker", type=int, default=1)
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        mode, out, sched = args.one
        _one(mode, out, args.replicas, args.workers, args.threads_per_worker,
             None if sched == "-" else sched)  # fmt: skip
        return
    rows, tables = [], {}
    for mode in ("serial", "local", "scheduler"):
        procs: list = []
        sched = "-"
        if mode == "scheduler":
            sched, procs = _cluster(args.workers)
        try:
            with tempfile.TemporaryDirectory() as d:
                cmd = [sys.executable, __file__, "--replicas", str(args.replicas), "--workers",
                       str(args.workers), "--threads-per-worker", str(args.threads_per_worker),
                       "--one", mode, d, sched]  # fmt: skip
                res = subprocess.run(cmd, capture_output=True, text=True, check=True)
                wall = json.loads(res.stdout.strip().splitlines()[-1])["wall"]
                tables[mode] = pd.read_parquet(os.path.join(d, "results.parquet"))
        finally:
            for p in procs:
                p.kill()
                p.wait()
        rows.append((mode, wall))
    for mode in ("local", "scheduler"):
        pd.testing.assert_frame_equal(tables["serial"], tables[mode])
    n = args.replicas
    print(
        f"distswarm {distswarm.__version__}, Python {platform.python_version()}, "
        f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}; {n} aggregation tasks "
        f"(n = 25, s/r = 1.4, continuous time, t = 300), threads per worker "
        f"{args.threads_per_worker}, OMP_WAIT_POLICY={OMP_WAIT_POLICY or 'unset, so PASSIVE'}\n"
    )
    print("| mode | workers | wall time (s) | tasks/s | speed-up |")
    print("| --- | --- | --- | --- | --- |")
    base = rows[0][1]
    for mode, wall in rows:
        w = 1 if mode == "serial" else args.workers
        print(f"| {mode} | {w} | {wall:.1f} | {n / wall:.2f} | {base / wall:.2f} |")
    print("\nall modes gave the same table")


if __name__ == "__main__":
    main()
