"""The collision cone / velocity obstacle between unicycles (thesis §3.2.2, eqs. 3.3-3.11).

Notation: the evader at ``q_e`` moves at speed ``v_e`` along heading β; a
neighbour (the pursuer, or any other agent) at ``q_p`` moves at velocity
``v_p``. With ``r = q_p − q_e`` and the relative velocity
``w = v_e (cos β, sin β) − v_p``, the evader's position relative to the
neighbour is ``−r + w t``. The protected zone has radius ``R_pz``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import check_positive, check_vector
from ..errors import ParameterError
from ..geometry import FULL_CIRCLE, arc_contains, arc_union, wrap_angle

__all__ = [
    "ClosestApproach",
    "closest_approach",
    "collision_cone",
    "collision_headings",
    "heading_collides",
    "in_collision_cone",
]


@dataclass(frozen=True)
class ClosestApproach:
    """Time and distance of closest approach of two straight-line motions (eqs. 3.5-3.7).

    Parameters
    ----------
    time : float
        The time ``t*`` of closest approach, >= 0 (0 when the two are already
        separating).
    distance : float
        The distance ``‖−r + w t*‖`` then, >= 0.
    """

    time: float  #: t* >= 0 (0 when the two are already separating)
    distance: float  #: ‖−r + w t*‖


def closest_approach(r, w) -> ClosestApproach:
    """Closest approach for relative position ``r = q_p − q_e`` and relative velocity ``w``.

    ``t* = max(0, r·w / ‖w‖²)`` (eq. 3.6) and ``d* = ‖−r + w t*‖`` (eq. 3.7);
    ``w = 0`` keeps the distance ‖r‖ forever (t* = 0).

    Parameters
    ----------
    r : array_like (2,)
        Relative position ``q_p − q_e`` (finite 2-vector).
    w : array_like (2,)
        Relative velocity ``v_e (cos β, sin β) − v_p`` (finite 2-vector).

    Returns
    -------
    ClosestApproach
        ``time`` t* >= 0 (eq. 3.6) and ``distance`` d* (eq. 3.7).

    Raises
    ------
    ParameterError
        If ``r`` or ``w`` is not a finite 2-vector.
    """
    r = check_vector("r", r)
    w = check_vector("w", w)
    ww = float(w @ w)
    t = max(0.0, float(r @ w) / ww) if ww > 0 else 0.0
    return ClosestApproach(t, float(np.linalg.norm(-r + w * t)))


def collision_cone(q_e, q_p, R_pz: float) -> tuple[float, float, float]:
    """The cone's axis angle and its two tangent angles (eq. 3.3), with ``atan2``.

    Returns ``(axis, lambda_r, lambda_f)``: the direction of ``r = q_p − q_e``
    and ``axis ∓ asin(R_pz/‖r‖)``, wrapped to (−π, π]. The relative velocity
    ``w`` leads to a collision iff its direction lies strictly between them
    (Theorem 1).

    Parameters
    ----------
    q_e : array_like (2,)
        Evader position.
    q_p : array_like (2,)
        Neighbour (pursuer) position.
    R_pz : float
        Protected-zone radius, > 0.

    Returns
    -------
    tuple of float
        ``(axis, lambda_r, lambda_f)`` in radians, each wrapped to (−π, π].

    Raises
    ------
    ParameterError
        If ``‖r‖ <= R_pz``: the two are already inside each other's protected zone;
        also for a non-positive ``R_pz`` or a position that is not a finite 2-vector.
    """
    R = check_positive("R_pz", R_pz)
    r = check_vector("q_p", q_p) - check_vector("q_e", q_e)
    d = float(np.linalg.norm(r))
    if not d > R:
        raise ParameterError(
            f"the agents are already within R_pz={R:g} of each other (distance {d:.6g}): "
            "the collision cone is undefined"
        )
    axis = math.atan2(r[1], r[0])
    half = math.asin(R / d)
    return wrap_angle(axis), wrap_angle(axis - half), wrap_angle(axis + half)


def in_collision_cone(r, w, R_pz: float) -> bool:
    """Theorem 1: ``w`` points strictly inside the cone of ``r`` (``‖r‖ > R_pz``).

    Parameters
    ----------
    r : array_like (2,)
        Relative position ``q_p − q_e``; ``‖r‖ > R_pz``.
    w : array_like (2,)
        Relative velocity ``v_e (cos β, sin β) − v_p``; ``w = 0`` is never inside.
    R_pz : float
        Protected-zone radius, > 0.

    Returns
    -------
    bool
        True iff the angle between ``w`` and ``r`` is below ``asin(R_pz/‖r‖)``
        (closing, strictly inside the cone).

    Raises
    ------
    ParameterError
        If ``‖r‖ <= R_pz``, ``R_pz`` is not positive, or ``r`` or ``w`` is not a
        finite 2-vector.
    """
    r = check_vector("r", r)
    w = check_vector("w", w)
    R = check_positive("R_pz", R_pz)
    d = float(np.linalg.norm(r))
    if not d > R:
        raise ParameterError(f"‖r‖ = {d:.6g} must be > R_pz = {R:g}")
    nw = float(np.linalg.norm(w))
    if nw == 0.0:
        return False
    # angle between w and r below asin(R/d)  <=>  cos > cos(half): closing and inside
    cos_angle = float(r @ w) / (d * nw)
    return cos_angle > math.sqrt(1.0 - (R / d) ** 2)


def _critical_headings(r, v_e, v_p, R, d) -> list[float]:
    """Headings where w(β) crosses a boundary ray of the cone (or passes the apex)."""
    axis = math.atan2(r[1], r[0])
    half = math.asin(R / d)
    c = -v_p  # w(β) lies on the circle of radius v_e about c
    # the heading of v_p: where w is smallest, and w = 0 (the apex) when ‖v_p‖ = v_e; an
    # extra split point costs one more test, a missed one would lose an arc
    out = [math.atan2(v_p[1], v_p[0])] if np.any(v_p) else []
    for phi in (axis - half, axis + half):
        e = np.array([math.cos(phi), math.sin(phi)])
        b = float(e @ c)
        disc = b * b - float(c @ c) + v_e * v_e
        if disc < 0:
            continue
        eps = 1e-12 * (v_e + math.sqrt(float(c @ c)))
        for rho in (b - math.sqrt(disc), b + math.sqrt(disc)):
            if rho >= -eps:
                rho = max(rho, 0.0)
                p = rho * e - c
                out.append(math.atan2(p[1], p[0]))
    return out


def _one_neighbor(q_e, v_e, q_p, v_p, R) -> list[tuple[float, float]]:
    r = q_p - q_e
    d = math.hypot(r[0], r[1])
    if not d > R:
        raise ParameterError(
            f"the evader at {q_e.tolist()} is already within R_pz={R:g} of the neighbour "
            f"at {q_p.tolist()} (distance {d:.6g})"
        )

    cos_half = math.sqrt(1.0 - (R / d) ** 2)

    def inside(beta):  # Theorem 1, as in_collision_cone without its input checks
        wx, wy = v_e * math.cos(beta) - v_p[0], v_e * math.sin(beta) - v_p[1]
        nw = math.hypot(wx, wy)
        return nw > 0.0 and (r[0] * wx + r[1] * wy) / (d * nw) > cos_half

    crit = sorted(set(wrap_angle(np.asarray(_critical_headings(r, v_e, v_p, R, d))).tolist()))
    if not crit:
        return [FULL_CIRCLE] if inside(0.0) else []
    arcs = []
    for k, a in enumerate(crit):
        b = crit[(k + 1) % len(crit)]
        length = (b - a) % (2 * math.pi) or 2 * math.pi
        if inside(a + 0.5 * length):
            arcs.append((a, b) if length < 2 * math.pi else FULL_CIRCLE)
    return arc_union(arcs)


def collision_headings(q_e, v_e, q_p, v_p, R_pz) -> list[tuple[float, float]]:
    """The set B_ep of the evader's collision headings (eqs. 3.10-3.11), as arcs.

    A heading β is in the set iff an evader moving straight at
    ``v_e (cos β, sin β)`` comes closer than ``R_pz`` to some neighbour moving
    straight at its velocity, at some future time (the reading notes'
    geometric definition). Computed exactly: the headings where the circle of
    reachable relative velocities crosses a cone boundary split the circle,
    and each piece is tested once.

    Parameters
    ----------
    q_e : array_like (2,)
        Evader position.
    v_e : float
        Evader speed, > 0.
    q_p : array_like (k, 2) or (2,)
        Neighbour positions.
    v_p : array_like (k, 2) or (2,)
        Neighbour velocities.
    R_pz : float
        Protected-zone radius, > 0.

    Returns
    -------
    list of (start, end)
        Counter-clockwise arcs, start in (−π, π], merged over the neighbours;
        ``[(−π, π)]`` when every heading collides, ``[]`` when none does.

    Raises
    ------
    ParameterError
        For non-positive ``v_e`` or ``R_pz``, or a neighbour already within
        ``R_pz``.
    """
    q_e = check_vector("q_e", q_e)
    v_e = check_positive("v_e", v_e)
    R = check_positive("R_pz", R_pz)
    qp = np.asarray(q_p, dtype=np.float64).reshape(-1, 2)
    vp = np.asarray(v_p, dtype=np.float64).reshape(-1, 2)
    if qp.shape != vp.shape:
        raise ParameterError(f"q_p and v_p must have the same shape, got {qp.shape} and {vp.shape}")
    if not (np.all(np.isfinite(qp)) and np.all(np.isfinite(vp))):
        raise ParameterError("q_p and v_p must be finite")
    arcs = []
    for p, v in zip(qp, vp, strict=True):
        arcs.extend(_one_neighbor(q_e, v_e, p, v, R))
    return arc_union(arcs)


def heading_collides(q_e, v_e, q_p, v_p, R_pz, beta) -> bool:
    """Whether heading ``beta`` is in B_ep (open arcs), by :func:`collision_headings`.

    Parameters
    ----------
    q_e : array_like (2,)
        Evader position.
    v_e : float
        Evader speed, > 0.
    q_p : array_like (k, 2) or (2,)
        Neighbour positions.
    v_p : array_like (k, 2) or (2,)
        Neighbour velocities.
    R_pz : float
        Protected-zone radius, > 0.
    beta : float
        The heading to test, in radians (any value; compared on the circle).

    Returns
    -------
    bool
        True iff ``beta`` lies strictly inside an arc of B_ep (eqs. 3.10-3.11); a
        boundary heading does not collide.

    Raises
    ------
    ParameterError
        As :func:`collision_headings`.
    """
    return bool(arc_contains(collision_headings(q_e, v_e, q_p, v_p, R_pz), beta))
