"""One evader, one pursuer: set up, run and measure the hijack (thesis §3.3-3.4).

:func:`run_hijack` takes flat keyword parameters (what a scenario, a sweep
task or the CLI gives), builds the evader (:class:`AvoidingUnicycle`) and the
pursuer (:class:`HijackingPursuer`), and runs them on the unicycle runner.
The pursuer's start is given in the evader's frame, as in Fig. 3.6, either
explicitly or as a pose of the guard set C. :func:`hijack_metrics` turns the
record into numbers. The thesis gives no R_pz, speeds, gains, Δt or N
(reading notes); the defaults here are distswarm's, in units of R_pz and v_e.
"""

from __future__ import annotations

import math

import numpy as np

from ..avoidance.evader import AvoidingUnicycle, CollisionAvoidance, Navigator
from ..errors import ParameterError
from ..geometry import wrap_angle
from ..sim.result import EventKind
from ..sim.unicycle import UnicycleResult, simulate_unicycles
from .guard import guard_pose, to_global
from .mpc import ApproachMPC, ForcingMPC
from .pursuer import HijackingPursuer

__all__ = ["HIJACK_DEFAULTS", "approach_target", "hijack_metrics", "run_hijack"]

HIJACK_DEFAULTS = dict(
    R_pz=1.0,
    v_e=1.0,
    phi_E=0.7,  # the evader's heading and its own desired heading φ0 (Fig. 3.9)
    phi_T=1.25,  # the target heading (Fig. 3.9-3.10)
    gain=2.0,
    omega_e_max=1.0,
    margin=0.05,
    policy="deterministic",
    margin_spread=0.5,
    v_p=0.8,  # the pursuer's starting speed
    v_p_max=1.0,
    omega_p_max=2.0,
    start="guard",  # "guard": a pose of C (guard_distance, guard_heading); "pose": start_x/y/..
    guard_distance=3.0,
    guard_heading=math.pi - 0.5,
    start_x=6.0,
    start_y=-3.0,
    start_heading=0.0,
    approach=False,
    approach_distance=3.0,
    approach_inside=0.05,
    approach_speed=0.95,  # the approach's top speed, as a fraction of v_e (see approach_target)
    method="nlp",
    qp_solver="osqp",  # the LTV method's QP solver: "osqp" or "qpoases"
    horizon=20,
    dt=0.1,
    t_final=30.0,
    side=1,
    weight_heading=10.0,
    weight_du=1.0,
)


def approach_target(distance, R_evader, *, inside: float = 0.05, side: int = 1) -> np.ndarray:
    """A pose of C the approaching MPC can hold: abreast (φ' = 0), the evader's heading
    ``inside`` radians within the cone (so that closing in switches the evader to ν = 1).

    With φ' = 0 the relative velocity is along the evader's heading for any v_p < v_e, so
    the guard bearing is ``−s·asin(R/d)`` (eq. 3.16 with w' along the x axis). At v_p = v_e
    there is no relative motion and no conflict, which is why the approach runs slightly
    slower than the evader (``approach_speed``): the evader closes in and switches.
    """
    if not distance > R_evader:
        raise ParameterError(f"approach_distance must be > R_evader={R_evader:g}, got {distance!r}")
    b = -side * math.asin(R_evader / distance) + side * inside
    return np.array([distance * math.cos(b), distance * math.sin(b), 0.0])


def _params(overrides: dict) -> dict:
    unknown = set(overrides) - set(HIJACK_DEFAULTS)
    if unknown:
        raise ParameterError(
            f"unknown hijack parameter(s) {sorted(unknown)}; "
            f"valid: {', '.join(sorted(HIJACK_DEFAULTS))}"
        )
    return {**HIJACK_DEFAULTS, **overrides}


def run_hijack(*, seed: int | None = None, rng=None, **overrides) -> UnicycleResult:
    """Run the hijack of thesis §3.4 (see :data:`HIJACK_DEFAULTS` for the parameters)."""
    p = _params(overrides)
    R, ve = float(p["R_pz"]), float(p["v_e"])
    R_ev = R * (1.0 + p["margin"])
    avoid = CollisionAvoidance(
        R_pz=R, margin=p["margin"], policy=p["policy"], margin_spread=p["margin_spread"]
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
    elif p["start"] == "pose":
        rel = np.array([p["start_x"], p["start_y"], p["start_heading"]])
    else:
        raise ParameterError(f"start must be 'guard' or 'pose', got start={p['start']!r}")
    pursuer = HijackingPursuer(0, forcing, approach, u0=(p["v_p"], 0.0))
    poses0 = np.array([e0, to_global(e0, rel)])
    return simulate_unicycles(
        poses0,
        [evader, pursuer],
        dt=p["dt"],
        t_final=p["t_final"],
        R_pz=R,
        speeds0=[ve, p["v_p"]],
        rng=rng,
        seed=seed,
        stop_when_done=False,
        parameters={
            k: (float(v) if isinstance(v, int | float) and not isinstance(v, bool) else v)
            for k, v in p.items()
        },
    )


def hijack_metrics(res: UnicycleResult, *, tolerance: float = 0.02, hold: float = 5.0) -> dict:
    """Numbers of a hijack run.

    ``captured``: the evader's heading within ``tolerance`` of φ_T for the
    last ``hold`` seconds of the run; ``capture_time``: the first time after
    which it stays within tolerance (NaN if never); the heading error over
    that final window; the smallest separation; the pursuer's solve times
    (mean, max, real-time factor = mean / dt) and failed solves; the evader's
    lateral offset from its nominal straight path at the end.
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
        "real_time_factor": float(st.mean() / dt) if st.size else math.nan,
        "switch_time": float(sw[0].time) if sw else math.nan,
        "forcing_fraction": float(np.nanmean(mode)) if np.any(np.isfinite(mode)) else math.nan,
        "lateral_offset": offset,
    }
