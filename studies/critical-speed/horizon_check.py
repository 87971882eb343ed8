"""Horizon check of the critical-speed study.

The first 6 seeds of the point n = 12, s/r = 1.2, bisected as in the study with
its horizon t = 200 and again with t = 1000; writes horizon_check.json beside
this file as [{"replica": k, "200.0": [lo, hi, steady], "1000.0": [...]}, ...].

    python studies/critical-speed/horizon_check.py
"""

import json
from pathlib import Path

import numpy as np

from distswarm.behaviors import choose_leader
from distswarm.experiments.studies import study_spec
from distswarm.sim.leader import aggregated_start, critical_speed


def main():
    tasks = [
        t
        for t in study_spec("critical-speed").tasks()
        if t.params["n"] == 12 and t.params["s_over_r"] == 1.2
    ][:6]
    out = []
    for t in tasks:  # the same start and leader as the study's task
        rng = np.random.default_rng(t.seed)
        x0, _ = aggregated_start(12, r=1.0, s=1.2, rng=rng)
        ell = choose_leader(x0, s=1.2, rule="random", rng=rng)
        row = {"replica": t.replica}
        for horizon in (200.0, 1000.0):
            c = critical_speed(
                x0, r=1.0, s=1.2, leader=ell, t_final=horizon, tol=1e-5, rel_tol=0.05
            )
            row[str(horizon)] = [c["critical_speed"], c["upper"], c["steady"]]
        out.append(row)
        print(row, flush=True)
    (Path(__file__).parent / "horizon_check.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
