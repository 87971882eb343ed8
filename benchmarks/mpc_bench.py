"""MPC solve time per control period for the forcing manoeuvre (thesis Fig. 3.9-3.10).

Runs the forcing scenario with the nonlinear MPC (IPOPT) and the LTV MPC (one
linearisation per solve along the shifted previous solution; its QP by
qpOASES and by OSQP), for a few horizons, and prints a Markdown table: the
first solve (cold start: the problem is built and the solver starts from
nothing) apart, then over every later period the mean, 99th percentile and
worst solve time, the real-time factor (mean / control period), whether the
worst is under the control period, failed solves, and how well φ_T was held
over the last 10 s.

    python benchmarks/mpc_bench.py [--horizons 10 20 40] [--t-final 30]
"""

from __future__ import annotations

import argparse
import platform

import casadi
import numpy as np

from distswarm import __version__
from distswarm.params import HijackParams
from distswarm.sim.hijack import hijack_metrics, run_hijack


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", type=int, nargs="+", default=[10, 20, 40])
    ap.add_argument("--t-final", type=float, default=30.0)
    ap.add_argument("--dt", type=float, default=0.1)
    a = ap.parse_args()
    print(
        f"distswarm {__version__}, casadi {casadi.__version__}, "
        f"Python {platform.python_version()}, {platform.machine()}; "
        f"control period {1e3 * a.dt:.0f} ms, {a.t_final:g} s per run\n"
    )
    print(
        "| MPC | N | solves | cold start (ms) | mean (ms) | p99 (ms) | worst (ms) "
        "| worst < Δt | real-time factor | failed | max abs(φ_e − φ_T), last 10 s |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for method, qp, label in (
        ("nlp", "osqp", "nonlinear (IPOPT)"),
        ("ltv", "qpoases", "LTV (qpOASES)"),
        ("ltv", "osqp", "LTV (OSQP)"),
    ):
        for N in a.horizons:
            res = run_hijack(
                HijackParams(method=method, qp_solver=qp, horizon=N, t_final=a.t_final, dt=a.dt)
            )
            m = hijack_metrics(res, tolerance=0.02, hold=10.0)
            st = res.info["solve_time"][:-1, 1] * 1e3
            warm = st[1:]  # after the first period
            print(
                f"| {label} | {N} | {st.size} | {st[0]:.0f} | {warm.mean():.1f} | "
                f"{np.percentile(warm, 99):.1f} | {warm.max():.1f} | "
                f"{'yes' if warm.max() < 1e3 * a.dt else 'no'} | "
                f"{warm.mean() / (1e3 * a.dt):.2f} | "
                f"{m['failed_solves']} | {m['max_heading_error_hold']:.1e} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
