"""Run the navigation-function evader and its herding pursuer (thesis §3.5, eqs. 3.30-3.31).

The laws are :func:`distswarm.avoidance.navigation.navigation_velocity` and
:func:`~distswarm.avoidance.navigation.herding_point`; :func:`run_navigation`
steps them in discrete time and records a :class:`NavigationRun`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._validate import check_int, check_positive, check_vector
from ..avoidance.navigation import herding_point, navigation_velocity
from ..records import RecordedRun, Status

__all__ = ["NavigationRun", "run_navigation"]


@dataclass
class NavigationRun(RecordedRun):
    """A recorded §3.5 run: evader and pursuer paths (T, 2), times, where T was reached.

    File (netCDF-4, format ``distswarm-navigation/2``): ``evader`` and
    ``pursuer`` (time, coord), the attributes ``reached_target``,
    ``time_in_target`` (NaN: never) and ``min_target_distance``, and those of
    every run file (:mod:`distswarm.records`). Status ``arrived``: the evader
    reached its goal q_G; ``final_time``: the steps ran out first. A herded run
    may carry its baseline, the evader's path with the pursuer still
    (:meth:`with_baseline`; variable ``baseline_evader`` (baseline_time, coord)
    and attributes ``baseline_reached_target``, ``baseline_min_target_distance``),
    so that its figure and its claim (herded into T, not alone) come from the
    file alone.

    Parameters
    ----------
    times : ndarray, shape (T,)
        The record times.
    evader : ndarray, shape (T, 2)
        The evader's position at each record.
    pursuer : ndarray, shape (T, 2)
        The pursuer's position at each record.
    reached_target : bool
        Whether the evader entered the target set T.
    time_in_target : float
        The first time inside T (NaN if never).
    min_target_distance : float
        The closest approach of the evader to c_T, the target's centre.
    baseline : NavigationRun, optional
        The same start with the pursuer still (None: no baseline kept).
    events : list of Event
        The run's events in time order (:class:`~distswarm.records.Event`).
    status : Status
        Why the run ended.
    message : str
        How the run ended, in words (e.g. ``"reached t_final"``).
    parameters : dict
        What the run function used, JSON-ready: enough to replay the run.
    seed : int or None
        The seed recorded for provenance, None where the run was given none.
    version : str
        The distswarm version that made the run.
    system : str
        The system simulated (as :class:`~distswarm.records.RecordedRun` lists them).
    params : Params or None
        The system's parameter dataclass, where the run was made from one.
    """

    FORMAT = "distswarm-navigation"

    times: np.ndarray
    evader: np.ndarray
    pursuer: np.ndarray
    reached_target: bool
    time_in_target: float  #: first time inside T (NaN if never)
    min_target_distance: float  #: closest approach of the evader to c_T
    baseline: NavigationRun | None = None  #: the same start with the pursuer still

    def with_baseline(self, alone: NavigationRun) -> NavigationRun:
        """This run with ``alone`` (``herd=False``) as its baseline, kept in its file.

        Parameters
        ----------
        alone : NavigationRun
            The run of the same start with the pursuer still (``herd=False``).

        Returns
        -------
        NavigationRun
            A copy of this run whose ``baseline`` is ``alone``.
        """
        return dataclasses.replace(self, baseline=alone)

    def _layout(self):
        data = {
            "evader": (("time", "coord"), self.evader),
            "pursuer": (("time", "coord"), self.pursuer),
        }
        coords = {"time": self.times, "coord": ["x", "y"]}
        attrs = {
            "reached_target": int(self.reached_target),
            "time_in_target": self.time_in_target,
            "min_target_distance": self.min_target_distance,
        }
        b = self.baseline
        if b is not None:
            data["baseline_evader"] = (("baseline_time", "coord"), b.evader)
            coords["baseline_time"] = b.times
            attrs["baseline_reached_target"] = int(b.reached_target)
            attrs["baseline_time_in_target"] = b.time_in_target
            attrs["baseline_min_target_distance"] = b.min_target_distance
        return data, coords, attrs

    @classmethod
    def _system_v1(cls, parameters):
        return "navigation"

    @classmethod
    def _from_layout(cls, ds, version, common):
        if version == 1:  # format 1 recorded no status: did the evader stop at its goal?
            gap = ds["evader"].values[-1] - np.asarray(common["parameters"]["q_G"])
            arrived = math.hypot(*gap) <= 0.1  # the stop_distance format 1 ran with
            common = {
                **common,
                "status": Status.ARRIVED if arrived else Status.FINAL_TIME,
                "message": f"{ds.sizes['time'] - 1} steps",
            }
        baseline = None
        if "baseline_evader" in ds:
            e = ds["baseline_evader"].values
            p = {**common["parameters"], "herd": False}
            baseline = cls(
                times=ds["baseline_time"].values.astype(np.float64),
                evader=e,
                pursuer=np.repeat(np.asarray(p["q_p0"], float)[None], len(e), axis=0),
                reached_target=bool(ds.attrs["baseline_reached_target"]),
                time_in_target=float(ds.attrs["baseline_time_in_target"]),
                min_target_distance=float(ds.attrs["baseline_min_target_distance"]),
                parameters=p,
                system="navigation",
            )
        return cls(
            times=ds["time"].values.astype(np.float64),
            evader=ds["evader"].values,
            pursuer=ds["pursuer"].values,
            reached_target=bool(ds.attrs["reached_target"]),
            time_in_target=float(ds.attrs["time_in_target"]),
            min_target_distance=float(ds.attrs["min_target_distance"]),
            baseline=baseline,
            **common,
        )


def run_navigation(
    *,
    q_e0,
    q_p0,
    q_G,
    target_center,
    target_radius: float,
    k_ca: float = 1.0,
    k_g: float = 1.0,
    v_max: float = 2.0,
    v_p: float = 1.5,
    dt: float = 0.05,
    steps: int = 400,
    herd: bool = True,
    stop_distance: float = 0.1,
) -> NavigationRun:
    """Run the §3.5 scenario; ``herd=False`` leaves the pursuer still (the baseline).

    Parameters
    ----------
    q_e0 : array_like (2,)
        The evader's start.
    q_p0 : array_like (2,)
        The pursuer's start.
    q_G : array_like (2,)
        The evader's goal q_G (eq. 3.31).
    target_center : array_like (2,)
        Centre c_T of the target disc T.
    target_radius : float
        Radius of T, > 0.
    k_ca : float, optional
        Repulsion gain k_ca of eq. (3.31), >= 0 (default 1.0).
    k_g : float, optional
        Attraction gain k_g of eq. (3.31), > 0 (default 1.0).
    v_max : float, optional
        The evader's speed limit, finite and > 0 (default 2.0).
    v_p : float, optional
        The pursuer's top speed, > 0 (default 1.5): it moves at most ``v_p·dt`` a
        step toward :func:`~distswarm.avoidance.navigation.herding_point`.
    dt : float, optional
        Time step Δt of eq. (3.30), > 0 (default 0.05).
    steps : int, optional
        Most steps to run, >= 1 (default 400).
    herd : bool, optional
        Whether the pursuer herds (default True); it stops once the evader has
        entered T. False keeps it at ``q_p0``.
    stop_distance : float, optional
        The run ends (status ``arrived``) once the evader is within it of q_G,
        >= 0 (default 0.1).

    Returns
    -------
    NavigationRun
        The paths (one record per step, times ``k·dt``), whether and when the
        evader entered T, its closest approach to c_T, and the parameters.

    Raises
    ------
    ParameterError
        For a position that is not a finite 2-vector, or a parameter out of the
        bounds above.
    """
    qe, qp = check_vector("q_e0", q_e0).copy(), check_vector("q_p0", q_p0).copy()
    qG, cT = check_vector("q_G", q_G), check_vector("target_center", target_center)
    rT = check_positive("target_radius", target_radius)
    k_ca, k_g = check_positive("k_ca", k_ca, allow_zero=True), check_positive("k_g", k_g)
    v_max, v_p = check_positive("v_max", v_max), check_positive("v_p", v_p)
    dt = check_positive("dt", dt)
    steps = check_int("steps", steps, minimum=1)
    stop_distance = check_positive("stop_distance", stop_distance, allow_zero=True)
    E, P = [qe.copy()], [qp.copy()]
    t_in = math.nan
    status, message = Status.FINAL_TIME, f"ran {steps} steps"
    start = dict(q_e0=qe.tolist(), q_p0=qp.tolist())
    for k in range(steps):
        if herd and math.isnan(t_in):
            goal = herding_point(qe, qG, cT, k_ca=k_ca, k_g=k_g)
            step = goal - qp
            n = math.hypot(step[0], step[1])
            qp = goal.copy() if n <= v_p * dt else qp + step * (v_p * dt / n)
        u = navigation_velocity(qe, qp, qG, k_ca=k_ca, k_g=k_g, v_max=v_max)
        qe = qe + u * dt  # (3.30)
        E.append(qe.copy())
        P.append(qp.copy())
        if math.isnan(t_in) and math.hypot(*(qe - cT)) <= rT:
            t_in = (k + 1) * dt
        if math.hypot(*(qe - qG)) <= stop_distance:
            status, message = Status.ARRIVED, f"the evader reached q_G at step {k + 1}"
            break
    E, P = np.array(E), np.array(P)
    dist = np.hypot(*(E - cT).T)
    return NavigationRun(
        times=np.arange(len(E)) * dt,
        evader=E,
        pursuer=P,
        reached_target=not math.isnan(t_in),
        time_in_target=t_in,
        min_target_distance=float(dist.min()),
        status=status,
        message=message,
        system="navigation",
        parameters=dict(
            **start,
            stop_distance=float(stop_distance),
            k_ca=k_ca,
            k_g=k_g,
            v_max=v_max,
            v_p=v_p,
            dt=dt,
            steps=steps,
            herd=herd,
            target_radius=rT,
            target_center=cT.tolist(),
            q_G=qG.tolist(),
        ),
    )
