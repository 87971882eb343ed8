"""The switching guard set C (thesis §3.3.1, eqs. 3.16-3.21), in the evader's frame.

The evader's frame is centred at q_e with its x axis along the evader's
heading. The pursuer's pose there is ``(x', y', φ')`` with ``φ' = φ_p − φ_e``.
The evader's velocity is ``(v_e, 0)`` and the relative velocity
``w' = (v_e − v_p cos φ', −v_p sin φ')``. The evader's current heading
(0 in this frame) is a boundary of B_ep iff ``w'`` lies on a tangent of the
pursuer's protected zone:

    angle(w') = atan2(y', x') + s·asin(R_pz / ‖q'‖)                (3.16)-(3.17)

with ``s = +1`` for the tangent λ_f (the evader's heading is the clockwise
end of its collision arc... the counter-clockwise end for s = -1). For
``v_e = v_p`` this is eq. (3.19). Since ``w'`` does not depend on the
position, C has a closed form: for a distance ``d > R_pz`` and a relative
heading ``φ'``, the bearing is ``atan2(y', x') = angle(w') − s·asin(R_pz/d)``.
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import check_positive
from ..errors import ParameterError
from ..geometry import wrap_angle

__all__ = ["guard_bearing", "guard_pose", "guard_residual", "guard_set", "to_global", "to_relative"]


def _side(side: int) -> int:
    if side not in (1, -1):
        raise ParameterError(f"side must be +1 (tangent λ_f) or -1 (λ_r), got side={side!r}")
    return side


def _w(rel_heading, v_e, v_p):
    return v_e - v_p * np.cos(rel_heading), -v_p * np.sin(rel_heading)


def guard_residual(rel_pose, v_e: float, v_p: float, R_pz: float, *, side: int = 1):
    """``wrap(angle(w') − λ')``: zero exactly on C (eqs. 3.16-3.17).

    ``rel_pose`` is ``(..., 3)`` pursuer poses in the evader's frame, with
    ``‖q'‖ > R_pz``.

    Parameters
    ----------
    rel_pose : array_like (..., 3)
        Pursuer poses ``(x', y', φ')`` in the evader's frame, ``‖(x', y')‖ > R_pz``.
    v_e : float
        Evader speed.
    v_p : float
        Pursuer speed.
    R_pz : float
        Protected-zone radius (the cone's radius).
    side : {1, -1}, optional
        The tangent: +1 (default) λ_f, −1 λ_r (the sign ``s`` of eq. 3.16).

    Returns
    -------
    float or ndarray (...)
        The residual in radians, wrapped to (−π, π]: one per pose.

    Raises
    ------
    ParameterError
        If a pose is within ``R_pz`` of the evader, or ``side`` is not ±1.
    """
    p = np.asarray(rel_pose, dtype=np.float64)
    s = _side(side)
    d = np.hypot(p[..., 0], p[..., 1])
    if np.any(d <= R_pz):
        raise ParameterError(
            f"relative distance must be > R_pz={R_pz:g}, got min {float(np.min(d)):.6g}"
        )
    wx, wy = _w(p[..., 2], v_e, v_p)
    lam = np.arctan2(p[..., 1], p[..., 0]) + s * np.arcsin(R_pz / d)  # (3.16)
    return wrap_angle(np.arctan2(wy, wx) - lam)


def guard_bearing(distance, rel_heading, v_e: float, v_p: float, R_pz: float, *, side: int = 1):
    """The pursuer's bearing in the evader's frame that puts it on C (closed form).

    Undefined (raises) when ``w' = 0``: equal speeds and equal headings.

    Parameters
    ----------
    distance : float or array_like
        Distance ``‖q'‖`` of the pursuer from the evader, > ``R_pz``.
    rel_heading : float or array_like
        Relative heading ``φ' = φ_p − φ_e`` in radians (broadcast with ``distance``).
    v_e : float
        Evader speed, > 0.
    v_p : float
        Pursuer speed, >= 0.
    R_pz : float
        Protected-zone radius, > 0.
    side : {1, -1}, optional
        The tangent: +1 (default) λ_f, −1 λ_r (the sign ``s`` of eq. 3.16).

    Returns
    -------
    float or ndarray
        The bearing ``atan2(y', x') = angle(w') − s·asin(R_pz/d)`` in radians,
        wrapped to (−π, π], of the broadcast shape.

    Raises
    ------
    ParameterError
        For invalid speeds or ``R_pz``, a distance ``<= R_pz``, ``w' = 0``, or a
        ``side`` that is not ±1.
    """
    R = check_positive("R_pz", R_pz)
    check_positive("v_e", v_e)
    check_positive("v_p", v_p, allow_zero=True)
    d = np.asarray(distance, dtype=np.float64)
    if np.any(d <= R):
        raise ParameterError(f"distance must be > R_pz={R:g}, got min {float(np.min(d)):.6g}")
    wx, wy = _w(np.asarray(rel_heading, dtype=np.float64), v_e, v_p)
    if np.any(np.hypot(wx, wy) < 1e-12):
        raise ParameterError(
            "the relative velocity is zero (v_p = v_e and φ' = 0): no cone boundary"
        )
    return wrap_angle(np.arctan2(wy, wx) - _side(side) * np.arcsin(R / d))


def guard_pose(
    distance: float, rel_heading: float, v_e: float, v_p: float, R_pz: float, *, side: int = 1
):
    """A pose ``(x', y', φ')`` of C at the given distance and relative heading.

    Parameters
    ----------
    distance : float
        Distance of the pursuer from the evader, > ``R_pz``.
    rel_heading : float
        Relative heading ``φ' = φ_p − φ_e`` in radians.
    v_e : float
        Evader speed, > 0.
    v_p : float
        Pursuer speed, >= 0.
    R_pz : float
        Protected-zone radius, > 0.
    side : {1, -1}, optional
        The tangent: +1 (default) λ_f, −1 λ_r (the sign ``s`` of eq. 3.16).

    Returns
    -------
    ndarray (3,)
        ``(x', y', φ')`` in the evader's frame, with the bearing of
        :func:`guard_bearing` and ``φ'`` wrapped to (−π, π].

    Raises
    ------
    ParameterError
        As :func:`guard_bearing`.
    """
    b = float(guard_bearing(distance, rel_heading, v_e, v_p, R_pz, side=side))
    return np.array([distance * math.cos(b), distance * math.sin(b), wrap_angle(rel_heading)])


def guard_set(
    distances,
    rel_headings,
    v_e: float,
    v_p: float,
    R_pz: float,
    *,
    side: int = 1,
    ahead: bool = True,
):
    """Poses of C on a grid of distances × relative headings, shape (k, 3) (Fig. 3.6).

    With ``ahead`` only the poses where the pursuer is closing in (``w'``
    points toward it, so the boundary is in the future) are kept: on the other
    branch the tangent is behind the evader and B_ep does not touch its heading.

    Parameters
    ----------
    distances : array_like (m,)
        Distances of the pursuer from the evader, each > ``R_pz``.
    rel_headings : array_like (h,)
        Relative headings ``φ'`` in radians.
    v_e : float
        Evader speed, > 0.
    v_p : float
        Pursuer speed, >= 0.
    R_pz : float
        Protected-zone radius, > 0.
    side : {1, -1}, optional
        The tangent: +1 (default) λ_f, −1 λ_r (the sign ``s`` of eq. 3.16).
    ahead : bool, optional
        Keep only the poses where ``w'`` points toward the pursuer (default True);
        False keeps all ``m·h``.

    Returns
    -------
    ndarray (k, 3)
        Poses ``(x', y', φ')`` in the evader's frame, distance-major,
        ``k <= m·h``.

    Raises
    ------
    ParameterError
        As :func:`guard_bearing`.
    """
    D, H = np.meshgrid(np.asarray(distances, float), np.asarray(rel_headings, float), indexing="ij")
    b = guard_bearing(D, H, v_e, v_p, R_pz, side=side)
    pts = np.stack([D * np.cos(b), D * np.sin(b), wrap_angle(H)], axis=-1).reshape(-1, 3)
    if ahead:
        wx, wy = _w(pts[:, 2], v_e, v_p)
        pts = pts[pts[:, 0] * wx + pts[:, 1] * wy > 0]
    return pts


def to_global(evader_pose, rel_pose) -> np.ndarray:
    """Eq. (3.21) with the translation: a pursuer pose in the evader's frame to the world.

    Parameters
    ----------
    evader_pose : array_like (3,)
        The evader's world pose ``(x_e, y_e, φ_e)``.
    rel_pose : array_like (3,)
        The pursuer's pose ``(x', y', φ')`` in the evader's frame.

    Returns
    -------
    ndarray (3,)
        The pursuer's world pose ``(x_p, y_p, φ_p)``, ``φ_p`` wrapped to (−π, π].
    """
    e = np.asarray(evader_pose, dtype=np.float64)
    p = np.asarray(rel_pose, dtype=np.float64)
    c, s = math.cos(e[2]), math.sin(e[2])
    return np.array(
        [e[0] + c * p[0] - s * p[1], e[1] + s * p[0] + c * p[1], wrap_angle(e[2] + p[2])]
    )


def to_relative(evader_pose, pursuer_pose) -> np.ndarray:
    """The inverse of :func:`to_global`.

    Parameters
    ----------
    evader_pose : array_like (3,)
        The evader's world pose ``(x_e, y_e, φ_e)``.
    pursuer_pose : array_like (3,)
        The pursuer's world pose ``(x_p, y_p, φ_p)``.

    Returns
    -------
    ndarray (3,)
        The pursuer's pose ``(x', y', φ')`` in the evader's frame, ``φ'`` wrapped
        to (−π, π].
    """
    e = np.asarray(evader_pose, dtype=np.float64)
    p = np.asarray(pursuer_pose, dtype=np.float64)
    c, s = math.cos(e[2]), math.sin(e[2])
    dx, dy = p[0] - e[0], p[1] - e[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(p[2] - e[2])])


def approach_target(distance, R_evader, *, inside: float = 0.05, side: int = 1) -> np.ndarray:
    """A pose of C the approaching MPC can hold: abreast (φ' = 0), the evader's heading
    ``inside`` radians within the cone (so that closing in switches the evader to ν = 1).

    With φ' = 0 the relative velocity is along the evader's heading for any v_p < v_e, so
    the guard bearing is ``−s·asin(R/d)`` (eq. 3.16 with w' along the x axis). At v_p = v_e
    there is no relative motion and no conflict, which is why the approach runs slightly
    slower than the evader (``approach_speed``): the evader closes in and switches.

    Parameters
    ----------
    distance : float
        Distance of the target pose from the evader, > ``R_evader``.
    R_evader : float
        Radius of the evader's cone, the protected zone inflated by its margin.
    inside : float, optional
        How far (rad) the evader's heading lies within the cone at the target pose
        (default 0.05).
    side : {1, -1}, optional
        The tangent: +1 (default) λ_f, −1 λ_r (the sign ``s`` of eq. 3.16).

    Returns
    -------
    ndarray (3,)
        ``(x', y', 0)`` in the evader's frame, at bearing ``−s·asin(R/d) + s·inside``.

    Raises
    ------
    ParameterError
        If ``distance`` is not greater than ``R_evader``.
    """
    if not distance > R_evader:
        raise ParameterError(f"approach_distance must be > R_evader={R_evader:g}, got {distance!r}")
    b = -side * math.asin(R_evader / distance) + side * inside
    return np.array([distance * math.cos(b), distance * math.sin(b), 0.0])
