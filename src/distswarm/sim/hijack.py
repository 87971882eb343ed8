"""One evader, one pursuer: set up, run and measure the hijack (thesis §3.3-3.4).

:func:`run_hijack` takes a :class:`~distswarm.params.HijackParams` (what a
scenario, a sweep task and the CLI all build), builds the evader (:class:`AvoidingUnicycle`) and the
pursuer (:class:`HijackingPursuer`), and runs them on the unicycle runner.
The pursuer's start is given in the evader's frame, as in Fig. 3.6, either
explicitly or as a pose of the guard set C. :func:`hijack_metrics` turns the
record into numbers. The thesis gives no R_pz, speeds, gains, Δt or N
(reading notes); the defaults here are distswarm's, in units of R_pz and v_e.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from ..avoidance.evader import AvoidingUnicycle, CollisionAvoidance, Navigator
from ..errors import ParameterError
from ..geometry import wrap_angle
from ..params import HijackParams
from ..pursuit.guard import approach_target, guard_pose, to_global
from ..pursuit.mpc import ApproachMPC, ForcingMPC
from ..pursuit.pursuer import HijackingPursuer
from ..records import EventKind
from .unicycle import UnicycleResult, simulate_unicycles

__all__ = ["HIJACK_DEFAULTS", "hijack_metrics", "run_hijack"]

#: The hijack's defaults, by name (read-only view of :class:`distswarm.params.HijackParams`).
HIJACK_DEFAULTS = MappingProxyType(HijackParams.defaults())


def run_hijack(
    params: HijackParams | None = None, *, seed: int | None = None, rng=None, pursuer=None
) -> UnicycleResult:
    """Run the hijack of thesis §3.4: the forcing MPC pursuer against the avoiding evader.

    Parameters
    ----------
    params : HijackParams, optional
        Every parameter of the run (default ``HijackParams()``, the Fig. 3.9
        set-up); e.g. ``run_hijack(HijackParams(method="ltv", t_final=12.0))``.
    seed, rng : optional
        Randomness of the stochastic avoidance policies (``rng`` wins), recorded
        as the run's seed.
    pursuer : callable, optional
        ``pursuer(evader, forcing, approach, u0)`` returns the pursuer agent (default
        :class:`~distswarm.pursuit.HijackingPursuer` ``(0, forcing, approach, u0=u0)``):
        the evader agent (:class:`~distswarm.avoidance.AvoidingUnicycle`) and the MPCs
        this function built, for a study of an attacker that models the evader
        otherwise (a subclass overriding ``read_mode``).

    Returns
    -------
    UnicycleResult
        Evader (agent 0) and pursuer (agent 1); ``parameters`` holds
        ``params.to_dict()``.

    Examples
    --------
    A short run with a small MPC horizon:

    >>> import distswarm as ds
    >>> res = ds.run_hijack(ds.HijackParams(t_final=1.0, horizon=5))
    >>> print(res.status, res.system, res.n, res.poses.shape)
    final_time pursuit 2 (11, 2, 3)
    """
    if params is None:
        params = HijackParams()
    elif not isinstance(params, HijackParams):
        raise ParameterError(
            f"params must be a distswarm.params.HijackParams, got {type(params).__name__}"
        )
    p = params.to_dict()
    R, ve = float(p["R_pz"]), float(p["v_e"])
    R_ev = R * (1.0 + p["margin"])
    avoid = CollisionAvoidance(
        R_pz=R,
        margin=p["margin"],
        policy=p["policy"],
        margin_spread=p["margin_spread"],
        boundary=p["boundary"],
        feedforward=p["feedforward"],
    )
    evader = AvoidingUnicycle(
        ve, Navigator(heading=p["phi_E"]), avoid, gain=p["gain"], omega_max=p["omega_e_max"]
    )
    forcing = ForcingMPC(
        target_heading=p["phi_T"],
        desired_heading=p["phi_E"],
        v_e=ve,
        gain=p["gain"],
        omega_e_max=p["omega_e_max"],
        R_evader=R_ev,
        R_pz=R,
        side=p["side"],
        boundary=p["boundary"],
        horizon=p["horizon"],
        dt=p["dt"],
        v_bounds=(0.0, p["v_p_max"]),
        omega_max=p["omega_p_max"],
        R=(0.0, 0.0, p["weight_heading"]),
        Q=(p["weight_du"], p["weight_du"]),
        method=p["method"],
        qp_solver=p["qp_solver"],
    )
    approach = None
    if p["approach"]:
        target = approach_target(
            p["approach_distance"], R_ev, inside=p["approach_inside"], side=p["side"]
        )
        approach = ApproachMPC(
            target=target,
            v_e=ve,
            horizon=p["horizon"],
            dt=p["dt"],
            v_bounds=(0.0, min(p["v_p_max"], p["approach_speed"] * ve)),
            omega_max=p["omega_p_max"],
            R=(10.0, 10.0, 10.0),
            Q=(0.01, 0.01),
        )
    e0 = np.array([0.0, 0.0, p["phi_E"]])
    if p["start"] == "guard":
        rel = guard_pose(
            p["guard_distance"], p["guard_heading"], ve, p["v_p"], R_ev, side=p["side"]
        )
    else:  # "pose" (HijackParams checks the choice)
        rel = np.array([p["start_x"], p["start_y"], p["start_heading"]])
    d0 = math.hypot(rel[0], rel[1])
    if not d0 > R:
        raise ParameterError(
            f"the pursuer starts within R_pz={R:g} of the evader (distance {d0:.6g}): "
            "give a start farther away"
        )
    u0 = (p["v_p"], 0.0)
    if pursuer is None:
        agent = HijackingPursuer(0, forcing, approach, u0=u0)
    else:
        agent = pursuer(evader, forcing, approach, u0)
        if not isinstance(agent, HijackingPursuer):
            raise ParameterError(
                f"pursuer must return a HijackingPursuer, got {type(agent).__name__}"
            )
    poses0 = np.array([e0, to_global(e0, rel)])
    res = simulate_unicycles(
        poses0,
        [evader, agent],
        dt=p["dt"],
        t_final=p["t_final"],
        R_pz=R,
        speeds0=[ve, p["v_p"]],
        rng=rng,
        seed=seed,
        stop_when_done=False,
        parameters=p,
    )
    res.system, res.params = "pursuit", params
    return res


def hijack_metrics(res: UnicycleResult, *, tolerance: float = 0.02, hold: float = 5.0) -> dict:
    """Numbers of a hijack run.

    ``captured``: the evader's heading within ``tolerance`` of φ_T for the
    last ``hold`` seconds of the run; ``capture_time``: the first time after
    which it stays within tolerance (NaN if never); the heading error over
    that final window; the smallest separation; the pursuer's solve times
    (mean, max, real-time factor = mean / dt) and failed solves; the evader's
    lateral offset from its nominal straight path at the end.

    Parameters
    ----------
    res : UnicycleResult
        A run of :func:`run_hijack` (evader agent 0, pursuer agent 1);
        ``res.parameters`` must hold ``phi_T``, ``phi_E`` and ``dt``.
    tolerance : float, optional
        Heading tolerance in radians around φ_T (default 0.02).
    hold : float, optional
        Length in seconds of the final window over which the heading must stay
        within ``tolerance`` (default 5.0; a window longer than the run is all of it).

    Returns
    -------
    dict
        ``captured``, ``capture_time`` (s), ``final_heading_error``,
        ``max_heading_error_hold`` and ``mean_heading_error_hold`` (rad),
        ``min_distance``, ``separation_kept``, ``solves``, ``failed_solves``,
        ``mean_solve_time`` and ``max_solve_time`` (wall s), ``max_solve_time_warm`` and
        ``p99_solve_time_warm`` (over the solves after the first, the cold start),
        ``backups`` (backup manoeuvres applied), ``real_time_factor``,
        ``switch_time`` (s of the first ``mode_switch`` event, NaN if none),
        ``forcing_fraction`` (share of the records in ``"force"`` mode) and
        ``lateral_offset`` (signed, positive to the left of the nominal path).
    """
    p = res.parameters
    phi_T, dt = p["phi_T"], p["dt"]
    err = np.abs(wrap_angle(res.poses[:, 0, 2] - phi_T))
    within = err <= tolerance
    last_out = np.nonzero(~within)[0]
    k_cap = 0 if last_out.size == 0 else int(last_out[-1]) + 1
    capture_time = float(res.times[k_cap]) if k_cap < len(res.times) else math.nan
    window = res.times >= res.times[-1] - hold
    st = res.info.get("solve_time", np.full((len(res.times), 2), np.nan))[:, 1]
    st = st[np.isfinite(st)]
    ok = res.info.get("solve_ok", np.full((len(res.times), 2), np.nan))[:, 1]
    mode = res.info.get("mode", np.full((len(res.times), 2), np.nan))[:, 1]
    sw = res.events_of(EventKind.MODE_SWITCH)
    e = res.poses[:, 0, :2]
    nominal = np.array([math.cos(p["phi_E"]), math.sin(p["phi_E"])])
    offset = float(nominal[0] * e[-1, 1] - nominal[1] * e[-1, 0])
    return {
        "captured": bool(np.all(within[window])),
        "capture_time": capture_time,
        "final_heading_error": float(err[-1]),
        "max_heading_error_hold": float(err[window].max()),
        "mean_heading_error_hold": float(err[window].mean()),
        "min_distance": float(np.min(res.min_distance)),
        "separation_kept": res.separation_kept,
        "solves": int(st.size),
        "failed_solves": int(np.sum(ok[np.isfinite(ok)] == 0)),
        "mean_solve_time": float(st.mean()) if st.size else math.nan,
        "max_solve_time": float(st.max()) if st.size else math.nan,
        "max_solve_time_warm": float(st[1:].max()) if st.size > 1 else math.nan,
        "p99_solve_time_warm": float(np.percentile(st[1:], 99)) if st.size > 1 else math.nan,
        "backups": len(res.events_of(EventKind.BACKUP)),
        "real_time_factor": float(st.mean() / dt) if st.size else math.nan,
        "switch_time": float(sw[0].time) if sw else math.nan,
        "forcing_fraction": float(np.nanmean(mode)) if np.any(np.isfinite(mode)) else math.nan,
        "lateral_offset": offset,
    }
