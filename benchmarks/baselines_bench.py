"""Benchmark: the Ch. 2 baselines' compiled paths against their references.

Run from the repository root after installing distswarm:

    python benchmarks/baselines_bench.py [--max-n 1000000]

Vicsek's step (the periodic cell list against the naive O(N²) loop, at density 4)
and Olfati-Saber's control (the cell-list edges and compiled edge kernel against the
dense O(n²) reference), each the best of a few calls after a warm-up (compilation
not timed). Prints a Markdown table and writes ``benchmarks/baselines.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numpy as np


def _best(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-n", type=int, default=1_000_000)
    args = ap.parse_args()
    from distswarm.behaviors.flocking import Flocking
    from distswarm.behaviors.vicsek import vicsek_step
    from distswarm.params import FlockingParams

    rows = []
    for n in (10**3, 10**4, 10**5, 10**6):
        if n > args.max_n:
            break
        rng = np.random.default_rng(0)
        box = math.sqrt(n / 4.0)
        x = rng.uniform(0, box, size=(n, 2))
        th = rng.uniform(-np.pi, np.pi, n)
        rep = 5 if n < 10**6 else 3
        for backend in ("numba", "reference"):
            if backend == "reference" and n > 10**4:
                continue
            t = _best(
                lambda b=backend: vicsek_step(
                    x,
                    th,
                    box=box,
                    radius=1.0,
                    speed=0.03,
                    eta=1.0,
                    rng=np.random.default_rng(1),
                    backend=b,
                ),
                rep if backend == "numba" else 1,
            )
            rows.append(("vicsek step", backend, n, t, n / t))
    law = Flocking.from_params(FlockingParams(d=1.0))
    for n in (10**3, 10**4, 10**5):
        if n > args.max_n:
            break
        rng = np.random.default_rng(0)
        side = math.sqrt(n / 2.0)  # about 2 agents per unit area, ~8 within r = 1.2
        q = rng.uniform(0, side, size=(n, 2))
        p = rng.normal(size=(n, 2))
        g = (q.mean(axis=0), np.zeros(2))
        t = _best(lambda: law.control(q, p, g), 5)
        rows.append(("flocking control", "numba", n, t, n / t))
        if n <= 3000:
            t = _best(lambda: law.control_reference(q, p, g), 1)
            rows.append(("flocking control", "reference", n, t, n / t))
    print("| what | path | n | seconds a call | agents per second |")
    print("| --- | --- | ---: | ---: | ---: |")
    for what, path, n, t, rate in rows:
        print(f"| {what} | {path} | {n:,} | {t:.4g} | {rate:.3g} |")
    out = {
        "machine": platform.platform(),
        "rows": [dict(what=w, path=p, n=n, seconds=t, rate=r) for w, p, n, t, r in rows],
    }
    Path("benchmarks/baselines.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
