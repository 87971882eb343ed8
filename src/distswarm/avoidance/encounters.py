"""Random encounters for the evader's safety filter: non-adversarial straight-line traffic.

Each intruder is put on a collision course with the evader's nominal path: it
would pass within ``offset·R_pz`` of the evader at a time drawn in
``meet_time``, flying straight at a speed drawn in ``speed_range·v_e`` and a
uniform heading, and starts at least ``min_start·R_pz`` from the evader. The
goal is ``goal_distance·R_pz`` ahead and counts as reached within
``goal_tolerance·R_pz``: with a tolerance below the turning radius v_e/ω_max
the unicycle can orbit its goal.
"""

from __future__ import annotations

import math

import numpy as np

from .._compat import moved
from .._validate import check_int, check_positive, check_rng
from ..errors import ParameterError
from ..params import BOUNDARY_DEFAULT
from .evader import AvoidingUnicycle, CollisionAvoidance, ConstantVelocity, Navigator

__all__ = ["random_encounter"]


def random_encounter(
    *,
    rng,
    intruders: int = 1,
    R_pz: float = 1.0,
    v_e: float = 1.0,
    policy: str = "deterministic",
    boundary: str = BOUNDARY_DEFAULT,
    feedforward: bool = False,
    margin: float = 0.05,
    gain: float = 2.0,
    omega_max: float = 1.0,
    speed_range=(0.1, 1.0),
    meet_time=(6.0, 14.0),
    offset: float = 0.5,
    min_start: float = 4.0,
    goal_distance: float = 40.0,
    goal_tolerance: float = 1.0,
):
    """``(poses0 (k+1, 3), controllers, speeds0)``: the evader (index 0), then the intruders.

    Parameters
    ----------
    rng : numpy.random.Generator, int, numpy.random.SeedSequence or None
        Randomness of the draws (keyword-only, required; see the module docstring):
        a Generator is used as it is, an int seed or a SeedSequence seeds a fresh
        one, None is fresh entropy (not reproducible).
    intruders : int, optional
        Number k of intruders, >= 1 (default 1).
    R_pz : float, optional
        Protected-zone radius, > 0 (default 1.0): the length unit of ``offset``,
        ``min_start``, ``goal_distance`` and ``goal_tolerance``.
    v_e : float, optional
        The evader's cruise speed, > 0 (default 1.0): the unit of ``speed_range``.
    policy : str, optional
        The evader's avoidance policy, one of
        :data:`~distswarm.avoidance.evader.POLICIES` (default ``"deterministic"``).
    boundary : str, optional
        The gap end eq. (3.12) steers to, one of
        :data:`~distswarm.params.BOUNDARY_RULES` (default
        :data:`~distswarm.params.BOUNDARY_DEFAULT`).
    feedforward : bool, optional
        Whether the evader adds the boundary's rate to its heading law (default False;
        :class:`~distswarm.avoidance.evader.CollisionAvoidance`).
    margin : float, optional
        The evader's cone is computed for ``R_pz·(1 + margin)``, >= 0 (default 0.05).
    gain : float, optional
        The gain γ of the evader's heading law (eq. 3.13), > 0 (default 2.0).
    omega_max : float, optional
        The evader's turn-rate limit in rad/s, > 0 (default 1.0).
    speed_range : (float, float), optional
        ``(lo, hi)``, ``0 <= lo <= hi``: each intruder's speed is drawn uniformly
        in ``[lo, hi]·v_e`` (default ``(0.1, 1.0)``).
    meet_time : (float, float), optional
        ``(lo, hi)`` in seconds: each intruder's meeting time with the evader's
        nominal path is drawn uniformly in it (default ``(6.0, 14.0)``).
    offset : float, optional
        The meeting point lies a uniform ``[−offset, offset]·R_pz`` off the
        evader's nominal position at the meeting time (default 0.5).
    min_start : float, optional
        Each intruder starts at least ``min_start·R_pz`` from the evader's start
        (the origin) and at least ``2·R_pz`` from the other intruders (default 4.0).
    goal_distance : float, optional
        The evader's goal is at ``(goal_distance·R_pz, 0)``, straight ahead of its
        start heading 0 (default 40.0).
    goal_tolerance : float, optional
        The goal counts as reached within ``goal_tolerance·R_pz`` (default 1.0).

    Returns
    -------
    poses0 : ndarray (k+1, 3)
        Initial ``[x, y, heading]``: the evader at the origin with heading 0,
        then the intruders.
    controllers : list
        An :class:`~distswarm.avoidance.evader.AvoidingUnicycle` for the evader,
        then one :class:`~distswarm.avoidance.evader.ConstantVelocity` (straight
        line) per intruder.
    speeds0 : ndarray (k+1,)
        The initial speeds: ``v_e``, then the intruders' drawn speeds.

    Raises
    ------
    ParameterError
        For an invalid ``rng``, ``intruders``, ``R_pz``, ``v_e`` or ``speed_range``
        (and, from the evader's controller, ``policy``, ``margin``, ``gain`` or
        ``omega_max``), or when the intruders cannot be placed within
        ``10 000·k`` draws.
    """
    rng = check_rng(rng)
    k = check_int("intruders", intruders, minimum=1)
    R, ve = check_positive("R_pz", R_pz), check_positive("v_e", v_e)
    lo, hi = (float(s) for s in speed_range)
    if not 0 <= lo <= hi:
        raise ParameterError(f"speed_range must be 0 <= lo <= hi, got {speed_range!r}")
    poses, speeds = [[0.0, 0.0, 0.0]], [ve]
    ev = AvoidingUnicycle(
        ve,
        Navigator.to_goal([goal_distance * R, 0.0], tolerance=goal_tolerance * R),
        CollisionAvoidance(
            R_pz=R, margin=margin, policy=policy, boundary=boundary, feedforward=feedforward
        ),
        gain=gain,
        omega_max=omega_max,
    )
    ctrls = [ev]
    for _ in range(10_000 * k):
        if len(poses) == k + 1:
            break
        tc, vp, psi = (
            rng.uniform(*meet_time),
            rng.uniform(lo, hi) * ve,
            rng.uniform(-math.pi, math.pi),
        )
        meet = np.array([ve * tc, rng.uniform(-offset, offset) * R])
        start = meet - vp * tc * np.array([math.cos(psi), math.sin(psi)])
        if np.hypot(*start) < min_start * R or any(
            np.hypot(*(start - np.array(q[:2]))) < 2 * R for q in poses[1:]
        ):
            continue
        poses.append([start[0], start[1], psi])
        speeds.append(vp)
        ctrls.append(ConstantVelocity(vp))
    if len(poses) < k + 1:  # (checked after the loop: the last draw may place the last one)
        raise ParameterError(
            f"could not place the {k} intruders in {10_000 * k} draws; "
            "loosen min_start or meet_time"
        )
    return np.array(poses), ctrls, np.array(speeds)


_MOVED = {
    "encounter_metrics": "distswarm.sim.encounters",
    "run_encounter": "distswarm.sim.encounters",
}

__getattr__ = moved(__name__, _MOVED)  # the old names, with a DeprecationWarning
