"""Benchmark: each compiled kernel's serial and parallel build, by work size.

Run from the repository root after installing distswarm:

    python benchmarks/threads_bench.py [--busy] [--sizes 1000 10000 ...]

For each swarm size n (uniform, mean degree about 6 at s = 1.5) one pipeline runs
once with every kernel's arguments captured: ``cell_edges`` and ``cell_field``
(what ``simulate`` calls), ``fused_field`` on a hashed grid, and a
``CellSwarm`` Euler step and record (what ``simulate_large`` calls). Then each
kernel is timed on fresh copies of its arguments, alternating the two builds,
and the mean per call is reported, with the speed-up of the parallel build (the
mean, not the median: a thread preempted now and then is what a busy machine
costs, and the median hides it).
``--busy`` keeps one core busy with another process throughout (a CPU-bound
loop), as a sweep worker or any other program would. The thresholds in
``distswarm._kernels.PARALLEL_MIN`` are read off these tables: the size from
which the parallel build is faster on a quiet machine.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import time

import numba
import numpy as np
from contention_bench import Busy  # the same busy core (this folder is on sys.path)

import distswarm
from distswarm import _kernels as K


def capture(n: int, rng) -> dict:
    """Each kernel's arguments (copied) from its first call in the pipelines at size n
    (``_cells`` twice: the Euler step and the record statistics)."""
    s, r = 1.5, 1.0
    x = rng.uniform(0.0, np.sqrt(n * np.pi * s**2 / 6.0), size=(n, 2))
    seen: dict = {}
    for k, args in K._every_kernel_call(x, s, r):
        seen.setdefault("_cells/stats" if k.name == "_cells" and args[8] else k.name, (k, args))
    return seen


def time_build(fn, args, budget=0.25, min_reps=5, max_reps=2000):
    times = []
    t_end = time.perf_counter() + budget
    while len(times) < min_reps or (time.perf_counter() < t_end and len(times) < max_reps):
        a = [v.copy() if isinstance(v, np.ndarray) else v for v in args]
        t0 = time.perf_counter()
        fn(*a)
        times.append(time.perf_counter() - t0)
    return float(np.mean(times))  # the mean: a thread preempted now and then counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=[1000, 3000, 10_000, 30_000, 100_000, 300_000, 1_000_000],
    )
    ap.add_argument("--busy", action="store_true", help="keep one core busy meanwhile")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    capture(2000, rng)  # compile what the pipelines call
    results: dict = {}
    with Busy() if args.busy else contextlib.nullcontext():
        for n in args.sizes:
            for name, (k, a) in capture(n, rng).items():
                k.serial(*[v.copy() if isinstance(v, np.ndarray) else v for v in a])
                k.parallel(*[v.copy() if isinstance(v, np.ndarray) else v for v in a])
                ts = tp = np.inf
                for _ in range(2):  # alternate, keep the better of two tries each
                    ts = min(ts, time_build(k.serial, a))
                    tp = min(tp, time_build(k.parallel, a))
                results.setdefault(name, []).append((n, k.size(*a), ts, tp))
    print(
        f"distswarm {distswarm.__version__}, Python {platform.python_version()}, Numba "
        f"{numba.__version__} ({numba.threading_layer()} layer, {numba.get_num_threads()} "
        f"threads, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', 'unset')}), "
        f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}, "
        f"{'one core busy' if args.busy else 'quiet'}\n"
    )
    print("mean time per call, serial / parallel build (µs), and parallel speed-up\n")
    print("| kernel | work | " + " | ".join(f"n = {n:,}" for n in args.sizes) + " |")
    print("| --- | --- |" + " --- |" * len(args.sizes))
    for name, rows in sorted(results.items()):
        cells = [f"{ts * 1e6:.0f} / {tp * 1e6:.0f} ({ts / tp:.2f}×)" for _, _, ts, tp in rows]
        work = "m" if name == "_edge_field" else ("buckets" if name == "_offsets" else "n")
        print(f"| `{name}` | {work} | " + " | ".join(cells) + " |")
    print("\nwork size at each n (edges for `_edge_field`, buckets for `_offsets`):")
    for name in ("_edge_field", "_offsets"):
        if name in results:
            print(f"- `{name}`: " + ", ".join(f"{w:,}" for _, w, _, _ in results[name]))


if __name__ == "__main__":
    main()
