"""Brute-force B_ep and the evader's one-step turns against it (issue 14).

Shared by ``tests/test_avoidance.py`` and ``studies/evader-turns/check.py``.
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
    return _blocked_at(q_e, v_e, q_p, v_p, R, np.arange(BETAS.size))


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


def heading_blocked(q_e, v_e, q_p, v_p, R, beta) -> bool:
    """Whether one heading is in B_ep: its straight-line closest approach (eqs. 3.5-3.7, by
    hand) comes within ``R`` of a neighbour."""
    w = v_e * np.array([math.cos(beta), math.sin(beta)]) - v_p  # (k, 2)
    r = q_p - q_e
    ww = np.einsum("ij,ij->i", w, w)
    t = np.maximum(np.where(ww > 0, np.einsum("ij,ij->i", w, r) / np.where(ww > 0, ww, 1.0), 0), 0)
    return bool(np.any(np.linalg.norm(r - w * t[:, None], axis=1) < R))


def _blocked_at(q_e, v_e, q_p, v_p, R, idx):
    """:func:`blocked_brute_force` on the sampled headings ``BETAS[idx]`` only."""
    b = BETAS[idx]
    blocked = np.zeros(b.shape, dtype=bool)
    for p, v in zip(q_p, v_p, strict=True):
        r = p - q_e
        w = v_e * np.column_stack([np.cos(b), np.sin(b)]) - v
        ww = np.einsum("ij,ij->i", w, w)
        t = np.maximum(np.where(ww > 0, (w @ r) / np.where(ww > 0, ww, 1.0), 0.0), 0.0)
        blocked |= np.linalg.norm(r[None, :] - w * t[:, None], axis=1) < R
    return blocked


def turn_through(q_e, v_e, q_p, v_p, R, start, turn, inside) -> bool:
    """Whether turning by ``turn`` from ``start`` passes a sampled heading clearly inside B_ep
    (it and both sampled neighbours blocked, as :func:`sweeps_through`); for a heading that
    starts ``inside`` B_ep, after its path is first clearly out of it (an escape that crosses
    B_ep again). B_ep by brute force on the headings the path passes only."""
    path = start + turn * np.linspace(0.0, 1.0, 600)[1:-1]
    j = np.round((wrap_angle(path) + math.pi) / (2 * math.pi) * BETAS.size).astype(int)
    j %= BETAS.size
    need, inv = np.unique(
        np.concatenate([j, (j + 1) % BETAS.size, (j - 1) % BETAS.size]), return_inverse=True
    )
    got = _blocked_at(q_e, v_e, q_p, v_p, R, need)[inv].reshape(3, -1)
    clear = got[0] & got[1] & got[2]
    if not inside:
        return bool(np.any(clear))
    out = np.flatnonzero(~(got[0] | got[1] | got[2]))  # clearly out
    return bool(out.size and np.any(clear[out[0] :]))


def mixed_traffic(rng, ctrls, speeds):
    """Make some intruders of an encounter turn and some change speed: each is kept straight,
    turns at a constant rate in ±0.3 rad/s, or is :class:`Wandering` (drawn 0, 1, 2)."""
    from distswarm.avoidance.evader import ConstantVelocity

    kinds = rng.integers(0, 3, len(ctrls) - 1)
    for j, kind in enumerate(kinds, start=1):
        if kind == 1:
            ctrls[j] = ConstantVelocity(speeds[j], omega=float(rng.uniform(-0.3, 0.3)))
        elif kind == 2:
            ctrls[j] = Wandering(speeds[j], rng=rng)
    return kinds


class Wandering:
    """Test traffic that turns and changes speed: every ``every`` periods it draws a turn
    rate in ``[−omega, omega]`` and a speed in ``[lo, hi]`` (non-reactive, like an intruder
    that does not see the evader)."""

    def __init__(self, speed, *, rng, omega=0.4, lo=0.3, hi=1.0, every=10):
        self.rng, self.omega_max, self.lo, self.hi, self.every = rng, omega, lo, hi, every
        self.speed, self.omega, self.k = float(speed), 0.0, 0
        self.info, self.events, self.done, self.limits = {}, [], True, None

    def control(self, i, t, poses, velocities, dt, rng):
        self.k += 1
        if self.k % self.every == 0:
            self.omega = float(self.rng.uniform(-self.omega_max, self.omega_max))
            self.speed = float(self.rng.uniform(self.lo, self.hi))
        return self.speed, self.omega


def encounter_steps(res, R, *, v_e=1.0, dt=0.1) -> dict:
    """Every period of an encounter run (evader agent 0) against brute-force B_ep at ``R``.

    ``turns``: periods in which the evader turned; ``through``: those whose turn swept a
    heading clearly inside B_ep (for a heading already inside, after leaving its arc);
    ``avoiding``: records with ν = 1; ``inside``: those with the heading inside B_ep (or
    within ``R`` of someone); ``inside_late``: the same after the first period of each
    avoiding stretch; ``avoiding_late`` the records they are counted over.
    """
    P, V, nu = res.poses, res.speed, res.info["nu"][:, 0]
    out = dict(turns=0, through=0, avoiding=0, inside=0, inside_late=0, avoiding_late=0)
    for k in range(len(res.times) - 1):
        q, phi, qp = P[k, 0, :2], float(P[k, 0, 2]), P[k, 1:, :2]
        # what the evader measures at k: the speeds held over the last period
        vp = V[max(k - 1, 0), 1:, None] * np.column_stack(
            [np.cos(P[k, 1:, 2]), np.sin(P[k, 1:, 2])]
        )
        near = bool(np.any(np.hypot(*(qp - q).T) <= R))
        inside = near or heading_blocked(q, v_e, qp, vp, R, phi)
        if nu[k] > 0:
            out["avoiding"] += 1
            out["inside"] += inside
            if k > 0 and nu[k - 1] > 0:
                out["avoiding_late"] += 1
                out["inside_late"] += inside
        turn = float(res.turn_rate[k, 0]) * dt
        if turn == 0.0 or near:
            continue
        out["turns"] += 1
        out["through"] += turn_through(q, v_e, qp, vp, R, phi, turn, inside)
    return out


#: the nine guard-set starts of issue 14: (distance / R_pz, relative heading / rad)
NINE_STARTS = [(d, h) for d in (2.0, 3.0, 4.0) for h in (2.3, 2.64, 3.0)]


def nine_start_params(ratio, d, h):
    """One of the nine starts at pursuer top speed ``ratio`` v_e: LTV forcing, N = 10,
    qpOASES, 15 s, the pursuer starting at min(0.8, v_p_max) (test and study alike)."""
    from distswarm.params import HijackParams

    return HijackParams(
        method="ltv",
        qp_solver="qpoases",
        horizon=10,
        t_final=15.0,
        guard_distance=d,
        guard_heading=h,
        v_p_max=ratio,
        v_p=min(0.8, ratio),
    )
