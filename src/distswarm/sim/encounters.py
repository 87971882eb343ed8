"""Run and measure a random encounter (thesis Ch. 3): the evader's safety filter in traffic.

:func:`run_encounter` draws an encounter (:func:`distswarm.avoidance.encounters.random_encounter`)
and runs it on the unicycle runner; :func:`encounter_metrics` measures it.
"""

from __future__ import annotations

import math

import numpy as np

from ..avoidance.encounters import random_encounter
from ..errors import ParameterError
from ..params import EncounterParams
from .unicycle import UnicycleResult, simulate_unicycles

__all__ = ["encounter_metrics", "run_encounter"]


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

    Returns
    -------
    UnicycleResult
        The evader (agent 0, its goal along +x) and the intruders, of system
        ``"avoidance"``; it runs to ``t_final`` (the evader stops at its goal), and
        ``parameters`` holds ``params.to_dict()`` with ``kind="encounter"``.

    Examples
    --------
    >>> import distswarm as ds
    >>> res = ds.run_encounter(ds.EncounterParams(intruders=1, t_final=2.0), seed=0)
    >>> print(res.status, res.system, res.n, res.poses.shape)
    final_time avoidance 2 (21, 2, 3)
    """
    if params is None:
        params = EncounterParams()
    elif not isinstance(params, EncounterParams):
        raise ParameterError(
            f"params must be a distswarm.params.EncounterParams, got {type(params).__name__}"
        )
    rng = np.random.default_rng(seed)
    poses, ctrls, speeds = random_encounter(
        rng=rng,
        intruders=params.intruders,
        R_pz=params.R_pz,
        policy=params.policy,
        boundary=params.boundary,
        feedforward=params.feedforward,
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

    Parameters
    ----------
    res : UnicycleResult
        A run of :func:`run_encounter` (the evader is agent 0, its goal along +x);
        ``res.parameters`` must hold ``dt``.

    Returns
    -------
    dict
        ``min_distance`` (smallest evader-intruder distance at the records),
        ``separation_kept`` (no collision event of the evader while under way),
        ``time_avoiding`` (s with ν = 1), ``max_heading_excursion`` (rad, largest
        ``|heading|``), ``cross_track_end`` (final y), ``path_length``,
        ``path_added``, ``time_to_goal`` (s), ``blocked_steps`` (control periods
        in which every heading collided), ``inside_fraction`` and
        ``inside_pz_fraction``.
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
