"""Benchmark: the continuous runner, compiled against solve_ivp (issue 15, item 4).

Run from the repository root after installing distswarm:

    python benchmarks/continuous_bench.py [--seeds 1 0 2] [--n 100] [--ratio 1.6]

For each start ``random_connected(n, r=1, s=ratio, rng=default_rng(seed))``, one
``simulate(method="continuous", t_final=300, dt=0.25, tol=1e-5)`` (the built-in
aggregation study's settings) on the compiled path and one on the solve_ivp path (the
same runner with the dispatch finding no compiled path: SciPy's DOP853 restarted at each
switch, the compiled field), each after a short warm-up run in the same process. The
table gives both wall times, the switches, the kernel's step counts, whether the events
are the same, and how far the two paths' recorded positions are apart.
"""

from __future__ import annotations

import argparse
import platform
import time


def run(n: int, ratio: float, seed: int) -> dict:
    import numpy as np

    import distswarm as ds
    from distswarm.sim import _ode
    from distswarm.sim import runner as R

    agg = ds.Aggregation(r=1.0, s=ratio)
    x0 = ds.random_connected(n, r=1.0, s=ratio, rng=np.random.default_rng(seed))
    kw = dict(t_final=300.0, dt=0.25, tol=1e-5)
    ds.simulate(agg, x0[:6], t_final=1.0)  # warm-up: kernels loaded
    stats = np.zeros(4, np.int64)
    found = _ode.segments

    def counted(behavior, solver):
        f = found(behavior, solver)
        return None if f is None else (lambda *a: f(*a, stats=stats))

    R.segments = counted
    t0 = time.perf_counter()
    a = ds.simulate(agg, x0, **kw)
    compiled = time.perf_counter() - t0
    R.segments = lambda *_: None
    t0 = time.perf_counter()
    b = ds.simulate(agg, x0, **kw)
    reference = time.perf_counter() - t0
    R.segments = found
    same = [(e.kind, e.i, e.j) for e in a.events] == [(e.kind, e.i, e.j) for e in b.events]
    k = min(a.times.size, b.times.size) - 1
    return {
        "seed": seed,
        "status": a.status.value,
        "switches": sum(e.kind.value in ("edge_born", "edge_lost") for e in a.events),
        "compiled_s": compiled,
        "solve_ivp_s": reference,
        "speedup": reference / compiled,
        "steps": int(stats[0]),
        "rejected": int(stats[1]),
        "roots": int(stats[2]),
        "root_evals": int(stats[3]),
        "same_events": same,
        "path_gap": float(np.abs(a.positions[:k] - b.positions[:k]).max()),
        "final_gap": float(np.abs(a.positions[-1] - b.positions[-1]).max()),
        "stop_gap": float(abs(a.times[-1] - b.times[-1])),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 0, 2])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--ratio", type=float, default=1.6)
    args = ap.parse_args()
    import distswarm

    print(f"# distswarm {distswarm.__version__}, Python {platform.python_version()}")
    print(f"# n = {args.n}, s/r = {args.ratio}, t_final = 300, dt = 0.25, tol = 1e-5\n")
    cols = (
        "seed status switches compiled_s solve_ivp_s speedup steps rejected roots "
        "root_evals same_events path_gap final_gap stop_gap"
    ).split()
    print("| " + " | ".join(cols) + " |")
    print("|" + " --- |" * len(cols))
    for seed in args.seeds:
        row = run(args.n, args.ratio, seed)
        cells = [f"{row[c]:.3g}" if isinstance(row[c], float) else str(row[c]) for c in cols]
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
