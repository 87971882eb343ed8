"""``distswarm robotarium run``: a distswarm law in the Robotarium's simulator, in process,
through the simulator's own API, recorded as a distswarm run (issue 19).

The loop is :func:`distswarm.robotarium.experiment.run`, the one a testbed submission
runs. Every record holds the poses ``get_poses()`` returned; the run file is a
:class:`~distswarm.sim.SimulationResult` of the robots' positions (so ``load``, ``plot``,
``check``, ``animate`` and ``view`` read it) with, in its parameters, the scaling to the
arena, the simulator's error counts (its ``_errors`` after the last step: the counts
``call_at_scripts_end`` prints), the saturation applied and the barrier's changes.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .arena import ARENA, fits, lattice_start, wheel_speeds

__all__ = ["experiment_config", "run_robotarium"]

#: The longest run the testbed takes, s (our reading of its limit: 10 minutes).
TESTBED_SECONDS = 600.0


def experiment_config(params, *, seed: int = 0) -> dict:
    """The JSON-ready configuration of an experiment: the law's parameters, the start and
    the scaling, checked against the arena and the robots before anything runs.

    Parameters
    ----------
    params : RobotariumAggregationParams or RobotariumLeaderParams
    seed : int, keyword-only
        Seed of the start's headings.

    Returns
    -------
    dict

    Raises
    ------
    ParameterError
        For more robots than the arena holds at the chosen spacing, an r at or below the
        robots' footprint, an s that does not fit the arena, or a run longer than the
        testbed takes; each message names the value and the limit.
    """
    a = ARENA
    r, s = float(params.r), float(params.s)
    footprint = a.robot_diameter + 2 * params.projection
    if not r > footprint:
        raise ParameterError(
            f"r must exceed the robots' footprint (diameter {a.robot_diameter} m + twice the "
            f"projection {params.projection} m = {footprint:.3g} m), got r={r:g} m"
        )
    if not s < min(a.width, a.height):
        raise ParameterError(
            f"s must be below the arena's side ({min(a.width, a.height):g} m), got s={s:g} m"
        )
    spacing = params.spacing * s
    if not spacing > footprint:
        raise ParameterError(
            f"the start's spacing (spacing x s = {spacing:.3g} m) must exceed the robots' "
            f"footprint {footprint:.3g} m"
        )
    seconds = params.iterations * a.time_step
    if seconds > TESTBED_SECONDS:
        raise ParameterError(
            f"iterations must be at most {math.floor(TESTBED_SECONDS / a.time_step)} "
            f"({TESTBED_SECONDS:g} s on the testbed), got iterations={params.iterations}"
        )
    start = lattice_start(params.n, spacing, rng=np.random.default_rng(seed))
    if start is None:
        cols = math.ceil(math.sqrt(params.n * a.width / a.height))
        raise ParameterError(
            f"{params.n} robots at spacing {spacing:.3g} m need a {cols} x "
            f"{math.ceil(params.n / cols)} lattice that does not fit the {a.width:g} x "
            f"{a.height:g} m arena (a robot's diameter inside the walls): fewer robots or "
            "a smaller spacing"
        )
    extra = {}
    if params.system == "leader-follower":
        extra, start = _leader_config(params, start)
    return {
        **extra,
        "system": params.system,
        "n": int(params.n),
        "r": r,
        "s": s,
        "gain": float(params.gain),
        "projection": float(params.projection),
        "barrier": bool(params.barrier),
        "iterations": int(params.iterations),
        "initial_conditions": start.tolist(),
        "seed": int(seed),
        "scaling": {
            "length": "m (the law's r and s are in metres)",
            "time": f"s: a robot's velocity is gain = {params.gain:g} /s x the law's field",
            "time_step": a.time_step,
            "seconds": seconds,
        },
    }


def _leader_config(params, start):
    """A leader's part of the configuration, checked (its index, the reference's speed
    against the robots', the path's sweep of the start against the arena), and the start
    moved so that the box it sweeps is centred in the arena."""
    from types import SimpleNamespace

    from ..behaviors.references import reference_from_params

    a = ARENA
    if not params.leader < params.n:
        raise ParameterError(
            f"leader must be in [0, {params.n - 1}] for n={params.n}, got leader={params.leader}"
        )
    ref = reference_from_params(
        SimpleNamespace(
            reference="waypoints", waypoints=params.waypoints, speed=params.speed, t0=params.t0
        )
    )
    v = params.speed * params.gain
    if not v < a.max_linear_velocity:
        raise ParameterError(
            f"the reference's speed x gain ({params.speed:g} x {params.gain:g} = {v:.3g} m/s) "
            f"must be below the robots' {a.max_linear_velocity:g} m/s"
        )
    path = ref.points - ref.points[0]
    start = start.copy()
    start[:2] -= (0.5 * (path.min(axis=0) + path.max(axis=0)))[:, None]
    lo = start[:2].min(axis=1) + path.min(axis=0)
    hi = start[:2].max(axis=1) + path.max(axis=0)
    if not fits(np.array([lo, hi]), margin=a.robot_diameter):
        raise ParameterError(
            f"the start swept along the waypoints spans x [{lo[0]:.3g}, {hi[0]:.3g}] m and y "
            f"[{lo[1]:.3g}, {hi[1]:.3g}] m: it leaves the arena x {a.bounds[:2]} y "
            f"{a.bounds[2:]} m (a robot's diameter inside the walls)"
        )
    extra = {
        "leader": int(params.leader),
        "mode": params.mode,
        "waypoints": ref.points.tolist(),
        "speed": float(params.speed),
        "t0": float(params.t0),
    }
    return extra, start


def _in_seconds(behavior, gain: float):
    """The behaviour as the record has it, in seconds: the same r and s, a leader's
    reference at ``gain`` times its speed from ``t0 / gain`` (the law's time is τ = gain·t),
    so that the file's reference is where the robots were asked to be at each time."""
    ref = getattr(behavior, "reference", None)
    if ref is None:
        return behavior
    from ..behaviors.leader import LeaderFollower
    from ..behaviors.references import Waypoints

    return LeaderFollower(
        r=behavior.r,
        s=behavior.s,
        leader=behavior.leader,
        mode=behavior.mode,
        reference=Waypoints(ref.points, speed=ref.speed * gain, t0=ref.t0 / gain),
        isolated=behavior.isolated,
    )


def _clear_errors(cls) -> None:
    """The simulator's ``_validate(self, errors={})`` keeps its counts in one dict shared
    by every instance (a mutable default); empty it so that a run counts only its own."""
    defaults = cls._validate.__defaults__
    if defaults and isinstance(defaults[0], dict):
        defaults[0].clear()


def run_robotarium(params, *, seed: int = 0):
    """Run an experiment in the Robotarium's simulator (headless, not in real time).

    Parameters
    ----------
    params : RobotariumAggregationParams
    seed : int, keyword-only

    Returns
    -------
    SimulationResult
        The robots' positions at every step (``get_poses()``, exactly), the aggregation
        metrics of the s-disk graph, the events between records, and in
        ``parameters["robotarium"]``: the configuration, the simulator's error counts
        (``boundary``, ``collision``, ``actuator``), the steps and robots saturated and
        the smallest factor, the largest wheel speed sent, the barrier's changes.
    """
    import rps.robotarium as robotarium

    from ..sim.result import Status
    from ..sim.runner import _collisions, _is_connected, _Recorder, _topology_events
    from .experiment import build, run

    config = experiment_config(params, seed=seed)
    controller, barrier = build(config)
    _clear_errors(robotarium.Robotarium)
    sim = robotarium.Robotarium(
        number_of_robots=config["n"],
        show_figure=False,
        sim_in_real_time=False,
        initial_conditions=np.array(config["initial_conditions"]),
    )
    behavior = _in_seconds(controller.behavior, config["gain"])
    rec = _Recorder(behavior, config["n"], graph_below=np.inf)
    state = {"edges": None, "connected": None, "colliding": set()}
    poses, sent, scale, change = [], [], [], []

    def record(k, x, dxu, info):
        t = k * ARENA.time_step
        xy = np.ascontiguousarray(x[:2].T)
        edges = behavior.edges(xy)
        if state["edges"] is None:
            state["connected"] = _is_connected(xy.shape[0], edges)
        else:
            state["connected"], _ = _topology_events(
                rec, t, state["edges"], edges, state["connected"], xy.shape[0]
            )
        state["edges"] = edges
        state["colliding"] = _collisions(rec, t, xy, ARENA.robot_diameter, state["colliding"])
        v = np.zeros(xy.shape[0]) if dxu is None else dxu[0]
        u = v[:, None] * np.column_stack([np.cos(x[2]), np.sin(x[2])])  # the robots' velocity
        rec.record(t, xy, edges, state["connected"], u=u)
        poses.append(x)
        if dxu is not None:
            sent.append(dxu)
            scale.append(info["scale"])
            if "barrier_change" in info:
                change.append(info["barrier_change"])

    run(sim, controller, config["iterations"], barrier=barrier, record=record)
    errors = {k: int(v) for k, v in sim._errors.items() if not k.endswith("_string")}
    scale = np.array(scale)
    wheels = np.abs(wheel_speeds(*np.array(sent).transpose(1, 0, 2)))
    info = dict(
        config,
        errors={k: errors.get(k, 0) for k in ("boundary", "collision", "actuator")},
        saturated_steps=int((scale < 1).any(axis=1).sum()),
        saturated_inputs=int((scale < 1).sum()),
        min_scale=float(scale.min()),
        max_wheel_speed=float(wheels.max()),
        max_wheel_speed_limit=ARENA.max_wheel_velocity,
        # inputs the barrier changed by more than 1 % of the robots' speed limit
        barrier_changed_inputs=int((np.array(change) > 0.01 * ARENA.max_linear_velocity).sum())
        if change
        else 0,
        barrier_max_change=float(np.max(change)) if change else 0.0,
    )
    del info["initial_conditions"]
    from .._serial import spec_or_error

    params_out = {
        "behavior": spec_or_error(behavior),
        "method": "robotarium",
        "dt": ARENA.time_step,
        "t_final": config["iterations"] * ARENA.time_step,
        "n": config["n"],
        "collision_distance": ARENA.robot_diameter,
        "events": "full",
        "robotarium": info,
    }
    res = rec.result(
        Status.FINAL_TIME,
        f"{config['iterations']} Robotarium steps; simulator errors: {info['errors']}",
        "robotarium",
        params_out,
        seed,
        state["edges"],
        params.system,
    )
    res.poses = np.array(poses)  # (T, 3, N): what get_poses returned (not saved)
    return res
