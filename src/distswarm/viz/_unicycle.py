"""What a unicycle frame shows beyond the poses, from the file alone (issue 17): the
evader's collision headings B_ep as arcs around it (eqs. 3.10-3.11, the reading notes'
geometric definition) and, in a pursuit run, the switching guard set C for the pursuer's
current relative heading (eqs. 3.16-3.17). One function for the animation and the viewer.

B_ep is recomputed from the record: the evader (agent 0) at its recorded speed, the other
agents moving straight at theirs, protected-zone radius ``R_pz`` (not the evader's
inflated one), every other agent sensed (the runs here use an unlimited sensing range).
"""

from __future__ import annotations

import math

import numpy as np

from ..avoidance.cone import collision_headings
from ..errors import ParameterError
from ..geometry import wrap_angle
from ..pursuit.guard import guard_set, to_global

__all__ = ["frame_overlays"]

#: Radius of the drawn B_ep arcs, in protected-zone radii.
ARC_RADIUS = 1.6


def _speed(res, k: int, i: int) -> float:
    """Agent i's speed at record k (the last record has no input: the one before)."""
    v = res.speed[:, i]
    for j in (k, k - 1):
        if 0 <= j < v.size and math.isfinite(v[j]):
            return float(v[j])
    return math.nan


def frame_overlays(res, k: int) -> dict:
    """The overlays of record ``k`` of a unicycle run.

    Parameters
    ----------
    res : UnicycleResult
        A pursuit or avoidance run with ``R_pz`` recorded.
    k : int
        The record.

    Returns
    -------
    dict
        ``arcs``: list of ``(x, y, radius, start, end)``, B_ep of agent 0 as
        counter-clockwise arcs (world angles) on a circle of ``ARC_RADIUS · R_pz`` about
        it; ``guard``: list of (m, 2) arrays, the world points of C at the pursuer's
        relative heading on the run's side (pursuit runs only). Both empty where they
        are undefined (no ``R_pz``, a stopped evader, agents within ``R_pz``).
    """
    out = {"arcs": [], "guard": []}
    R = res.parameters.get("R_pz")
    if not R or res.n < 2:
        return out
    P = res.poses[k]
    ve = _speed(res, k, 0)
    if not ve > 0:
        return out
    speeds = np.array([_speed(res, k, i) for i in range(1, res.n)])
    vel = speeds[:, None] * np.column_stack([np.cos(P[1:, 2]), np.sin(P[1:, 2])])
    if np.all(np.isfinite(vel)):
        try:
            for a, b in collision_headings(P[0, :2], ve, P[1:, :2], vel, R):
                out["arcs"].append((float(P[0, 0]), float(P[0, 1]), ARC_RADIUS * R, a, b))
        except ParameterError:  # an agent within R_pz: B_ep is undefined
            pass
    if res.system == "pursuit" and math.isfinite(speeds[0]):
        side = int(res.parameters.get("side", 1))
        rel = wrap_angle(P[1, 2] - P[0, 2])
        d = float(np.hypot(*(P[1, :2] - P[0, :2])))
        far = max(1.5 * d, 3.0 * R)
        try:
            pts = guard_set(np.linspace(1.001 * R, far, 60), [rel], ve, speeds[0], R, side=side)
        except ParameterError:  # w' = 0: equal speeds and headings, C undefined
            pts = np.zeros((0, 3))
        if len(pts) >= 2:
            out["guard"].append(np.array([to_global(P[0], p)[:2] for p in pts]))
    return out
