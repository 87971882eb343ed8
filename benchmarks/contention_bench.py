"""Benchmark: small-swarm runs on a quiet machine and with one core kept busy.

Run from the repository root after installing distswarm:

    python benchmarks/contention_bench.py [--reproduce]

Each case runs in a fresh process (a short warm-up run first, so Numba's
loading is not timed), quiet and then with another process spinning on one
core, and the table gives both wall times and their ratio. ``--reproduce`` also
times ``distswarm reproduce`` quiet and busy, twice each, the first of each pair
with an empty Numba cache (``NUMBA_CACHE_DIR`` set to a new folder), so compile
time is in it.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import subprocess
import sys
import tempfile
import time

CASES = [
    # (label, n, s/r, method, t_final)
    ("discrete, n = 12, s/r = 1.2", 12, 1.2, "discrete", 300.0),
    ("discrete, n = 30, s/r = 1.2", 30, 1.2, "discrete", 300.0),
    ("discrete, n = 100, s/r = 1.2", 100, 1.2, "discrete", 300.0),
    ("continuous, n = 12, s/r = 1.2", 12, 1.2, "continuous", 300.0),
    ("continuous, n = 30, s/r = 1.4", 30, 1.4, "continuous", 300.0),
    ("continuous, n = 100, s/r = 1.6", 100, 1.6, "continuous", 300.0),
]


def _case(n: int, ratio: float, method: str, t_final: float) -> None:
    import numpy as np

    import distswarm as ds

    agg = ds.Aggregation(r=1.0, s=ratio)
    x0 = ds.random_connected(n, r=1.0, s=ratio, rng=np.random.default_rng(0))
    ds.simulate(agg, x0, t_final=1.0, method=method, seed=0)  # warm-up: kernels loaded
    t0 = time.perf_counter()
    res = ds.simulate(agg, x0, t_final=t_final, method=method, seed=0)
    wall = time.perf_counter() - t0
    print(json.dumps({"wall": wall, "status": res.status, "steps": len(res.times)}))


def _burn(stop) -> None:
    while not stop.is_set():
        pass


class Busy:
    """One core kept busy by another process while the block runs."""

    def __enter__(self):
        self.stop = mp.Event()
        self.proc = mp.Process(target=_burn, args=(self.stop,), daemon=True)
        self.proc.start()
        time.sleep(0.5)
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.proc.join()


def run_case(case) -> float:
    _, n, ratio, method, t_final = case
    cmd = [sys.executable, __file__, "--case", str(n), str(ratio), method, str(t_final)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["wall"]


def run_reproduce(cache: str) -> float:
    with tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "distswarm", "reproduce", "--out", out],
            env=env,
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--reproduce", action="store_true", help="also time distswarm reproduce")
    ap.add_argument("--case", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        n, ratio, method, t_final = args.case
        _case(int(n), float(ratio), method, float(t_final))
        return
    import distswarm

    rows = []
    for case in CASES:
        quiet = run_case(case)
        with Busy():
            busy = run_case(case)
        rows.append((case[0], quiet, busy))
    print(
        f"distswarm {distswarm.__version__}, Python {platform.python_version()}, "
        f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}; busy = another process "
        f"spinning on one core\n"
    )
    print("| `simulate` | quiet (s) | busy (s) | busy / quiet |")
    print("| --- | --- | --- | --- |")
    for label, q, b in rows:
        print(f"| {label} | {q:.2f} | {b:.2f} | {b / q:.2f} |")
    if args.reproduce:
        print("\n| `distswarm reproduce` | first run, empty Numba cache (s) | second run (s) |")
        print("| --- | --- | --- |")
        for label in ("quiet", "busy"):
            with tempfile.TemporaryDirectory() as cache:
                if label == "busy":
                    with Busy():
                        t1, t2 = run_reproduce(cache), run_reproduce(cache)
                else:
                    t1, t2 = run_reproduce(cache), run_reproduce(cache)
            print(f"| {label} | {t1:.0f} | {t2:.0f} |")


if __name__ == "__main__":
    main()
