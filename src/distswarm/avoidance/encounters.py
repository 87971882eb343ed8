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

from .._validate import check_int, check_positive, check_rng
from ..errors import ParameterError
from ..params import EncounterParams
from ..sim.unicycle import UnicycleResult, simulate_unicycles
from .evader import AvoidingUnicycle, CollisionAvoidance, ConstantVelocity, Navigator

__all__ = ["encounter_metrics", "random_encounter", "run_encounter"]


def random_encounter(
    rng,
    *,
    intruders: int = 1,
    R_pz: float = 1.0,
    v_e: float = 1.0,
    policy: str = "deterministic",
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
    """``(poses0 (k+1, 3), controllers, speeds0)``: the evader (index 0), then the intruders."""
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
        CollisionAvoidance(R_pz=R, margin=margin, policy=policy),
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
    else:
        raise ParameterError("could not place the intruders; loosen min_start or meet_time")
    return np.array(poses), ctrls, np.array(speeds)


def run_encounter(params: EncounterParams | None = None, *, seed: int) -> UnicycleResult:
    """One random encounter (:func:`random_encounter`, seeded) run on the unicycle runner.

    Parameters
    ----------
    params : EncounterParams, optional
        Intruders, policy, R_pz, control period and final time (default
        ``EncounterParams()``).
    seed : int
        ``numpy.random.default_rng(seed)`` draws the encounter and the policy's
        randomness.
    """
    if params is None:
        params = EncounterParams()
    elif not isinstance(params, EncounterParams):
        raise ParameterError(
            f"params must be a distswarm.params.EncounterParams, got {type(params).__name__}"
        )
    rng = np.random.default_rng(seed)
    poses, ctrls, speeds = random_encounter(
        rng, intruders=params.intruders, R_pz=params.R_pz, policy=params.policy
    )
    res = simulate_unicycles(
        poses,
        ctrls,
        dt=params.dt,
        t_final=params.t_final,
        R_pz=params.R_pz,
        speeds0=speeds,
        rng=rng,
        seed=seed,
        stop_when_done=False,
        parameters={"kind": "encounter", **params.to_dict()},
    )
    res.system, res.params = "avoidance", params
    return res


def encounter_metrics(res: UnicycleResult) -> dict:
    """The evader's (agent 0) separation, time avoiding, heading excursion and its cost.

    Everything is measured while the evader is under way: once at its goal it
    stops (``stop_at_goal``) and is no longer avoiding anything, so traffic that
    runs into it afterwards is not counted. ``path_added``: path length minus
    the straight distance from start to end (the detour); ``time_to_goal``: when
    it reached its goal (NaN if not); ``inside_fraction`` and
    ``inside_pz_fraction``: the share of its avoiding control periods that began
    with its heading inside B_ep, of the inflated radius it avoids and of R_pz
    itself (NaN if it never avoided; the thesis assumes "φe ∉ B_ep at all times").
    """
    t_goal = next(
        (e.time for e in res.events if e.kind.value == "goal_reached" and e.i == 0), math.nan
    )
    end = len(res.times) if math.isnan(t_goal) else int(np.searchsorted(res.times, t_goal)) + 1
    P = res.poses[:end]
    d = np.hypot(P[:, 1:, 0] - P[:, :1, 0], P[:, 1:, 1] - P[:, :1, 1])
    path = float(np.sum(np.hypot(*np.diff(P[:, 0, :2], axis=0).T)))
    nu = res.info.get("nu", np.zeros((len(res.times), 1)))[: end - 1, 0]
    avoiding = nu > 0

    def share(key):
        rec = res.info.get(key)
        if rec is None or not avoiding.any():
            return math.nan
        return float(np.mean(rec[: end - 1, 0][avoiding]))

    dt = float(res.parameters["dt"])
    t_end = res.times[end - 1]
    return {
        "min_distance": float(d.min()),
        "separation_kept": not any(
            e.kind.value == "collision" and 0 in (e.i, e.j) and e.time <= t_end for e in res.events
        ),
        "time_avoiding": float(np.nansum(nu) * dt),
        "max_heading_excursion": float(np.max(np.abs(P[:, 0, 2]))),
        "cross_track_end": float(P[-1, 0, 1]),
        "path_length": path,
        "path_added": path - float(np.hypot(*(P[-1, 0, :2] - P[0, 0, :2]))),
        "time_to_goal": t_goal,
        "blocked_steps": int(np.nansum(res.info.get("blocked", np.zeros((1, 1)))[: end - 1, 0])),
        "inside_fraction": share("inside"),
        "inside_pz_fraction": share("inside_pz"),
    }
