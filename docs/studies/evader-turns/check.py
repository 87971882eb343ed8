"""The evader's safety filter checked from outside (issue 14): turns through B_ep, time inside.

Run from the repository root after installing distswarm:

    python docs/studies/evader-turns/check.py

1. One-step turns: 4,000 random geometries of ``tests/evader_oracle.py``
   (1-3 intruders within 6 R_pz on each axis and at least 1.5 R_pz away, at
   0.3-0.95 v_e; the evader's heading at least 1° outside B_ep; gain 5, no
   turn-rate limit, Δt = 0.1). B_ep by brute force: the closest approach of
   straight-line relative motion on 3,600 sampled headings, for the evader's
   own cone radius 1.05 R_pz. A turn counts as through B_ep when it sweeps a
   sampled heading blocked with both of its sampled neighbours.
2. Encounters: 150 runs of ``run_encounter`` (seeds 0-149, 1 + seed % 3
   intruders). At the start of every avoiding period: is the heading inside
   B_ep at R_pz and at 1.05 R_pz (``collision_headings``)? And the closest
   approach over the runs.
"""

import sys
from pathlib import Path

import numpy as np

from distswarm.avoidance.cone import collision_headings
from distswarm.sim.encounters import run_encounter
from distswarm.geometry import arc_contains
from distswarm.params import EncounterParams

# the brute-force B_ep and the one-step turns are the test suite's (one oracle)
sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "tests"))
from evader_oracle import one_step_turns


def inside_counts(res, R_pz=1.0, margin=0.05, v_e=1.0):
    """Avoiding records, and those with the heading inside B_ep at R_pz and inflated."""
    P, V, nu = res.poses, res.speed, res.info["nu"][:, 0]
    counts = np.zeros(3, int)
    for k in np.flatnonzero(nu > 0):
        q, phi, qp = P[k, 0, :2], P[k, 0, 2], P[k, 1:, :2]
        vp = V[k, 1:, None] * np.column_stack([np.cos(P[k, 1:, 2]), np.sin(P[k, 1:, 2])])
        d = np.hypot(*(qp - q).T)
        counts[0] += 1
        for c, R in ((1, R_pz), (2, R_pz * (1 + margin))):
            arcs = [] if np.any(d <= R) else collision_headings(q, v_e, qp, vp, R)
            counts[c] += bool(np.any(d <= R)) or (bool(arcs) and bool(arc_contains(arcs, phi)))
    return counts


def encounters(n=150):
    tot, closest = np.zeros(3, int), np.inf
    for seed in range(n):
        res = run_encounter(EncounterParams(intruders=1 + seed % 3, t_final=24.0), seed=seed)
        tot += inside_counts(res)
        P = res.poses
        closest = min(
            closest, float(np.hypot(*(P[:, 1:, :2] - P[:, :1, :2]).transpose(2, 0, 1)).min())
        )
    print(
        f"{n} encounters: {tot[0]} avoiding records; heading inside B_ep at R_pz "
        f"{tot[1] / tot[0]:.1%}, at 1.05 R_pz {tot[2] / tot[0]:.1%}; closest {closest:.3f} R_pz"
    )


if __name__ == "__main__":
    for kw in ({}, {"boundary": "current"}, {"policy": "random-side"}):
        n, c, _ = one_step_turns(0, 4000, **kw)
        print(f"one-step turns, {kw or 'deterministic, boundary=desired'}: {c} of {n} through B_ep")
    encounters()
