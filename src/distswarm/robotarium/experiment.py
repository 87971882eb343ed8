"""The experiment loop that runs on the Robotarium: the same code in process
(:func:`distswarm.robotarium.run_robotarium`) and in a testbed submission's ``main.py``
(:func:`distswarm.robotarium.export_robotarium` copies this module and what it imports).

It imports only NumPy, ``rps`` (the simulator's and the testbed's own package) and
distswarm's pure-NumPy modules (the behaviour), so that it runs where only the
Robotarium's packages are installed.

Each step: ``get_poses()``; every robot's law from what it senses (the aggregation
protocol, thesis eq. 4.6: the relative positions of the robots within s, at the points
``projection`` ahead of each robot); the simulator's si-to-uni mapping
(``create_si_to_uni_mapping``, no angular cap: the cap comes next); one factor per robot
that keeps its wheels within their limits (:func:`~distswarm.robotarium.arena.saturate`:
the direction of ``(v, ω)`` is kept); optionally the simulator's unicycle barrier
certificate, saturated again and reported; ``set_velocities``; ``step()``.
"""

from __future__ import annotations

import numpy as np

from .arena import ARENA, saturate

__all__ = ["AggregationController", "build", "run"]


class AggregationController:
    """The aggregation protocol per robot, in metres and seconds.

    Parameters
    ----------
    behavior : Aggregation
        The protocol (r, s in metres): ``behavior.agent_control(rel)`` is eq. (4.6)'s
        field from the relative positions ``rel`` a robot senses.
    gain : float
        The time scale (1/s): the single-integrator velocity is ``gain`` × the field.
    si_to_uni, uni_to_si_states : callable
        The simulator's mapping (``rps.utilities.transformations``).
    """

    def __init__(self, behavior, gain: float, si_to_uni, uni_to_si_states):
        self.behavior, self.gain = behavior, float(gain)
        self.si_to_uni, self.uni_to_si_states = si_to_uni, uni_to_si_states

    def __call__(self, poses: np.ndarray):
        p = self.uni_to_si_states(poses)  # (2, N): the steered points
        n = p.shape[1]
        s = self.behavior.s
        u = np.zeros((2, n))
        for i in range(n):
            rel = (p - p[:, [i]]).T
            d = np.hypot(rel[:, 0], rel[:, 1])
            sensed = (d <= s) & (np.arange(n) != i)  # what robot i senses: within s
            u[:, i] = self.gain * self.behavior.agent_control(rel[sensed])
        dxu = self.si_to_uni(u.copy(), poses)
        v, w, scale = saturate(dxu[0], dxu[1])
        return np.vstack([v, w]), {"si": u, "law": dxu, "scale": scale}


def build(config: dict):
    """The controller and the optional barrier certificate of an experiment.

    Parameters
    ----------
    config : dict
        ``system`` ("aggregation"), ``r``, ``s`` (m), ``gain`` (1/s), ``projection`` (m),
        ``barrier`` (bool).

    Returns
    -------
    (callable, callable or None)
    """
    from rps.utilities.barrier_certificates import (
        create_unicycle_barrier_certificate_with_boundary,
    )
    from rps.utilities.transformations import create_si_to_uni_mapping

    from ..behaviors.aggregation import Aggregation

    if config["system"] != "aggregation":
        raise ValueError(f"no Robotarium experiment for system {config['system']!r}")
    si_to_uni, uni_to_si = create_si_to_uni_mapping(
        projection_distance=float(config["projection"]), angular_velocity_limit=float("inf")
    )
    behavior = Aggregation(r=float(config["r"]), s=float(config["s"]))
    controller = AggregationController(behavior, config["gain"], si_to_uni, uni_to_si)
    barrier = None
    if config.get("barrier"):
        x0, x1, y0, y1 = ARENA.bounds
        barrier = create_unicycle_barrier_certificate_with_boundary(
            projection_distance=float(config["projection"]),
            boundary_points=np.array([x0, x1, y0, y1]),
        )
    return controller, barrier


def run(robotarium, controller, iterations: int, *, barrier=None, record=None) -> None:
    """Run ``iterations`` steps of an experiment on a ``Robotarium`` (simulator or testbed).

    Parameters
    ----------
    robotarium : rps.robotarium.Robotarium
    controller : callable
        ``controller(poses) -> (dxu (2, N), info)``.
    iterations : int
    barrier : callable, optional
        ``barrier(dxu, poses)``: the simulator's unicycle barrier certificate; its output
        is saturated again and its change reported in ``info["barrier_change"]``.
    record : callable, optional
        ``record(k, poses, dxu, info)`` at each step (after the last: ``dxu`` and
        ``info`` None).
    """
    n = robotarium.number_of_robots
    ids = np.arange(n)
    for k in range(int(iterations)):
        x = robotarium.get_poses()
        dxu, info = controller(x)
        if barrier is not None:
            safe = barrier(dxu.copy(), x)
            v, w, _ = saturate(safe[0], safe[1])
            safe = np.vstack([v, w])
            info["barrier_change"] = np.hypot(*(safe - dxu))
            dxu = safe
        robotarium.set_velocities(ids, dxu.copy())  # (it clips in place: a copy)
        if record is not None:
            record(k, x.copy(), dxu.copy(), info)
        robotarium.step()
    if record is not None:
        record(int(iterations), robotarium.get_poses().copy(), None, None)
