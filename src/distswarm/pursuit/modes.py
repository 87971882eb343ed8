"""The evader's avoidance mode, read from the measured state (thesis §3.3.3.2).

The forcing MPC predicts an evader that steers to one boundary of B_ep. With a
pursuer faster than the evader B_ep has up to two arcs and four boundaries
(:func:`~distswarm.pursuit.model.boundary_terms`), and which one the evader
steers to changes as arcs appear and vanish. At each solve the pursuer runs the
evader's own decision on what it measures (the attack's premise: it knows the
policy), finds the boundary β̂ the evader steers to and the other end of its
gap, labels both by tangent ray and root, and holds the labels over the
horizon: an arc that appears or vanishes is a mode change at the next solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..avoidance.cone import collision_headings, in_collision_cone
from ..avoidance.deconfliction import gap_turn, safe_heading
from ..geometry import FULL_CIRCLE, TWO_PI, arc_contains, wrap_angle
from ..params import BOUNDARY_DEFAULT
from .model import boundary_terms

__all__ = ["EvaderMode", "boundary_labels", "evader_mode"]

LABELS = ((1, 1), (1, -1), (-1, 1), (-1, -1))  #: (side, root) of the four boundaries
_MATCH = 1e-6  # rad: a boundary of the exact arcs and a labelled root agree to rounding
# ρ = 0 is the apex (w = 0): with ‖v_p‖ = v_e an arc of B_ep ends at the pursuer's heading
_APEX = 1e-9


@dataclass(frozen=True)
class EvaderMode:
    """What the evader does now, as its policy decides it from the measured state.

    Parameters
    ----------
    target : float
        The heading β̂ it steers to (rad, a boundary of B_ep).
    side : int
        The tangent ray of β̂ (+1 or −1).
    root : int
        The root of β̂ on that ray (+1 or −1).
    other : tuple of (int, int) or None
        The label ``(side, root)`` of the gap's other end (None: no other end).
    turn : float
        The signed turn to β̂ within the gap (rad; may exceed π).
    arc_other : tuple of (int, int) or None, optional
        The label ``(side, root)`` of the other end of β̂'s arc (default None).
    """

    target: float  #: β̂, the heading it steers to (a boundary of B_ep)
    side: int  #: the tangent ray of β̂ (+1 or −1)
    root: int  #: the root of β̂ on that ray (+1 or −1)
    other: tuple[int, int] | None  #: the label of the gap's other end (None: no other end)
    turn: float  #: the signed turn to β̂ within the gap (rad; may exceed π)
    arc_other: tuple[int, int] | None = None  #: the label of the other end of β̂'s arc


def boundary_labels(q_e, v_e, q_p, v_p, R) -> dict[tuple[int, int], float]:
    """The boundaries of B_ep that exist, by label ``(side, root)`` (eq. 3.9).

    Parameters
    ----------
    q_e : array_like (2,)
        Evader position.
    v_e : float
        Evader speed, > 0.
    q_p : array_like (2,)
        Pursuer position, farther than ``R`` from the evader.
    v_p : array_like (2,)
        Pursuer velocity.
    R : float
        Radius of the evader's cone.

    Returns
    -------
    dict
        ``{(side, root): β}`` for every label whose ray meets the velocity circle ahead
        (``disc >= 0`` and ``rho >= 0`` of :func:`~distswarm.pursuit.model.boundary_terms`,
        ``rho = 0`` being the apex, a boundary when ``‖v_p‖ = v_e``).
    """
    out = {}
    rel = np.asarray(q_p, dtype=np.float64) - np.asarray(q_e, dtype=np.float64)
    vp = np.asarray(v_p, dtype=np.float64)
    for s, r in LABELS:
        beta, disc, rho = boundary_terms(q_e, q_p, v_p, v_e, R, s, r)
        if disc < 0.0 or rho <= -_APEX:
            continue
        beta = wrap_angle(float(beta))
        if abs(rho) < _APEX:
            # the apex (w = 0, ‖v_p‖ = v_e): a boundary only where the circle crosses into the
            # cone there, i.e. just one side of it collides (it may merely touch the apex)
            sides = [
                in_collision_cone(rel, v_e * np.array([math.cos(b), math.sin(b)]) - vp, R)
                for b in (beta - 1e-6, beta + 1e-6)
            ]
            if sides[0] == sides[1]:
                continue
        out[(s, r)] = beta
    return out


def _label(labels: dict, heading: float) -> tuple[int, int] | None:
    """The label of ``heading``; at the apex (‖v_p‖ = v_e) two labels share it, (ray with
    a > 0, root +) and (ray with a < 0, root −): the root + one, which survives when the
    pursuer slows (the other vanishes then), as a pursuer at its top speed v_e can only."""
    near = [k for k in labels if abs(wrap_angle(labels[k] - heading)) <= _MATCH]
    if not near:
        return None
    return min(near, key=lambda k: (k[1] != 1, abs(wrap_angle(labels[k] - heading))))


def evader_mode(
    evader_pose,
    pursuer_position,
    pursuer_velocity,
    *,
    v_e: float,
    R: float,
    desired: float,
    boundary: str = BOUNDARY_DEFAULT,
    side: str | None = None,
) -> EvaderMode | None:
    """The evader's mode from the measured state, or None when it is not avoiding on a boundary.

    Runs the evader's decision (:func:`~distswarm.avoidance.collision_headings` at its
    cone radius, :func:`~distswarm.avoidance.safe_heading` with its rule) and labels
    the boundary it steers to and the gap's other end.

    Parameters
    ----------
    evader_pose : array_like (3,)
        The evader's pose ``(x, y, φ_e)``.
    pursuer_position : array_like (2,)
        The pursuer's position.
    pursuer_velocity : array_like (2,)
        The pursuer's velocity as the evader measures it.
    v_e : float
        Evader speed (keyword-only).
    R : float
        Radius of the evader's cone, ``R_pz·(1 + margin)`` (keyword-only).
    desired : float
        The evader's desired heading φ0 (keyword-only).
    boundary : str, optional
        The evader's rule, one of :data:`~distswarm.params.BOUNDARY_RULES`
        (keyword-only; default :data:`~distswarm.params.BOUNDARY_DEFAULT`).
    side : {None, "cw", "ccw"}, optional
        The gap end the evader turns to, when known (a random-side evader's draw, as
        :func:`~distswarm.avoidance.safe_heading` takes it; keyword-only). Default
        None: the one ``boundary`` picks, eq. (3.12).

    Returns
    -------
    EvaderMode or None
        None when B_ep is empty or the whole circle, the pursuer is within ``R``, the
        desired heading is free (ν = 0), or β̂ matches no labelled root.
    """
    e = np.asarray(evader_pose, dtype=np.float64)
    qp = np.asarray(pursuer_position, dtype=np.float64)
    vp = np.asarray(pursuer_velocity, dtype=np.float64)
    if math.hypot(*(qp - e[:2])) <= R:
        return None
    arcs = collision_headings(e[:2], v_e, qp, vp, R)
    if not arcs or arcs == [FULL_CIRCLE]:
        return None
    phi = float(e[2])
    target, active = safe_heading(arcs, desired, phi, side=side, boundary=boundary)
    if not active:
        return None
    labels = boundary_labels(e[:2], v_e, qp, vp, R)
    lab = _label(labels, target)
    if lab is None:
        return None
    # the gap's other end, seen from the target (a gap end: outside every open arc)
    ends_ccw = [s for s, _ in arcs]
    ends_cw = [t for _, t in arcs]
    if arc_contains(arcs, target + 1e-9):  # the target is the gap's CCW end (an arc starts)
        other_heading = min(ends_cw, key=lambda t: (target - t) % TWO_PI or TWO_PI)
        arc = next(a for a in arcs if arc_contains([a], target + 1e-9))
        arc_heading = arc[1]
    else:  # the target is the gap's CW end (an arc ends there)
        other_heading = min(ends_ccw, key=lambda s: (s - target) % TWO_PI or TWO_PI)
        arc = next((a for a in arcs if arc_contains([a], target - 1e-9)), None)
        arc_heading = arc[0] if arc is not None else math.nan
    other = _label(labels, other_heading)
    arc_other = _label(labels, arc_heading) if math.isfinite(arc_heading) else None
    turn = float(gap_turn(arcs, phi, target))
    return EvaderMode(float(target), lab[0], lab[1], other, turn, arc_other)
