"""ORCA-style reciprocal avoidance (van den Berg et al., 2011), for comparison with Ch. 3's cone.

ORCA assumes that every agent takes its ``share`` (½) of the avoidance: for a
pair A, B with relative position ``p = q_B − q_A`` and relative velocity
``v_A − v_B``, the smallest change ``u`` of the relative velocity that leaves
the truncated velocity obstacle VO^τ (collisions within the horizon τ) gives
A the half-plane of permitted velocities ``{v : (v − (v_A + share·u))·n >= 0}``
with n the outward normal of VO^τ there. The geometry is that of the RVO2
library (``Agent::computeNewVelocity``), written for one pair.

The evader here flies at constant speed, so its permitted set is the part of
the circle of radius v_e inside every half-plane: a union of arcs, as B_ep is.
The heading chosen is the permitted one closest to the desired heading (ORCA
does not forbid turning through a blocked arc). Against a neighbour that does
not take its share (a pursuer, or non-reactive traffic), nothing guarantees
separation: that is what the comparison is for.
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import FULL_CIRCLE, arc_union, wrap_angle

__all__ = ["orca_blocked_headings", "orca_halfplane"]


def _det(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def orca_halfplane(
    q_a, v_a, q_b, v_b, R: float, tau: float, *, dt: float = 0.1, share: float = 0.5
):
    """A's ORCA line ``(point, direction)``: permitted velocities lie to its left.

    ``dt`` is the step used when the pair already overlaps (RVO2's time step).

    Parameters
    ----------
    q_a : array_like (2,)
        A's position.
    v_a : array_like (2,)
        A's current velocity.
    q_b : array_like (2,)
        B's position.
    v_b : array_like (2,)
        B's current velocity.
    R : float
        The separation radius: the pair collides when closer than ``R`` (RVO2's
        combined radius), > 0.
    tau : float
        Time horizon τ of the truncated velocity obstacle VO^τ, > 0 (same time
        unit as the velocities).
    dt : float, optional
        Time step used instead of ``tau`` when ``‖q_b − q_a‖ <= R`` (default 0.1).
    share : float, optional
        The fraction of the avoidance change ``u`` that A takes (default 0.5, ORCA's
        reciprocal half).

    Returns
    -------
    point : ndarray (2,)
        A point of the line, ``v_a + share·u``.
    direction : ndarray (2,)
        Unit direction of the line; permitted velocities lie to its left.
    """
    rel_pos = np.asarray(q_b, float) - np.asarray(q_a, float)
    rel_vel = np.asarray(v_a, float) - np.asarray(v_b, float)
    dist_sq = float(rel_pos @ rel_pos)
    r_sq = R * R
    if dist_sq > r_sq:
        w = rel_vel - rel_pos / tau  # from the cut-off centre to the relative velocity
        w_len_sq = float(w @ w)
        dot1 = float(w @ rel_pos)
        if dot1 < 0.0 and dot1 * dot1 > r_sq * w_len_sq:  # nearest to the cut-off circle
            w_len = math.sqrt(w_len_sq)
            unit_w = w / w_len
            direction = np.array([unit_w[1], -unit_w[0]])
            u = (R / tau - w_len) * unit_w
        else:  # nearest to a leg
            leg = math.sqrt(dist_sq - r_sq)
            if _det(rel_pos, w) > 0.0:  # left leg
                direction = np.array(
                    [rel_pos[0] * leg - rel_pos[1] * R, rel_pos[0] * R + rel_pos[1] * leg]
                )
            else:  # right leg
                direction = -np.array(
                    [rel_pos[0] * leg + rel_pos[1] * R, -rel_pos[0] * R + rel_pos[1] * leg]
                )
            direction = direction / dist_sq
            u = float(rel_vel @ direction) * direction - rel_vel
    else:  # already overlapping: get out within one step
        w = rel_vel - rel_pos / dt
        w_len = math.hypot(w[0], w[1])
        unit_w = w / w_len if w_len > 0 else np.array([1.0, 0.0])
        direction = np.array([unit_w[1], -unit_w[0]])
        u = (R / dt - w_len) * unit_w
    return np.asarray(v_a, float) + share * u, direction


def orca_blocked_headings(
    q_e, v_e: float, heading: float, q_p, v_p, R: float, tau: float, *, dt: float = 0.1
):
    """Headings β whose velocity ``v_e (cos β, sin β)`` leaves an ORCA half-plane, as arcs.

    Parameters
    ----------
    q_e : array_like (2,)
        Evader position.
    v_e : float
        Evader speed, > 0 (constant: only the heading changes).
    heading : float
        The evader's current heading in radians: its current velocity
        ``v_e (cos heading, sin heading)`` is ORCA's ``v_A``.
    q_p : array_like (k, 2) or (2,)
        Neighbour positions.
    v_p : array_like (k, 2) or (2,)
        Neighbour velocities, one row per position.
    R : float
        Separation radius, > 0 (see :func:`orca_halfplane`).
    tau : float
        Time horizon τ, > 0.
    dt : float, optional
        Step used for a pair that already overlaps (default 0.1).

    Returns
    -------
    list of (start, end)
        The blocked headings as counter-clockwise open arcs (merged by
        :func:`~distswarm.geometry.arc_union`, each neighbour with ``share = 0.5``);
        ``[(−π, π)]`` when a half-plane misses the circle of radius ``v_e``
        entirely, ``[]`` when nothing is blocked.
    """
    v_a = v_e * np.array([math.cos(heading), math.sin(heading)])
    blocked = []
    for qb, vb in zip(
        np.asarray(q_p, float).reshape(-1, 2), np.asarray(v_p, float).reshape(-1, 2), strict=True
    ):
        point, d = orca_halfplane(q_e, v_a, qb, vb, R, tau, dt=dt)
        n = np.array([-d[1], d[0]])  # left normal: the permitted side
        c = float(n @ point) / v_e  # permitted iff n̂·e(β) >= c
        if c <= -1.0:
            continue
        if c > 1.0:
            return [FULL_CIRCLE]
        theta, half = math.atan2(n[1], n[0]), math.acos(c)
        # blocked: the arc opposite, centred at theta + π, of half-width π − half
        blocked.append((wrap_angle(theta + half), wrap_angle(theta - half)))
    return arc_union(blocked)
