"""The evader's safety filter checked from outside (issue 14): turns through B_ep, time inside.

Run from the repository root after installing distswarm:

    python docs/studies/evader-turns/check.py

1. One-step turns: 4,000 random geometries (1-3 intruders within 6 R_pz on each
   axis and at least 1.5 R_pz away, at 0.3-0.95 v_e; the evader's heading at
   least 1° outside B_ep; gain 5, no turn-rate limit, Δt = 0.1). B_ep by brute
   force: the closest approach of straight-line relative motion on 3,600
   sampled headings, for the evader's own cone radius 1.05 R_pz. A turn counts
   as through B_ep when it sweeps a sampled heading blocked with both of its
   sampled neighbours.
2. Encounters: 150 runs of ``run_encounter`` (seeds 0-149, 1 + seed % 3
   intruders). At the start of every avoiding period: is the heading inside
   B_ep at R_pz and at 1.05 R_pz (``collision_headings``)? And the closest
   approach over the runs.
"""

import math

import numpy as np

from distswarm.avoidance.cone import collision_headings
from distswarm.avoidance.encounters import run_encounter
from distswarm.avoidance.evader import AvoidingUnicycle, CollisionAvoidance, Navigator
from distswarm.geometry import arc_contains, wrap_angle

BETAS = np.linspace(-math.pi, math.pi, 3600, endpoint=False)


def blocked_brute_force(q_e, v_e, qp, vp, R):
    """B_ep on the sampled headings: closest approach of straight-line motion below R."""
    blocked = np.zeros(BETAS.shape, bool)
    for p, v in zip(qp, vp, strict=True):
        r = p - q_e
        w = v_e * np.column_stack([np.cos(BETAS), np.sin(BETAS)]) - v
        ww = (w * w).sum(1)
        t = np.maximum(np.where(ww > 0, (w @ r) / np.where(ww > 0, ww, 1), 0.0), 0.0)
        blocked |= np.linalg.norm(r[None, :] - w * t[:, None], axis=1) < R
    return blocked


def turns(trials=4000, seed=0, **avoidance):
    """``(turns, through)``: one-step turns of the evader, and those through B_ep."""
    rng = np.random.default_rng(seed)
    v_e, dt = 1.0, 0.1
    n = through = 0
    for _ in range(trials):
        k = int(rng.integers(1, 4))
        qp = rng.uniform(-6, 6, (k, 2))
        if np.any(np.linalg.norm(qp, axis=1) < 1.5):
            continue
        sp, hp = rng.uniform(0.3, 0.95, k) * v_e, rng.uniform(-math.pi, math.pi, k)
        vp = np.column_stack([sp * np.cos(hp), sp * np.sin(hp)])
        av = CollisionAvoidance(R_pz=1.0, **avoidance)
        blocked = blocked_brute_force(np.zeros(2), v_e, qp, vp, 1.0 + av.margin)
        phi = float(rng.uniform(-math.pi, math.pi))
        if blocked.all() or blocked[np.abs(wrap_angle(BETAS - phi)) <= math.radians(1)].any():
            continue
        ev = AvoidingUnicycle(v_e, Navigator(heading=float(rng.uniform(-math.pi, math.pi))), av,
                              gain=5.0)  # fmt: skip
        poses = np.vstack([[0.0, 0.0, phi], np.column_stack([qp, hp])])
        vel = np.vstack([[v_e * math.cos(phi), v_e * math.sin(phi)], vp])
        _, om = ev.control(0, 0.0, poses, vel, dt, rng)
        if not ev.info["nu"] or om == 0:
            continue
        n += 1
        path = phi + om * dt * np.linspace(0, 1, 400)[1:-1]
        j = np.round((wrap_angle(path) + math.pi) / (2 * math.pi) * BETAS.size).astype(int)
        j %= BETAS.size
        through += bool(np.any(blocked[j] & blocked[(j + 1) % BETAS.size] & blocked[j - 1]))
    return n, through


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
        res = run_encounter(seed=seed, intruders=1 + seed % 3)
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
        n, c = turns(**kw)
        print(f"one-step turns, {kw or 'deterministic, boundary=desired'}: {c} of {n} through B_ep")
    encounters()
