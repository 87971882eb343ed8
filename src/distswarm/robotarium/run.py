"""``distswarm robotarium run``: a distswarm law in the Robotarium's simulator, in process,
through the simulator's own API, recorded as a distswarm run (issue 19).

The loop is :func:`distswarm.robotarium.experiment.run`, the one a testbed submission
runs. Every record holds the poses ``get_poses()`` returned; the run file is a
:class:`~distswarm.sim.SimulationResult` of the robots' positions (aggregation,
leader-follower), a :class:`~distswarm.sim.UnicycleResult` of their poses (avoidance)
or robot 0's :class:`~distswarm.sim.localization.LocalizationResult` with every robot's
cells, positions, bumps and beliefs beside it (localization),
so ``load``, ``plot``, ``check``, ``animate`` and ``view`` read it, with, in its
parameters, the scaling to the arena, the simulator's error counts (its ``_errors``
after the last step: the counts ``call_at_scripts_end`` prints), the saturation applied
and the barrier's changes.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .arena import ARENA, Ring, fits, lattice_start, wheel_speeds

__all__ = ["experiment_config", "run_robotarium"]

#: The longest run the testbed takes, s (our reading of its limit: 10 minutes).
TESTBED_SECONDS = 600.0
#: The simulator's unicycle barrier certificate keeps the robots' steered points this far
#: apart, m (``create_unicycle_barrier_certificate_with_boundary``'s ``safety_radius``).
BARRIER_SAFETY = 0.12
#: Robots start at least this far apart on the ring, m.
START_GAP = 0.2


def _point_speed(projection: float) -> float:
    """The fastest steered point a robot follows at any heading without saturating:
    ``|v| + (l/2)|ω| = |u|(|cos α| + (l/2p)|sin α|) <= |u| sqrt(1 + (l/2p)²) <= 0.99
    v_max``."""
    a = ARENA
    return 0.99 * a.max_linear_velocity / math.hypot(1.0, 0.5 * a.base_length / projection)


def experiment_config(params, *, seed: int = 0) -> dict:
    """The JSON-ready configuration of an experiment: the law's parameters, the start and
    the scaling, checked against the arena and the robots before anything runs.

    Parameters
    ----------
    params : Params
        The experiment: a RobotariumAggregationParams, RobotariumLeaderParams,
        RobotariumAvoidanceParams or RobotariumLocalizationParams (its ``system``
        picks the law).
    seed : int, keyword-only
        Seed of the start's headings.

    Returns
    -------
    dict
        JSON-ready: what :func:`~distswarm.robotarium.experiment.build` takes and a
        submission's ``experiment.json`` holds. Every system's has ``system``, ``n``,
        ``iterations``, ``initial_conditions`` (the (3, n) start poses: m, m, rad),
        ``seed`` and ``scaling`` (the units, ``time_step`` and the run's length in
        ``seconds``), beside the law's own parameters (lengths in m, gains in 1/s).

    Raises
    ------
    ParameterError
        For more robots than the arena holds at the chosen spacing, an r at or below the
        robots' footprint, an s that does not fit the arena, or a run longer than the
        testbed takes; each message names the value and the limit.
    """
    a = ARENA
    if params.system == "avoidance":
        return _avoidance_config(params, seed)
    if params.system == "localization":
        return _localization_config(params, seed)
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
    if not params.spacing < 1:
        raise ParameterError(
            f"spacing must be < 1 (a lattice of side spacing x s is connected in the s-disk "
            f"graph only then), got spacing={params.spacing:g}"
        )
    spacing = params.spacing * s
    if not spacing > footprint:
        raise ParameterError(
            f"the start's spacing (spacing x s = {spacing:.3g} m) must exceed the robots' "
            f"footprint {footprint:.3g} m"
        )
    seconds = _check_time(params.iterations)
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
    # A feedback leader goes up to s/(s − r) times its reference (ψ >= −r/(s − r)).
    u_max = _point_speed(params.projection)
    k = params.s / (params.s - params.r) if params.mode == "feedback" else 1.0
    v = params.speed * params.gain * k
    if not v <= u_max:
        what = f" x s/(s - r) = {k:.3g} (the feedback leader's top)" if k != 1 else ""
        raise ParameterError(
            f"the reference's speed x gain{what}: {params.speed:g} x {params.gain:g}"
            f"{'' if k == 1 else f' x {k:.3g}'} = {v:.3g} m/s exceeds {u_max:.3g} m/s, the "
            f"fastest a robot's point {params.projection:g} m ahead follows at any heading "
            "within the wheels' limit"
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


def _check_time(iterations: int, what: str = "iterations", got: str = "") -> float:
    seconds = iterations * ARENA.time_step
    if seconds > TESTBED_SECONDS:
        raise ParameterError(
            f"{what} must be at most {math.floor(TESTBED_SECONDS / ARENA.time_step)} "
            f"({TESTBED_SECONDS:g} s on the testbed), got {got or f'{what}={iterations}'}"
        )
    return seconds


def _avoidance_config(params, seed: int) -> dict:
    """Robots on a circle, each bound for the opposite point, checked against the arena,
    the robots' size and their wheels."""
    a = ARENA
    seconds = _check_time(params.iterations)
    if not params.R_pz > a.robot_diameter:
        raise ParameterError(
            f"R_pz must exceed the robots' diameter {a.robot_diameter} m, got R_pz={params.R_pz:g}"
        )
    if not params.speed < a.max_linear_velocity:
        raise ParameterError(
            f"speed must be below the robots' {a.max_linear_velocity:g} m/s, got "
            f"speed={params.speed:g}"
        )
    room = 0.5 * min(a.width, a.height) - a.robot_diameter
    if not params.radius <= room:
        raise ParameterError(
            f"radius must be at most {room:.3g} m (the arena's half height less a robot's "
            f"diameter), got radius={params.radius:g}"
        )
    chord = 2 * params.radius * math.sin(math.pi / params.n)
    if not chord > params.R_pz * (1 + params.margin):
        raise ParameterError(
            f"{params.n} robots on a circle of radius {params.radius:g} m start {chord:.3g} m "
            f"apart, within R_pz (1 + margin) = {params.R_pz * (1 + params.margin):.3g} m: "
            "fewer robots or a larger radius"
        )
    # ω such that the wheels keep their limit at this speed: |v| + (l/2)|ω| <= v_max
    # (inside saturate's 1 % margin, so that it never scales: the speed stays constant)
    omega_max = min(
        0.99 * (0.99 * a.max_linear_velocity - params.speed) / (0.5 * a.base_length),
        0.98 * a.max_angular_velocity,
    )
    ang = 2 * math.pi * np.arange(params.n) / params.n
    cx, cy = a.x0 + 0.5 * a.width, a.y0 + 0.5 * a.height
    xy = np.column_stack([cx + params.radius * np.cos(ang), cy + params.radius * np.sin(ang)])
    goals = np.column_stack([2 * cx - xy[:, 0], 2 * cy - xy[:, 1]])
    start = np.vstack([xy.T, np.arctan2(goals[:, 1] - xy[:, 1], goals[:, 0] - xy[:, 0])])
    return {
        "system": "avoidance",
        "n": int(params.n),
        "speed": float(params.speed),
        "R_pz": float(params.R_pz),
        "margin": float(params.margin),
        "gain": float(params.gain),
        "policy": params.policy,
        "omega_max": float(omega_max),
        "tolerance": 0.05,
        "goals": goals.tolist(),
        "iterations": int(params.iterations),
        "initial_conditions": start.tolist(),
        "seed": int(seed),
        "scaling": {
            "length": "m",
            "time": "s (the law's own units: speeds in m/s, gains in 1/s)",
            "time_step": a.time_step,
            "seconds": seconds,
            "omega_max": "the largest ω with both wheels within their limit at this speed",
        },
    }


def _localization_config(params, seed: int) -> dict:
    """The ring (checked against the arena, the robots' size and a lane to pass in), the
    chain (ε against the widths, a step long enough to drive between adjacent cells), and
    a start drawn uniform over the cells, the robots ``START_GAP`` apart."""
    from ..localization.model import THESIS_WIDTHS, track_transition

    a = ARENA
    seconds = _check_time(
        params.iterations,
        "steps x step_iterations",
        f"{params.steps} x {params.step_iterations} = {params.iterations}",
    )
    room = 0.5 * min(a.width, a.height) - a.robot_diameter
    if not params.radius + 0.5 * params.thickness <= room:
        raise ParameterError(
            f"the ring's outer radius radius + thickness / 2 = "
            f"{params.radius + 0.5 * params.thickness:.3g} m must be at most {room:.3g} m (the "
            "arena's half height less a robot's diameter)"
        )
    lane = 2 * BARRIER_SAFETY
    if not params.thickness >= lane:
        raise ParameterError(
            f"thickness must be at least {lane:g} m (two robots abreast at the barrier's "
            f"{BARRIER_SAFETY:g} m, so that one passes another), got thickness={params.thickness:g}"
        )
    if not params.radius - 0.5 * params.thickness > 0:
        raise ParameterError(
            f"thickness must be below twice the radius ({2 * params.radius:g} m), got "
            f"thickness={params.thickness:g}"
        )
    if not params.bump_distance > a.robot_diameter:
        raise ParameterError(
            f"bump_distance must exceed the robots' diameter {a.robot_diameter} m (a bump "
            f"must not need a collision), got bump_distance={params.bump_distance:g}"
        )
    if not params.bump_distance <= 0.5 * params.thickness:
        raise ParameterError(
            f"bump_distance must be at most thickness / 2 = {0.5 * params.thickness:g} m (eq. "
            "6.2's A = pi d^2 ignores the band's edges, the more wrongly the wider d), got "
            f"bump_distance={params.bump_distance:g}"
        )
    P = track_transition(THESIS_WIDTHS, params.epsilon)  # ε <= min w, else its error
    ring = Ring(THESIS_WIDTHS, params.radius, params.thickness)
    if not params.bump_distance < 2 * ring.r_in:
        raise ParameterError(
            f"bump_distance must be below the hole's diameter 2 (radius - thickness / 2) = "
            f"{2 * ring.r_in:.3g} m (no bump across it), got bump_distance="
            f"{params.bump_distance:g}"
        )
    speed = _point_speed(params.projection)
    # the longest move: the far outer corner of a cell to the far outer corner of the next
    span = np.minimum(ring.angles + np.roll(ring.angles, -1), math.pi)
    far = float((2 * ring.r_out * np.sin(0.5 * span)).max())
    need = math.ceil((far / speed + 1.0 / params.gain) / a.time_step)
    if not params.step_iterations >= need:
        raise ParameterError(
            f"step_iterations must be at least {need} ({need * a.time_step:.3g} s: the "
            f"{far:.3g} m of the longest move between adjacent cells at {speed:.3g} m/s, and "
            f"1 / gain = {1 / params.gain:.3g} s to settle), got "
            f"step_iterations={params.step_iterations}"
        )
    rng = np.random.default_rng(seed)
    xy = np.empty((2, 0))
    for i in range(params.n):
        for _ in range(2000):
            p = ring.sample(rng.integers(ring.M, size=1), rng=rng)
            if xy.shape[1] == 0 or np.hypot(*(xy - p)).min() >= START_GAP:
                xy = np.hstack([xy, p])
                break
        else:
            raise ParameterError(
                f"{params.n} robots do not fit on the ring {START_GAP:g} m apart: robot {i} "
                f"found no room in 2000 draws of this seed (a hexagonal packing holds "
                f"{int(ring.areas.sum() / (0.5 * math.sqrt(3) * START_GAP**2))}, random "
                "draws jam near 60 % of that); fewer robots or a wider ring"
            )
    start = np.vstack([xy, rng.uniform(-math.pi, math.pi, params.n)])
    length = 2 * math.pi * params.radius
    return {
        "system": "localization",
        "n": int(params.n),
        "widths": list(THESIS_WIDTHS),
        "epsilon": float(params.epsilon),
        "transition": P.tolist(),
        "radius": float(params.radius),
        "thickness": float(params.thickness),
        "centre": ring.centre.tolist(),
        "bump_distance": float(params.bump_distance),
        "collision_area": math.pi * params.bump_distance**2,
        "areas": ring.areas.tolist(),
        "start": params.start,
        "start_cells": ring.cell_of(xy).tolist(),
        "gain": float(params.gain),
        "speed": float(speed),
        "projection": float(params.projection),
        "barrier": bool(params.barrier),
        "steps": int(params.steps),
        "step_iterations": int(params.step_iterations),
        "iterations": int(params.iterations),
        "initial_conditions": start.tolist(),
        "seed": int(seed),
        "scaling": {
            "length": f"m: the thesis' track (length {sum(THESIS_WIDTHS):g}) is the ring's "
            f"middle circle, 2 pi radius = {length:.4g} m, a factor "
            f"{length / sum(THESIS_WIDTHS):.4g}; cell j spans 2 pi w_j / sum(w) rad",
            "time": f"one step of the chain (eq. 6.4) = step_iterations x "
            f"{a.time_step:g} s = {params.step_iterations * a.time_step:.4g} s",
            "time_step": a.time_step,
            "seconds": seconds,
            "collision_area": "pi bump_distance^2 (eq. 6.2's A for centres within bump_distance)",
        },
    }


class _Inputs:
    """What the loop sent at each step: the inputs, their saturation factors and, with the
    barrier, its changes (for :func:`_report`)."""

    def __init__(self):
        self.sent, self.scale, self.change = [], [], []

    def add(self, dxu, info) -> None:
        if dxu is None:  # (the record after the last step)
            return
        self.sent.append(dxu)
        self.scale.append(info["scale"])
        if "barrier_change" in info:
            self.change.append(info["barrier_change"])

    def report(self, sim, config) -> dict:
        return _report(sim, config, self.sent, self.scale, self.change)


def _report(sim, config, sent, scale, change) -> dict:
    """What the run file says of the Robotarium: the configuration, the simulator's error
    counts, the saturation and the barrier's changes."""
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
        # inputs the barrier changed by more than 1 % of a limit (v or ω), and by how much
        barrier_changed_inputs=int(
            (
                (np.array(change)[:, 0] > 0.01 * ARENA.max_linear_velocity)
                | (np.array(change)[:, 1] > 0.01 * ARENA.max_angular_velocity)
            ).sum()
        )
        if change
        else 0,
        barrier_max_change_v=float(np.array(change)[:, 0].max()) if change else 0.0,
        barrier_max_change_omega=float(np.array(change)[:, 1].max()) if change else 0.0,
    )
    del info["initial_conditions"]
    return info


def _run_avoidance(sim, controller, config, seed):
    """The avoidance run recorded as a :class:`~distswarm.sim.UnicycleResult` (so its
    figure, animation and viewer show B_ep): poses as ``get_poses`` returned them, the
    commanded speeds and turn rates, the evaders' info, separation lost (within R_pz) and
    goals reached as events."""
    from ..records import Event, EventKind
    from ..sim.result import Status
    from ..sim.unicycle import UnicycleResult
    from .experiment import run

    poses, infos, events = [], [], []
    inputs = _Inputs()
    R = config["R_pz"]
    inside = set()

    def record(k, x, dxu, info):
        t = k * ARENA.time_step
        p = x.T.copy()
        poses.append(p)
        d = np.hypot(*(p[:, None, :2] - p[None, :, :2]).transpose(2, 0, 1))
        now = {(i, j) for i, j in zip(*np.nonzero(np.triu(d < R, 1)), strict=True)}
        for i, j in sorted(now - inside):
            msg = f"distance {d[i, j]:.4g} < R_pz={R:g}"
            events.append(Event(t, EventKind.COLLISION, int(i), int(j), msg))
        inside.clear()
        inside.update(now)
        inputs.add(dxu, info)
        if dxu is not None:
            infos.append(info["agents"])
            for i, e in enumerate(controller.evaders):
                for kind, j, msg in e.events:
                    events.append(Event(t, EventKind(kind), i, int(j), msg))
                e.events.clear()

    run(sim, controller, config["iterations"], record=record)
    P = np.array(poses)
    T, n = P.shape[:2]
    nan = np.full((1, n), np.nan)
    V = np.array(inputs.sent)  # (T - 1, 2, n)
    keys = sorted({key for row in infos for d in row for key in d})
    info = {
        key: np.vstack([[[d.get(key, np.nan) for d in row] for row in infos], nan]) for key in keys
    }
    dmin = np.array(
        [
            np.min(
                np.hypot(*(q[:, None, :2] - q[None, :, :2]).transpose(2, 0, 1))
                + np.diag(np.full(n, np.inf))
            )
            for q in P
        ]
    )
    report = inputs.report(sim, config)
    res = UnicycleResult(
        times=np.arange(T) * ARENA.time_step,
        poses=P,
        speed=np.vstack([V[:, 0], nan]),
        turn_rate=np.vstack([V[:, 1], nan]),
        min_distance=dmin,
        info=info,
        events=sorted(events, key=lambda e: e.time),
        status=Status.FINAL_TIME,
        message=f"{config['iterations']} Robotarium steps; simulator errors: {report['errors']}",
        parameters={
            "kind": "robotarium",
            "dt": ARENA.time_step,
            "t_final": config["iterations"] * ARENA.time_step,
            "R_pz": R,
            "robotarium": report,
        },
        seed=seed,
        system="avoidance",
    )
    res.raw_poses = P
    return res


def prior_alone(P, priors, steps: int) -> np.ndarray:
    """``P^k δ_0`` for k = 1..steps of each robot's prior ``δ_0`` (N, M): the belief with
    no measurement, (steps, N, M)."""
    b = np.asarray(priors, dtype=float).T  # (M, N)
    out = np.empty((steps, *b.T.shape))
    for k in range(steps):
        b = P @ b
        out[k] = b.T
    return out


def localization_result(robots: dict, config: dict, *, parameters: dict, seed, message):
    """A :class:`~distswarm.sim.localization.LocalizationResult` of robot 0, with every
    robot's arrays in ``robots`` (the Robotarium's run and the ideal one)."""
    from ..localization.hmm import forward_backward, viterbi
    from ..sim.localization import LocalizationResult
    from .experiment import collision_model

    model = collision_model(config)
    P = model.P
    T = robots["observations"].shape[0]
    G = model.emission(T)
    gamma, q = robots["observations"][:, 0], robots["cells"][:, 0]
    prior = robots["prior"][0]
    return LocalizationResult(
        cells=q,
        observations=gamma,
        beliefs=robots["beliefs"][:, 0],
        smoothed=forward_backward(P, G, gamma, prior),
        viterbi=viterbi(P, G, gamma, prior),
        prior_only=robots["prior_only"][:, 0],
        occupancy=model.occupancy(T),
        collision_probability=model.collision_probability(T),
        robots={k: v for k, v in robots.items() if k != "prior"},
        parameters=parameters,
        seed=seed,
        message=message,
        system="localization",
    )


def _run_localization(sim, controller, config, barrier, seed):
    """The localization run: every robot's true cell (of its centre, ``get_poses`` at each
    step's end), the chain's cell, its bumps and its filter's beliefs (as the robot
    computed them in the loop), recorded as robot 0's
    :class:`~distswarm.sim.localization.LocalizationResult` with all robots in ``robots``."""
    from .experiment import run

    inputs = _Inputs()
    run(
        sim,
        controller,
        config["iterations"],
        barrier=barrier,
        record=lambda k, x, dxu, info: inputs.add(dxu, info),
    )
    h = controller.history
    positions = np.array(h["positions"])  # (T + 1, N, 2)
    priors = controller.priors
    bumps = np.array(h["bumps"])
    robots = {
        "cells": np.array([controller.ring.cell_of(p.T) for p in positions]),
        "assigned": np.array(h["assigned"]),
        "positions": positions,
        "observations": bumps,
        "beliefs": np.array(h["beliefs"]),
        "prior": priors,
        "prior_only": prior_alone(np.asarray(config["transition"]), priors, bumps.shape[0]),
    }
    report = inputs.report(sim, config)
    return localization_result(
        robots,
        config,
        parameters={
            "kind": "robotarium",
            "widths": config["widths"],
            "epsilon": config["epsilon"],
            "agents": config["n"],
            "collision_area": config["collision_area"],
            "robotarium": report,
        },
        seed=seed,
        message=f"{config['steps']} steps of the chain ({config['iterations']} Robotarium "
        f"steps); simulator errors: {report['errors']}",
    )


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
    by every instance (a mutable default); empty it so that a run counts only its own.
    (So two simulator runs at once in one process would mix their counts, and an earlier
    ``Robotarium`` still alive sees its counts emptied: runs here go one after another.)"""
    defaults = cls._validate.__defaults__
    if defaults and isinstance(defaults[0], dict):
        defaults[0].clear()


def run_robotarium(params, *, seed: int = 0):
    """Run an experiment in the Robotarium's simulator (headless, not in real time).

    Parameters
    ----------
    params : Params
        The experiment: a RobotariumAggregationParams, RobotariumLeaderParams,
        RobotariumAvoidanceParams or RobotariumLocalizationParams (its ``system``
        picks the law).
    seed : int, keyword-only
        Seed of the start's headings (and of a stochastic avoidance policy; of the
        localization's start, chain and points).

    Returns
    -------
    SimulationResult, UnicycleResult or LocalizationResult
        The robots' positions (poses, for avoidance) at every step (``get_poses()``,
        exactly), the metrics and events between records (for localization: at each
        step of the chain's end, with every robot's bumps and beliefs), and in
        ``parameters["robotarium"]``: the configuration, the simulator's error counts
        (``boundary``, ``collision``, ``actuator``), the steps and robots saturated and
        the smallest factor, the largest wheel speed sent, the barrier's changes.

    Raises
    ------
    ParameterError
        As :func:`experiment_config`, before the simulator starts.
    SimulationError
        If a pose or an input becomes non-finite.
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
    if config["system"] == "avoidance":
        return _run_avoidance(sim, controller, config, seed)
    if config["system"] == "localization":
        return _run_localization(sim, controller, config, barrier, seed)
    behavior = _in_seconds(controller.behavior, config["gain"])
    rec = _Recorder(behavior, config["n"], graph_below=np.inf)
    state = {"edges": None, "connected": None, "colliding": set()}
    poses, inputs = [], _Inputs()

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
        inputs.add(dxu, info)

    run(sim, controller, config["iterations"], barrier=barrier, record=record)
    info = inputs.report(sim, config)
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
