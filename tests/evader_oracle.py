"""Brute-force B_ep and the evader's one-step turns against it (issue 14).

Shared by ``tests/test_avoidance.py`` and ``docs/studies/evader-turns/check.py``.
B_ep here is not computed by the cone formulas under test: it is the closest
approach of straight-line relative motion, on 3,600 sampled headings.
"""

from __future__ import annotations

import math

import numpy as np

from distswarm.avoidance.evader import AvoidingUnicycle, CollisionAvoidance, Navigator
from distswarm.geometry import wrap_angle

BETAS = np.linspace(-math.pi, math.pi, 3600, endpoint=False)


def blocked_brute_force(q_e, v_e, q_p, v_p, R):
    """B_ep on :data:`BETAS`: headings whose straight-line motion comes within ``R`` of a
    neighbour moving straight at its velocity, at some future time."""
    blocked = np.zeros(BETAS.shape, dtype=bool)
    for p, v in zip(q_p, v_p, strict=True):
        r = p - q_e
        w = v_e * np.column_stack([np.cos(BETAS), np.sin(BETAS)]) - v
        ww = np.einsum("ij,ij->i", w, w)
        t = np.maximum(np.where(ww > 0, (w @ r) / np.where(ww > 0, ww, 1.0), 0.0), 0.0)
        blocked |= np.linalg.norm(r[None, :] - w * t[:, None], axis=1) < R
    return blocked


def sweeps_through(blocked, start, turn):
    """Whether turning by ``turn`` from ``start`` passes a heading clearly inside the sampled
    set (it and both sampled neighbours blocked: boundaries are not decided by sampling)."""
    path = start + turn * np.linspace(0.0, 1.0, 600)[1:-1]
    j = np.round((wrap_angle(path) + math.pi) / (2 * math.pi) * BETAS.size).astype(int)
    j %= BETAS.size
    return bool(np.any(blocked[j] & blocked[(j + 1) % BETAS.size] & blocked[j - 1]))


def one_step_turns(seed: int, trials: int, **avoidance) -> tuple[int, int, int]:
    """``(turns, through, short_way_through)`` over ``trials`` random geometries.

    1-3 intruders within 6 R_pz on each axis and at least 1.5 R_pz away, at
    0.3-0.95 v_e; the evader's heading at least 1° outside B_ep of its own cone
    radius; gain 5, no turn-rate limit, Δt = 0.1. ``through``: the evader's turns
    that sweep through B_ep; ``short_way_through``: how many of the same turns
    would have, turned the short way ``wrap(target − φe)`` (the old law).
    """
    rng = np.random.default_rng(seed)
    v_e, dt = 1.0, 0.1
    turns = through = short_way = 0
    for _ in range(trials):
        k = int(rng.integers(1, 4))
        q_p = rng.uniform(-6, 6, (k, 2))
        if np.any(np.linalg.norm(q_p, axis=1) < 1.5):
            continue
        speed, psi = rng.uniform(0.3, 0.95, k) * v_e, rng.uniform(-math.pi, math.pi, k)
        v_p = np.column_stack([speed * np.cos(psi), speed * np.sin(psi)])
        av = CollisionAvoidance(R_pz=1.0, **avoidance)
        blocked = blocked_brute_force(np.zeros(2), v_e, q_p, v_p, 1.0 + av.margin)
        phi = float(rng.uniform(-math.pi, math.pi))
        if blocked.all() or blocked[np.abs(wrap_angle(BETAS - phi)) <= math.radians(1.0)].any():
            continue
        nav = Navigator(heading=float(rng.uniform(-math.pi, math.pi)))
        ev = AvoidingUnicycle(v_e, nav, av, gain=5.0)
        poses = np.vstack([[0.0, 0.0, phi], np.column_stack([q_p, psi])])
        vel = np.vstack([[v_e * math.cos(phi), v_e * math.sin(phi)], v_p])
        _, omega = ev.control(0, 0.0, poses, vel, dt, rng)
        if not ev.info["nu"] or omega == 0.0:
            continue
        turns += 1
        through += sweeps_through(blocked, phi, omega * dt)
        short_way += sweeps_through(blocked, phi, wrap_angle(ev.info["target"] - phi))
    return turns, through, short_way
