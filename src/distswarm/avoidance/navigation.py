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
from dataclasses import dataclass

import numpy as np

from .._validate import check_int, check_positive, check_vector
from ..records import RecordedRun, Status

__all__ = ["NavigationRun", "herding_point", "navigation_velocity", "run_navigation"]


def navigation_velocity(
    q_e, q_p, q_G, *, k_ca: float, k_g: float, v_max: float = math.inf
) -> np.ndarray:
    """Eq. (3.31) as read in the notes, saturated at ``v_max``; zero once at the goal."""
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


@dataclass
class NavigationRun(RecordedRun):
    """A recorded §3.5 run: evader and pursuer paths (T, 2), times, where T was reached.

    File (netCDF-4, format ``distswarm-navigation/2``): ``evader`` and
    ``pursuer`` (time, coord), the attributes ``reached_target``,
    ``time_in_target`` (NaN: never) and ``min_target_distance``, and those of
    every run file (:mod:`distswarm.records`). Status ``arrived``: the evader
    reached its goal q_G; ``final_time``: the steps ran out first.
    """

    FORMAT = "distswarm-navigation"

    times: np.ndarray
    evader: np.ndarray
    pursuer: np.ndarray
    reached_target: bool
    time_in_target: float  #: first time inside T (NaN if never)
    min_target_distance: float  #: closest approach of the evader to c_T

    def _layout(self):
        data = {
            "evader": (("time", "coord"), self.evader),
            "pursuer": (("time", "coord"), self.pursuer),
        }
        attrs = {
            "reached_target": int(self.reached_target),
            "time_in_target": self.time_in_target,
            "min_target_distance": self.min_target_distance,
        }
        return data, {"time": self.times, "coord": ["x", "y"]}, attrs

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
        return cls(
            times=ds["time"].values.astype(np.float64),
            evader=ds["evader"].values,
            pursuer=ds["pursuer"].values,
            reached_target=bool(ds.attrs["reached_target"]),
            time_in_target=float(ds.attrs["time_in_target"]),
            min_target_distance=float(ds.attrs["min_target_distance"]),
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
    """Run the §3.5 scenario; ``herd=False`` leaves the pursuer still (the baseline)."""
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
