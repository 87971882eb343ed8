"""The navigation-function evader and its herding pursuer (thesis §3.5, eqs. 3.30-3.31).

Single integrators in discrete time, ``q[k+1] = q[k] + u[k] Δt`` (3.30). The
evader's velocity is eq. (3.31) as the reading notes read it, a vector field:
repulsion from the pursuer plus attraction to its goal q_G,

    u_e = k_ca (q_e − q_p)/‖q_e − q_p‖² − k_g (q_e − q_G)/‖q_e − q_G‖,

saturated at ``v_max``. The thesis moves the pursuer on "a piece-wise linear
trajectory" without saying which; distswarm's pursuer (our choice, named
:func:`herding_point`) inverts (3.31): at each step it moves at its top speed
toward the point from which the repulsion would turn the evader's velocity
toward the target disc T, so its path is piecewise linear, one segment a step.
"""

from __future__ import annotations

import math

import numpy as np

from .._compat import moved

__all__ = ["herding_point", "navigation_velocity"]


def navigation_velocity(
    q_e, q_p, q_G, *, k_ca: float, k_g: float, v_max: float = math.inf
) -> np.ndarray:
    """Eq. (3.31) as read in the notes, saturated at ``v_max``; zero once at the goal.

    Parameters
    ----------
    q_e : ndarray (2,)
        Evader position (an array: the code subtracts, without conversion).
    q_p : ndarray (2,)
        Pursuer position; the repulsion term is dropped when ``q_p == q_e``.
    q_G : ndarray (2,)
        The evader's goal; the attraction term is dropped when ``q_e == q_G``.
    k_ca : float
        Gain k_ca of the repulsion ``k_ca (q_e − q_p)/‖q_e − q_p‖²`` (keyword-only).
    k_g : float
        Gain k_g of the attraction ``−k_g (q_e − q_G)/‖q_e − q_G‖``, a speed
        (keyword-only).
    v_max : float, optional
        Speed limit: a velocity faster than it is scaled down to it, direction
        kept (default ``inf``: no limit).

    Returns
    -------
    ndarray (2,)
        The evader's velocity u_e of eq. (3.31), of norm at most ``v_max``.
    """
    d_p = q_e - q_p
    d_g = q_e - q_G
    n_p, n_g = float(d_p @ d_p), math.hypot(d_g[0], d_g[1])
    u = np.zeros(2)
    if n_p > 0:
        u += k_ca * d_p / n_p
    if n_g > 0:
        u -= k_g * d_g / n_g
    s = math.hypot(u[0], u[1])
    return u * (v_max / s) if s > v_max else u


def herding_point(q_e, q_G, c_T, *, k_ca: float, k_g: float) -> np.ndarray:
    """Where the pursuer must stand for (3.31) to point the evader at ``c_T`` with speed k_g.

    The repulsion must equal ``a = k_g ê(c_T − q_e) + k_g ê(q_e − q_G)`` (the wanted
    velocity minus the goal term), and ``k_ca (q_e − q_p)/‖q_e − q_p‖² = a`` gives
    ``q_p = q_e − k_ca a / ‖a‖²``.

    Parameters
    ----------
    q_e : ndarray (2,)
        Evader position (an array: the code subtracts, without conversion).
    q_G : ndarray (2,)
        The evader's goal.
    c_T : ndarray (2,)
        Centre of the target disc T the evader is to be herded to.
    k_ca : float
        The evader's repulsion gain k_ca of eq. (3.31) (keyword-only).
    k_g : float
        The evader's attraction gain k_g of eq. (3.31) (keyword-only).

    Returns
    -------
    ndarray (2,)
        The pursuer position ``q_p``; when no repulsion is wanted (``‖a‖² < 1e-24``)
        a point 1e6 to the +x side of ``q_e`` ("stand far away").
    """
    to_t = c_T - q_e
    nt = math.hypot(to_t[0], to_t[1])
    want = k_g * to_t / nt if nt > 0 else np.zeros(2)
    d_g = q_e - q_G
    ng = math.hypot(d_g[0], d_g[1])
    a = want + (k_g * d_g / ng if ng > 0 else 0.0)
    na = float(a @ a)
    if na < 1e-24:
        return q_e + np.array([1e6, 0.0])  # no repulsion wanted: stand far away
    return q_e - k_ca * a / na


_MOVED = {"NavigationRun": "distswarm.sim.navigation", "run_navigation": "distswarm.sim.navigation"}

__getattr__ = moved(__name__, _MOVED)  # the old names, with a DeprecationWarning
