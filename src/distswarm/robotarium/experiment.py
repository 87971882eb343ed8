"""The experiment loop that runs on the Robotarium: the same code in process
(:func:`distswarm.robotarium.run_robotarium`) and in a testbed submission's ``main.py``
(:func:`distswarm.robotarium.export_robotarium` copies this module and what it imports).

It imports only NumPy, SciPy, ``rps`` (the simulator's and the testbed's own package)
and distswarm's modules that need nothing else (the behaviour), so that it runs where
only the Robotarium's packages are installed.

Each step: ``get_poses()``; every robot's law from what it senses (the aggregation
protocol, thesis eq. 4.6: the relative positions of the robots within s, at the points
``projection`` ahead of each robot; a leader's law of §5.3 on its reference); the
simulator's si-to-uni mapping (``create_si_to_uni_mapping``, no angular cap: the cap
comes next); one factor per robot
that keeps its wheels within their limits (:func:`~distswarm.robotarium.arena.saturate`:
the direction of ``(v, ω)`` is kept); optionally the simulator's unicycle barrier
certificate, saturated again and reported; ``set_velocities``; ``step()``. The
avoidance drives the robots by the evader's own heading law (no mapping); the
localization experiment (Ch. 6) moves them between a ring's cells and runs a filter on
each robot's bumps (:class:`LocalizationController`).
"""

from __future__ import annotations

import numpy as np

from .arena import ARENA, Ring, saturate

__all__ = ["LocalizationController", "SwarmController", "UnicycleController", "build", "run"]


class SwarmController:
    """The aggregation protocol per robot, and a leader's law, in metres and seconds.

    The law runs in its own time τ = gain · t: a robot's single-integrator velocity is
    ``gain`` × the law's velocity at τ, so a trajectory of the law is traversed ``gain``
    times per second; a leader's reference ``u_ref(τ)`` is read at τ.

    Parameters
    ----------
    behavior : Aggregation or LeaderFollower
        The protocol (r, s in metres): ``behavior.agent_control(rel)`` is eq. (4.6)'s
        field from the relative positions ``rel`` a robot senses; a LeaderFollower's
        leader moves by ``behavior.leader_velocity`` (eqs. 5.2, 5.6, 5.12).
    gain : float
        The time scale, 1/s.
    si_to_uni, uni_to_si_states : callable
        The simulator's mapping (``rps.utilities.transformations``).
    """

    def __init__(self, behavior, gain: float, si_to_uni, uni_to_si_states):
        self.behavior, self.gain = behavior, float(gain)
        self.si_to_uni, self.uni_to_si_states = si_to_uni, uni_to_si_states
        self.leader = getattr(behavior, "leader", None)

    def __call__(self, poses: np.ndarray, t: float = 0.0):
        p = self.uni_to_si_states(poses)  # (2, N): the steered points
        n = p.shape[1]
        s = self.behavior.s
        u = np.zeros((2, n))
        for i in range(n):
            rel = (p - p[:, [i]]).T
            d = np.hypot(rel[:, 0], rel[:, 1])
            sensed = (d <= s) & (np.arange(n) != i)  # what robot i senses: within s
            ui = self.behavior.agent_control(rel[sensed])
            if i == self.leader:  # what the leader senses, and the reference at τ
                ui = self.behavior.leader_velocity(
                    ui, p[:, i], lambda sensed=sensed: p[:, sensed].T, self.gain * t
                )
            u[:, i] = self.gain * ui
        dxu = self.si_to_uni(u.copy(), poses)
        v, w, scale = saturate(dxu[0], dxu[1])
        return np.vstack([v, w]), {"si": u, "law": dxu, "scale": scale}


class UnicycleController:
    """The evaders' own heading law on the robots (thesis §3.2, eqs. 3.10-3.13), no
    mapping: each :class:`~distswarm.avoidance.evader.AvoidingUnicycle` gets the robots' poses and
    the velocities it senses (each robot's last commanded speed along its heading: the
    cone's inputs) and returns ``(v, ω)``; then :func:`saturate` (a no-op when ``ω`` is
    bounded so that the wheels keep their limit at the robots' speed).

    Parameters
    ----------
    evaders : list of AvoidingUnicycle
        One evader a robot, in the robots' order: its speed, navigator, avoidance
        and turn-rate limit.
    speeds0 : array_like (N,)
        The speeds sensed before the first command.
    seed : int
        The stochastic policies' randomness.
    """

    def __init__(self, evaders, speeds0, seed: int = 0):
        self.evaders = list(evaders)
        self.speeds = np.asarray(speeds0, dtype=float).copy()
        self.rng = np.random.default_rng(seed)

    def __call__(self, poses: np.ndarray, t: float = 0.0):
        p = np.ascontiguousarray(poses.T)  # (N, 3)
        vel = self.speeds[:, None] * np.column_stack([np.cos(p[:, 2]), np.sin(p[:, 2])])
        v = np.zeros(len(self.evaders))
        w = np.zeros(len(self.evaders))
        infos = []
        for i, e in enumerate(self.evaders):
            vi, wi = e.control(i, t, p, vel, ARENA.time_step, self.rng)
            v[i], w[i] = e.limits.clip(vi, wi)
            infos.append(dict(e.info))
        v, w, scale = saturate(v, w)
        self.speeds = v.copy()
        return np.vstack([v, w]), {"scale": scale, "agents": infos}


class LocalizationController:
    """Ch. 6 on the robots (thesis §6.2-6.3): the robots move between the ring's cells by
    P (eq. 6.4), one step every ``step_iterations``; at the end of each step every robot
    reads its bump sensor (another robot's centre within ``bump_distance``) and its own
    filter (:class:`~distswarm.localization.localizer.CollisionLocalizer`, eq. 6.8) takes
    that reading, and nothing else.

    Each step a robot draws its next cell from column ``q`` of P, ``q`` the cell the chain
    gave it last step, and a point uniform in that cell's area (as in
    :func:`~distswarm.localization.model.simulate_microscopic`); it drives its steered
    point to ``projection`` past that point along the way there (so that its centre, that
    far behind, ends on it) at ``gain`` × the error, capped at ``speed``, through the
    simulator's si-to-uni mapping. The drive uses its pose (the Robotarium's tracking),
    only to realize the chain; the filter never sees it.

    Parameters
    ----------
    ring : Ring
        The ring's M cells on the arena, where the robots move.
    P : ndarray (M, M)
        Column-stochastic (eq. 6.4).
    filters : list of CollisionLocalizer
        One per robot.
    cells : array_like (N,)
        The chain's cell of each robot at the start.
    step_iterations : int
        Simulator iterations (of ``time_step`` each) per step of the chain, >= 1.
    bump_distance : float
        A robot's bump sensor reads 1 when another robot's centre is within this
        distance of its own, m.
    gain : float
        The drive's proportional gain on the steered point's error, 1/s.
    speed : float
        The cap on the steered point's speed, m/s.
    si_to_uni, uni_to_si_states : callable
        The simulator's mapping.
    rng : numpy.random.Generator
        The chain's and the points' randomness.
    projection : float, optional
        The mapping's projection distance, m.
    """

    def __init__(
        self,
        ring,
        P,
        filters,
        cells,
        step_iterations,
        bump_distance,
        gain,
        speed,
        si_to_uni,
        uni_to_si_states,
        rng,
        projection=0.0,
    ):
        self.ring, self.P, self.filters = ring, np.asarray(P, dtype=float), list(filters)
        self.priors = np.array([f.belief for f in self.filters])  #: (N, M) each δ_0
        self.cells = np.asarray(cells, dtype=int).copy()
        self.per, self.bump = int(step_iterations), float(bump_distance)
        self.gain, self.speed, self.projection = float(gain), float(speed), float(projection)
        self.si_to_uni, self.uni_to_si_states, self.rng = si_to_uni, uni_to_si_states, rng
        self.k = 0
        self.targets = None
        #: per step k = 0..T: ``assigned`` (N,) the chain's cells, ``positions`` (N, 2) the
        #: centres at the step's end; per k = 1..T: ``bumps`` (N,), ``beliefs`` (N, M)
        self.history = {
            "assigned": [self.cells.copy()],
            "positions": [],
            "bumps": [],
            "beliefs": [],
        }

    def _measure(self, poses) -> None:
        xy = np.asarray(poses[:2], dtype=float)
        d = np.hypot(xy[0][:, None] - xy[0][None], xy[1][:, None] - xy[1][None])
        np.fill_diagonal(d, np.inf)
        bumps = (d <= self.bump).any(axis=1).astype(int)  # each robot's own sensor
        self.history["bumps"].append(bumps)
        self.history["beliefs"].append(
            np.array([f.step(int(b))[0] for f, b in zip(self.filters, bumps, strict=True)])
        )

    def __call__(self, poses: np.ndarray, t: float = 0.0):
        if self.k % self.per == 0:
            self.history["positions"].append(np.asarray(poses[:2], dtype=float).T.copy())
            if self.k > 0:  # a step of the chain ends: every robot's bump, every filter
                self._measure(poses)
            u = self.rng.random(self.cells.size)
            stay = u < self.P[self.cells, self.cells]
            self.cells = np.where(stay, self.cells, (self.cells + 1) % self.ring.M)
            self.history["assigned"].append(self.cells.copy())
            points = self.ring.sample(self.cells, rng=self.rng)
            # the steered point aims `projection` past the point along the way there, so
            # that the centre, that far behind it, ends on the point
            p = self.uni_to_si_states(poses)
            way = points - p
            way /= np.maximum(np.hypot(way[0], way[1]), 1e-12)
            self.targets = points + self.projection * way
        self.k += 1
        p = self.uni_to_si_states(poses)
        u = self.gain * (self.targets - p)
        norm = np.hypot(u[0], u[1])
        u *= np.minimum(1.0, self.speed / np.maximum(norm, 1e-300))
        dxu = self.si_to_uni(u.copy(), poses)
        v, w, scale = saturate(dxu[0], dxu[1])
        return np.vstack([v, w]), {"si": u, "scale": scale}

    def finish(self, poses) -> None:
        """The last step's end: its positions, bumps and beliefs (after the last
        iteration).

        Parameters
        ----------
        poses : ndarray (3, N)
            The robots' poses after the last iteration (x, y in m, heading in rad).
        """
        if self.k > 0 and self.k % self.per == 0:
            self.history["positions"].append(np.asarray(poses[:2], dtype=float).T.copy())
            self._measure(poses)


def build(config: dict):
    """The controller and the optional barrier certificate of an experiment.

    Parameters
    ----------
    config : dict
        What :func:`~distswarm.robotarium.run.experiment_config` returns: ``system``
        ("aggregation", "leader-follower", "avoidance" or "localization"), ``projection``
        (m), ``barrier`` (bool), and the system's own keys: ``r``, ``s`` (m), ``gain``
        (1/s); a leader's ``leader``, ``mode``, ``waypoints`` ((k, 2), m, relative to its
        start), ``speed`` (m per unit of τ), ``t0``; the avoidance's ``R_pz``, ``goals``
        ...; the localization's ``widths``, ``epsilon``, ``radius``, ``thickness``,
        ``bump_distance``, ``start_cells``, ``start``, ``step_iterations``, ``seed`` ....

    Returns
    -------
    (callable, callable or None)
        The controller, ``controller(poses, t) -> (dxu, info)`` as :func:`run` calls it,
        and the simulator's unicycle barrier certificate (with the arena's walls) when
        ``config["barrier"]`` is true, else None (always None for the avoidance).
    """
    from rps.utilities.barrier_certificates import (
        create_unicycle_barrier_certificate_with_boundary,
    )
    from rps.utilities.transformations import create_si_to_uni_mapping

    from ..behaviors.aggregation import Aggregation

    if config["system"] == "avoidance":
        return _avoidance(config), None
    si_to_uni, uni_to_si = create_si_to_uni_mapping(
        projection_distance=float(config["projection"]), angular_velocity_limit=float("inf")
    )
    barrier = None
    if config.get("barrier"):
        x0, x1, y0, y1 = ARENA.bounds
        barrier = create_unicycle_barrier_certificate_with_boundary(
            projection_distance=float(config["projection"]),
            boundary_points=np.array([x0, x1, y0, y1]),
        )
    if config["system"] == "localization":
        return _localization(config, si_to_uni, uni_to_si), barrier
    r, s = float(config["r"]), float(config["s"])
    if config["system"] == "aggregation":
        behavior = Aggregation(r=r, s=s)
    elif config["system"] == "leader-follower":
        from ..behaviors.leader import LeaderFollower
        from ..behaviors.references import Waypoints

        reference = Waypoints(
            config["waypoints"], speed=float(config["speed"]), t0=float(config["t0"])
        )
        behavior = LeaderFollower(
            r=r, s=s, leader=int(config["leader"]), mode=config["mode"], reference=reference
        )
    else:
        raise ValueError(f"no Robotarium experiment for system {config['system']!r}")
    controller = SwarmController(behavior, config["gain"], si_to_uni, uni_to_si)
    return controller, barrier


def run(robotarium, controller, iterations: int, *, barrier=None, record=None) -> np.ndarray:
    """Run ``iterations`` steps of an experiment on a ``Robotarium`` (simulator or testbed).

    Parameters
    ----------
    robotarium : rps.robotarium.Robotarium
        The simulator or the testbed's object, with its robots at their initial poses.
    controller : callable
        ``controller(poses, t) -> (dxu (2, N), info)``, t in seconds.
    iterations : int
        Number of ``step()`` calls, each of ``time_step`` s.
    barrier : callable, optional
        ``barrier(dxu, poses)``: the simulator's unicycle barrier certificate; its output
        is saturated again and its change reported in ``info["barrier_change"]``
        ((2, N): ``|Δv|``, ``|Δω|``).
    record : callable, optional
        ``record(k, poses, dxu, info)`` at each step (after the last: ``dxu`` and
        ``info`` None).

    Returns
    -------
    ndarray (3, N)
        The poses after the last step (read once: the testbed allows one ``get_poses``
        per ``step``).

    Raises
    ------
    SimulationError
        If a pose or an input is not finite (the simulator would count nothing).
    """
    from ..errors import SimulationError

    n = robotarium.number_of_robots
    ids = np.arange(n)
    for k in range(int(iterations)):
        x = robotarium.get_poses()
        if not np.isfinite(x).all():  # rps's checks are comparisons: NaN passes them all
            raise SimulationError(f"a robot's pose is not finite at step {k}: {x.tolist()}")
        dxu, info = controller(x, k * ARENA.time_step)
        if barrier is not None:
            safe = barrier(dxu.copy(), x)
            v, w, scale = saturate(safe[0], safe[1])
            safe = np.vstack([v, w])
            info["barrier_change"] = np.abs(safe - dxu)  # (2, N): |Δv| m/s, |Δω| rad/s
            info["scale"] = np.minimum(info["scale"], scale)
            dxu = safe
        if not np.isfinite(dxu).all():
            bad = np.flatnonzero(~np.isfinite(dxu).all(axis=0)).tolist()
            raise SimulationError(f"robots {bad}: the law's input is not finite at step {k}")
        robotarium.set_velocities(ids, dxu.copy())  # (it clips in place: a copy)
        if record is not None:
            record(k, x.copy(), dxu.copy(), info)
        robotarium.step()
    x = robotarium.get_poses()  # (once per step(), as the testbed allows)
    if hasattr(controller, "finish"):  # a law that measures after its last step
        controller.finish(x)
    if record is not None:
        record(int(iterations), x.copy(), None, None)
    return x


def _avoidance(config: dict) -> UnicycleController:
    from ..avoidance.evader import AvoidingUnicycle, CollisionAvoidance, Navigator

    av = CollisionAvoidance(
        R_pz=float(config["R_pz"]), margin=float(config["margin"]), policy=config["policy"]
    )
    evaders = [
        AvoidingUnicycle(
            float(config["speed"]),
            Navigator(waypoints=np.array([goal]), tolerance=float(config["tolerance"])),
            av,
            gain=float(config["gain"]),
            omega_max=float(config["omega_max"]),
        )
        for goal in config["goals"]
    ]
    return UnicycleController(evaders, [config["speed"]] * len(evaders), config["seed"])


def collision_model(config: dict):
    """The filters' model (eqs. 6.1-6.7) of a localization experiment's configuration: its
    P, the ring's cell areas, N = n and A = π · bump_distance²."""
    from ..localization.model import CollisionModel

    return CollisionModel(
        np.asarray(config["transition"], dtype=float),
        config["areas"],
        agents=int(config["n"]),
        collision_area=float(config["collision_area"]),
    )


def start_priors(config: dict) -> np.ndarray:
    """Each robot's prior δ_0 (N, M): its start cell (``start`` "known") or uniform."""
    cells = np.asarray(config["start_cells"], dtype=int)
    M = len(config["widths"])
    if config["start"] == "known":
        return np.eye(M)[cells]
    return np.full((cells.size, M), 1.0 / M)


def _localization(config: dict, si_to_uni, uni_to_si) -> LocalizationController:
    from ..localization.localizer import CollisionLocalizer

    model = collision_model(config)
    return LocalizationController(
        Ring(config["widths"], config["radius"], config["thickness"]),
        model.P,
        [CollisionLocalizer(model, prior) for prior in start_priors(config)],
        config["start_cells"],
        config["step_iterations"],
        config["bump_distance"],
        config["gain"],
        config["speed"],
        si_to_uni,
        uni_to_si,
        np.random.default_rng(int(config["seed"])),
        projection=float(config["projection"]),
    )
