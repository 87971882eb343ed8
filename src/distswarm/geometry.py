"""Angles on the circle and unions of arcs (reading notes on thesis eqs. 3.3-3.4, 3.10-3.11).

An arc is ``(start, end)`` in radians, running counter-clockwise from
``start`` to ``end``, with ``start`` in (−π, π]; its length is
``(end − start) mod 2π`` in (0, 2π). The full circle is ``(−π, π)``; the empty
set is ``[]``. Every comparison is periodic.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FULL_CIRCLE", "arc_contains", "arc_union", "wrap_angle"]

TWO_PI = 2.0 * math.pi
FULL_CIRCLE = (-math.pi, math.pi)


def wrap_angle(a):
    """Wrap angles to (−π, π] (scalar or array).

    Parameters
    ----------
    a : float, int or array_like
        Angles in radians.

    Returns
    -------
    float or ndarray
        The angles wrapped to (−π, π] (−π itself becomes π): a float for a scalar
        or 0-d input, else a float64 array of the input's shape.
    """
    if isinstance(a, float | int):
        w = (a + math.pi) % TWO_PI - math.pi
        return math.pi if w == -math.pi else float(w)
    w = np.mod(np.asarray(a, dtype=np.float64) + math.pi, TWO_PI) - math.pi
    w = np.where(w == -math.pi, math.pi, w)
    return float(w) if np.ndim(w) == 0 else w


def _length(arc) -> float:
    if arc == FULL_CIRCLE:
        return TWO_PI
    return float(np.mod(arc[1] - arc[0], TWO_PI))


def arc_contains(arcs, angle, *, closed: bool = False) -> np.ndarray | bool:
    """Whether ``angle`` (scalar or array) lies in the union ``arcs``.

    Open arcs by default (a boundary heading is not inside); ``closed=True``
    counts the end points.

    Parameters
    ----------
    arcs : list of (start, end)
        Counter-clockwise arcs in radians (see the module docstring); ``[(−π, π)]``
        is the full circle, ``[]`` the empty set.
    angle : float or array_like
        Angle(s) in radians, any value (compared on the circle).
    closed : bool, optional
        Count an arc's end points as inside (default False: open arcs).

    Returns
    -------
    bool or ndarray of bool
        A bool for a scalar ``angle``, else an array (at least 1-d) of the
        input's shape.
    """
    a = np.atleast_1d(np.asarray(angle, dtype=np.float64))
    out = np.zeros(a.shape, dtype=bool)
    for arc in arcs:
        if arc == FULL_CIRCLE:
            return True if np.ndim(angle) == 0 else np.ones(a.shape, dtype=bool)
        d = np.mod(a - arc[0], TWO_PI)
        length = _length(arc)
        out |= (d <= length) if closed else ((d > 0) & (d < length))
        if closed:
            out |= np.isclose(d, TWO_PI, rtol=0, atol=0)
    return bool(out[0]) if np.ndim(angle) == 0 else out


def _exact_wrap(a: float) -> float:
    """``a`` itself when it is in (−π, π] already, else :func:`wrap_angle` (no rounding of
    an angle that needs no wrapping)."""
    a = float(a)
    return a if -math.pi < a <= math.pi else wrap_angle(a)


def arc_union(arcs, *, tol: float = 0.0) -> list[tuple[float, float]]:
    """The union of arcs, merged and sorted by start; ``[(−π, π)]`` if it covers the circle.

    Arcs that touch or overlap (gap <= ``tol``) are merged. Works on the line
    [−π, π]: each arc is cut at π, the pieces merged, and a piece ending at π
    joined to one starting at −π. Ends in (−π, π] are kept as given, never
    recomputed from a length: such an arc comes back exactly as it went in, and
    is never split in two by rounding. Ends outside are wrapped, and where the
    wrapped ends disagree with the arc's length by rounding (a tiny or a nearly
    full arc) the length decides.

    Parameters
    ----------
    arcs : iterable of (start, end)
        Counter-clockwise arcs in radians; ends may lie outside (−π, π], and an arc
        of length 0 (mod 2π) is dropped.
    tol : float, optional
        Arcs whose gap is at most ``tol`` radians are merged (default 0.0: only
        touching or overlapping arcs).

    Returns
    -------
    list of (float, float)
        The merged arcs, sorted by start, ends in (−π, π]; ``[(−π, π)]`` if they
        cover the circle, ``[]`` if there are none.
    """
    pieces = []
    for a in arcs:
        if tuple(a) == FULL_CIRCLE:
            return [FULL_CIRCLE]
        length = float(np.mod(a[1] - a[0], TWO_PI))
        if length == 0.0:
            continue
        s0, e0 = _exact_wrap(a[0]), _exact_wrap(a[1])
        through = e0 <= s0  # the arc passes π
        if abs((e0 - s0 + (TWO_PI if through else 0.0)) - length) > 1e-9:
            # ends given outside (−π, π] and wrapped apart by rounding (a tiny or a
            # nearly full arc): the length decides
            through = s0 + length > math.pi
            e0 = s0 + length - (TWO_PI if through else 0.0)
        if not through:
            pieces.append([s0, e0])
        else:
            pieces.append([s0, math.pi])
            pieces.append([-math.pi, e0])
    if not pieces:
        return []
    pieces.sort()
    merged = [pieces[0]]
    for lo, hi in pieces[1:]:
        if lo <= merged[-1][1] + tol:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    if merged[0][0] <= -math.pi + tol and merged[-1][1] >= math.pi - tol:
        if len(merged) == 1:
            return [FULL_CIRCLE]
        first, last = merged.pop(0), merged.pop()
        merged.append([last[0], first[1]])  # across the wrap: ends past −π
    return sorted((_exact_wrap(lo), _exact_wrap(hi)) for lo, hi in merged)
