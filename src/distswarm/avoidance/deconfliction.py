"""The deconfliction policy (thesis §3.2.3-3.2.4, eq. 3.12 as read in the notes).

Given the collision headings B_ep (:func:`distswarm.avoidance.collision_headings`), a
desired heading and the current heading, the evader steers to the desired
heading when it is collision-free, and otherwise to an end of the gap of free
headings it is in, the one closest to its current heading along the gap (or,
as a named variant, to the desired heading), which it reaches **without
turning through** B_ep.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..geometry import FULL_CIRCLE, TWO_PI, _exact_wrap, arc_contains, wrap_angle
from ..params import BOUNDARY_DEFAULT, BOUNDARY_RULES
from .cone import closest_approach

__all__ = ["BOUNDARY_RULES", "gap_turn", "least_bad_heading", "safe_heading", "turn_crosses"]

_END_TOL = 1e-12  # a target this close to a gap end is that end (rounding of wrap_angle)


def _ccw(a: float, b: float) -> float:
    """Counter-clockwise angle from a to b, in [0, 2π)."""
    return float(np.mod(b - a, TWO_PI))


def turn_crosses(arcs, start: float, end: float, direction: int, *, tol: float = 1e-12) -> bool:
    """Whether turning from ``start`` to ``end`` (``direction`` +1 CCW, −1 CW) enters an arc.

    The arcs are open: touching a boundary is not entering. With the swept
    interval ``[lo, lo + sweep]`` (CCW) and an arc ``(s, s + L)`` written as
    offsets from ``lo``, they meet iff the arc starts before the sweep ends or
    wraps past ``lo``.

    Parameters
    ----------
    arcs : list of (start, end)
        Open arcs on the circle, in radians (as :func:`~distswarm.geometry.arc_union`
        returns them); ``[(−π, π)]`` is the full circle.
    start : float
        Heading the turn starts from, in radians.
    end : float
        Heading the turn ends at, in radians.
    direction : int
        +1 for a counter-clockwise turn, −1 for a clockwise one.
    tol : float, optional
        Angular tolerance in radians (default 1e-12): an arc that starts within
        ``tol`` of the sweep's end, or ends within ``tol`` of its start, is touched,
        not entered.

    Returns
    -------
    bool
        True iff the swept interval meets an arc (always for the full circle).

    Raises
    ------
    ParameterError
        If ``direction`` is not +1 or −1.
    """
    if direction not in (1, -1):
        raise ParameterError(f"direction must be +1 or -1, got direction={direction!r}")
    sweep = _ccw(start, end) if direction == 1 else _ccw(end, start)
    lo = start if direction == 1 else end
    for arc in arcs:
        if arc == FULL_CIRCLE:
            return True
        offset, length = _ccw(lo, arc[0]), _ccw(arc[0], arc[1])
        if offset < sweep - tol or offset + length > TWO_PI + tol:
            return True
    return False


def _gap(arcs, current: float) -> tuple[float, float]:
    """The ends ``(left, right)`` of the gap of free headings holding ``current``: ``left``
    clockwise of it, ``right`` counter-clockwise (``current`` outside every open arc)."""
    left = min((e for _, e in arcs), key=lambda e: _ccw(e, current))
    right = min((s for s, _ in arcs), key=lambda s: _ccw(current, s))
    return left, right


def gap_turn(arcs, current: float, target: float) -> float:
    """The signed turn from ``current`` to ``target`` that stays in the current gap.

    Definition 2 forbids turning through B_ep: when ``current`` lies in a gap
    of the circle minus the (open) arcs and ``target`` in the same gap (its
    ends included), the turn goes the way inside the gap, which may be the long
    way round (more than π). Otherwise (no arcs, every heading blocked, the
    current heading inside B_ep, or a target outside this gap) it is the short
    way, ``wrap(target − current)``. Positive is counter-clockwise.

    Parameters
    ----------
    arcs : list of (start, end)
        The open arcs of B_ep, in radians (as
        :func:`~distswarm.avoidance.collision_headings` returns them).
    current : float
        The current heading φe, in radians.
    target : float
        The heading to turn to, in radians.

    Returns
    -------
    float
        The signed turn in radians (positive counter-clockwise): within the gap or
        the arc it may exceed π in magnitude; otherwise in (−π, π].
    """
    current, target = _exact_wrap(current), _exact_wrap(target)
    short = wrap_angle(target - current)
    if not arcs or arcs == [FULL_CIRCLE]:
        return short
    if arc_contains(arcs, current):  # escaping: to an end of the arc it is in, within the arc
        s, e = next(a for a in arcs if arc_contains([a], current))
        if abs(wrap_angle(target - s)) <= _END_TOL:
            return -_ccw(s, current)
        if abs(wrap_angle(target - e)) <= _END_TOL:
            return _ccw(current, e)
        return short
    left, right = _gap(arcs, current)
    width = _ccw(left, right)
    u_c, u_t = _place(left, width, current), _place(left, width, target)
    if u_c is None or u_t is None:  # not in this gap (by more than rounding)
        return short
    return u_t - u_c


def _place(left: float, width: float, a: float) -> float | None:
    """``a``'s place along the gap ``[left, left + width]`` (CCW from ``left``), with the
    ends snapped within :data:`_END_TOL` (rounding of angles on the circle: a heading an
    ulp clockwise of ``left`` is at ``left``, not 2π round); ``None`` if outside."""
    u = _ccw(left, a)
    if u > TWO_PI - _END_TOL:
        return 0.0
    if u > width:
        return width if u <= width + _END_TOL else None
    return u


def safe_heading(
    arcs,
    desired: float,
    current: float,
    *,
    side: str | None = None,
    boundary: str = BOUNDARY_DEFAULT,
) -> tuple[float, bool]:
    """The heading to steer to, and whether avoidance is active (ν = 1 of eq. 3.13).

    The evader may reach, without turning through B_ep, the gap of the circle
    minus B_ep that holds its current heading. If the desired heading lies in
    that gap it is returned with ``False``; otherwise a gap end (a boundary point
    of B_ep, eq. 3.12), chosen by ``boundary``, with ``True``. If the current
    heading is itself inside B_ep (already on a collision course) no turn avoids
    B_ep, and the nearest boundary of the arc holding it is returned. Raises
    :class:`ParameterError` if every heading collides (``[(−π, π)]``); see
    :func:`least_bad_heading`.

    ``side`` picks the gap end instead of the closest: ``"cw"`` the end
    clockwise of the current heading, ``"ccw"`` the other (the stochastic
    countermeasure of thesis §7.1 draws it at random). ``None`` is eq. 3.12.
    ``boundary`` (:data:`~distswarm.params.BOUNDARY_RULES`) says closest to what:
    ``"current"`` (default) the current heading along the gap (eq. 3.12 as the
    reading notes read it), ``"desired"`` the desired heading. Either way, turn by
    :func:`gap_turn`, never the short way: the end may be more than π away along the gap.

    Parameters
    ----------
    arcs : list of (start, end)
        The open arcs of B_ep, in radians (as
        :func:`~distswarm.avoidance.collision_headings` returns them); ``[]``
        when no heading collides.
    desired : float
        The desired heading φ0, in radians.
    current : float
        The current heading φe, in radians.
    side : {None, "cw", "ccw"}, optional
        Which gap end to steer to when the desired heading is blocked (default
        None: the one eq. 3.12 picks, by ``boundary``).
    boundary : {"current", "desired"}, optional
        One of :data:`~distswarm.params.BOUNDARY_RULES` (default ``"current"``): the
        gap end closest to the current heading along the gap, or to the desired
        heading. Ignored
        when ``side`` is given. Neither applies when ``current`` is inside B_ep.

    Returns
    -------
    heading : float
        The heading to steer to, in radians, wrapped to (−π, π].
    active : bool
        Whether avoidance is active (ν = 1 of eq. 3.13): False iff ``desired`` is
        returned (``arcs`` empty, or ``desired`` in the current gap).

    Raises
    ------
    ParameterError
        If ``side`` or ``boundary`` is not one of the choices above, or every
        heading collides (``arcs == [(−π, π)]``).
    """
    if side not in (None, "cw", "ccw"):
        raise ParameterError(f"side must be None, 'cw' or 'ccw', got side={side!r}")
    if boundary not in BOUNDARY_RULES:
        raise ParameterError(f"boundary must be one of {BOUNDARY_RULES}, got boundary={boundary!r}")
    desired, current = _exact_wrap(desired), _exact_wrap(current)
    if not arcs:
        return desired, False
    if arcs == [FULL_CIRCLE]:
        raise ParameterError("every heading collides (B_ep is the whole circle)")
    if arc_contains(arcs, current):
        for s, e in arcs:
            if arc_contains([(s, e)], current):
                return wrap_angle(s if _ccw(s, current) <= _ccw(current, e) else e), True
    left, right = _gap(arcs, current)  # the gap's ends, CW and CCW of the current heading
    if _ccw(left, desired) <= _ccw(left, right):
        return desired, False
    if side is not None:
        return wrap_angle(left if side == "cw" else right), True
    if boundary == "current":  # the end closer along the gap, the way the turn goes
        width = _ccw(left, right)
        u = _place(left, width, current)
        u = width / 2 if u is None else u
        return wrap_angle(left if u <= width - u else right), True

    def off(b):
        return min(_ccw(b, desired), _ccw(desired, b))

    return wrap_angle(left if off(left) <= off(right) else right), True


def least_bad_heading(q_e, v_e, q_p, v_p, *, samples: int = 720) -> float:
    """When every heading collides: the one that keeps the closest approach largest.

    Maximises ``min_k d*_k(β)`` (eq. 3.7 over the neighbours) on a grid of
    ``samples`` headings. The thesis does not say what the evader does then;
    this is distswarm's choice, named so a user can replace it.

    Parameters
    ----------
    q_e : array_like (2,)
        Evader position.
    v_e : float
        Evader speed.
    q_p : array_like (k, 2) or (2,)
        Neighbour positions.
    v_p : array_like (k, 2) or (2,)
        Neighbour velocities, one row per position.
    samples : int, optional
        Number of headings tried, evenly spaced on [−π, π) (default 720, a step
        of 0.5°).

    Returns
    -------
    float
        The grid heading, in radians in [−π, π), whose smallest closest-approach
        distance over the neighbours is largest (the first such on ties).
    """
    q_e = np.asarray(q_e, dtype=np.float64)
    qp = np.asarray(q_p, dtype=np.float64).reshape(-1, 2)
    vp = np.asarray(v_p, dtype=np.float64).reshape(-1, 2)
    betas = np.linspace(-math.pi, math.pi, samples, endpoint=False)
    worst = np.full(samples, np.inf)
    for p, v in zip(qp, vp, strict=True):
        for k, b in enumerate(betas):
            w = v_e * np.array([math.cos(b), math.sin(b)]) - v
            worst[k] = min(worst[k], closest_approach(p - q_e, w).distance)
    return float(betas[int(np.argmax(worst))])
