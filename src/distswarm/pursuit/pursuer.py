"""The hijacking pursuer (thesis §3.3): approach to the guard set, then force, as a controller.

It plugs into :func:`distswarm.sim.unicycle.simulate_unicycles` like any
agent. In ``"approach"`` mode it runs :class:`ApproachMPC` toward a pose of
the guard set C; as soon as the evader's desired heading enters B_ep (the
evader switches to ν = 1, which the pursuer predicts exactly since it knows
the policy) it switches to ``"force"`` and runs :class:`ForcingMPC`, with the
evader's mode (:func:`~distswarm.pursuit.modes.evader_mode`) read from the
measured state at each solve. Whatever either MPC asks for passes the safety
filter (:class:`~distswarm.pursuit.safety.SafetyFilter`): the input applied
keeps the pursuer out of the evader's cone radius at the next sample for any
turn the evader makes. Every solve's status, iterations and wall time go to
``info`` (recorded per step), with the filter's outcome; a failed solve is a
``solve_failed`` event and its last iterate goes through the filter like a
solution; an infeasible one (and any input the filter cannot make safe) is
replaced by the backup manoeuvre, a ``backup`` event: never a silently held
input.
"""

from __future__ import annotations

import math

import numpy as np

from ..avoidance.cone import collision_headings
from ..dynamics import UnicycleLimits
from ..errors import ParameterError
from ..geometry import FULL_CIRCLE, arc_contains, wrap_angle
from .guard import to_relative
from .modes import LABELS, evader_mode
from .mpc import ApproachMPC, ForcingMPC
from .safety import FILTER_OUTCOMES, SafeInput, SafetyFilter

__all__ = ["HijackingPursuer", "heading_gap"]


def heading_gap(evader_pose, v_e, desired, pursuer_pose, pursuer_speed, R) -> float:
    """Signed angle from φ0 to B_ep's nearest boundary: > 0 outside, < 0 inside, π if B_ep is empty.

    Zero exactly on the guard set C (the switching surface, eq. 3.20).

    Parameters
    ----------
    evader_pose : array_like (3,)
        The evader's world pose ``(x, y, heading)``.
    v_e : float
        Evader speed, > 0.
    desired : float
        The evader's desired heading φ0, in radians.
    pursuer_pose : array_like (3,)
        The pursuer's world pose ``(x, y, heading)``.
    pursuer_speed : float
        The pursuer's speed, along its heading (what the evader measures).
    R : float
        Radius of the evader's cone (the zone inflated by its margin), > 0.

    Returns
    -------
    float
        The signed angle in radians, in [−π, π]; −π when the pursuer is already
        within ``R`` of the evader.

    Raises
    ------
    ParameterError
        As :func:`~distswarm.avoidance.collision_headings`, for a non-positive
        ``v_e`` or ``R``.
    """
    return _gap_and_boundary(evader_pose, v_e, desired, pursuer_pose, pursuer_speed, R)[0]


def _gap_and_boundary(evader_pose, v_e, desired, pursuer_pose, pursuer_speed, R):
    """:func:`heading_gap` and the boundary of B_ep nearest φ0 (β̂ of Fig. 3.8; NaN if none)."""
    vp = pursuer_speed * np.array([math.cos(pursuer_pose[2]), math.sin(pursuer_pose[2])])
    if math.hypot(pursuer_pose[0] - evader_pose[0], pursuer_pose[1] - evader_pose[1]) <= R:
        return -math.pi, math.nan
    arcs = collision_headings(evader_pose[:2], v_e, pursuer_pose[:2], vp, R)
    if not arcs or arcs == [FULL_CIRCLE]:
        return (math.pi if not arcs else -math.pi), math.nan
    ends = [a for arc in arcs for a in arc]
    beta = min(ends, key=lambda a: abs(wrap_angle(a - desired)))
    nearest = abs(wrap_angle(beta - desired))
    return (-nearest if arc_contains(arcs, desired) else nearest), float(beta)


class HijackingPursuer:
    """A pursuer that steers an avoiding evader to a target heading.

    Parameters
    ----------
    evader : int
        The evader's agent index.
    forcing : ForcingMPC
        The forcing MPC run once the evader avoids; its bounds are the pursuer's
        input limits.
    approach : ApproachMPC, optional
        Without it the pursuer starts in ``"force"`` mode.
    u0 : (2,)
        The input assumed held before the first period (v_p, ω_p).
    safety : SafetyFilter, optional
        The filter on the applied input (default: the evader's cone radius kept
        against its one-step reach at its speed and turn-rate bound, from ``forcing``;
        the pursuer's bounds).

    Notes
    -----
    ``info`` per step: ``mode`` (0 approach, 1 force), ``solve_time``,
    ``iterations``, ``solve_ok``, ``gap`` (:func:`heading_gap`), ``beta_hat`` (the
    boundary of B_ep nearest φ0, whose approach to φ0 is Fig. 3.8), ``label`` (the
    evader's mode: 1-4 the index of its boundary in
    :data:`~distswarm.pursuit.modes.LABELS` plus one, 0 when it was not read) and
    ``filter`` (the index of the filter's outcome in
    :data:`~distswarm.pursuit.safety.FILTER_OUTCOMES`).
    """

    def __init__(
        self,
        evader: int,
        forcing: ForcingMPC,
        approach: ApproachMPC | None = None,
        *,
        u0=(0.5, 0.0),
        safety: SafetyFilter | None = None,
    ):
        if not isinstance(forcing, ForcingMPC):
            raise ParameterError(f"forcing must be a ForcingMPC, got {type(forcing).__name__}")
        self.evader = int(evader)
        self.forcing, self.approach = forcing, approach
        self.mode = "approach" if approach is not None else "force"
        self.limits = UnicycleLimits(*forcing.v_bounds, forcing.omega_max)
        self.u_prev = np.asarray(u0, dtype=np.float64).reshape(2)
        if safety is None:
            safety = SafetyFilter(
                R=forcing.R_hard,
                dt=forcing.dt,
                v_bounds=forcing.v_bounds,
                omega_max=forcing.omega_max,
                v_e=forcing.v_e,
                omega_e_max=forcing.omega_e_max,
            )
        elif not isinstance(safety, SafetyFilter):
            raise ParameterError(f"safety must be a SafetyFilter, got {type(safety).__name__}")
        self.safety = safety
        self.info: dict = {}
        self.events: list = []
        self.done = True  # never holds a run open
        self._prev_heading = None

    def read_mode(self, t, evader_pose, position, velocity, *, side=None):
        """The evader's mode the forcing MPC holds over its horizon at time ``t``.

        The deterministic decision read from the measured state
        (:func:`~distswarm.pursuit.modes.evader_mode` with the evader's rule; ``side``
        the gap end, when known, as there); a subclass that models the evader
        otherwise (for example one that reads a random-side evader's side,
        ``studies/side-reading/``) overrides it.

        Parameters
        ----------
        t : float
            The time of the solve (unused here; for a subclass that needs it).
        evader_pose : array_like (3,)
            The evader's pose ``(x, y, φ_e)``.
        position : array_like (2,)
            The pursuer's position.
        velocity : array_like (2,)
            The pursuer's velocity as the evader measures it.
        side : {None, "cw", "ccw"}, optional
            The gap end the evader turns to, when known (default None: the one its
            rule picks).

        Returns
        -------
        EvaderMode or None
            The mode the forcing MPC holds; None when the evader is not avoiding on a
            labelled boundary (the MPC then holds its configured ``side``).
        """
        f = self.forcing
        return evader_mode(
            evader_pose,
            position,
            velocity,
            v_e=f.v_e,
            R=f.R_ev,
            desired=f.phi0,
            boundary=f.boundary,
            side=side,
        )

    def control(self, i, t, poses, velocities, dt, rng):
        """The input for this control period, as the unicycle runner asks for it.

        Runs the approach or forcing MPC (switching to forcing once the evader
        avoids), passes its input through the safety filter and records ``info``
        and the events of the step.

        Parameters
        ----------
        i : int
            This pursuer's agent index.
        t : float
            The time at the start of the period.
        poses : ndarray (n, 3)
            Every agent's pose ``(x, y, heading)``.
        velocities : ndarray (n, 2)
            Every agent's velocity, from the speeds held over the last period.
        dt : float
            The control period.
        rng : numpy.random.Generator
            The run's randomness (unused: the pursuer is deterministic).

        Returns
        -------
        v : float
            The speed ``v_p`` to hold over the period.
        omega : float
            The turn rate ``ω_p`` to hold over the period.
        """
        e, p = poses[self.evader], poses[i]
        held = float(np.hypot(*velocities[i]))
        f = self.forcing
        gap, beta_hat = _gap_and_boundary(e, f.v_e, f.phi0, p, held, f.R_ev)
        if self.mode == "approach" and gap < 0:
            self.mode = "force"
            self.events.append(
                ("mode_switch", self.evader, f"evader avoiding at t={t:g}: approach -> force")
            )
        mode, evader_next = None, None
        if self.mode == "approach":
            z = to_relative(e, p)
            omega_e = (
                0.0
                if self._prev_heading is None
                else math.remainder(e[2] - self._prev_heading, 2 * math.pi) / dt
            )
            step = self.approach.solve(z, self.u_prev, omega_e)
        else:
            mode = self.read_mode(t, e, p[:2], velocities[i])
            x0 = np.concatenate([e, p, [held]])
            step = f.solve(x0, self.u_prev, mode)
            m, _ = f._mode_values(mode)
            evader_next = np.asarray(f.F(x0, step.u, m)).ravel()[:2]
        self._prev_heading = float(e[2])
        infeasible = not step.success and "nfeasib" in step.status
        if not step.success:
            self.events.append(("solve_failed", self.evader, f"{self.mode}: {step.status}"))
        if infeasible:  # no input the MPC can offer: the backup manoeuvre
            safe = SafeInput(self.safety.backup(e, p), "backup", math.nan)
            self.events.append(
                ("backup", self.evader, f"{self.mode}: the MPC is infeasible ({step.status})")
            )
        else:  # a solution, or a failed solve's last iterate: through the filter either way
            safe = self.safety.filter(e, p, step.u, evader_next=evader_next)
            if safe.outcome == "backup":
                self.events.append(
                    ("backup", self.evader, f"{self.mode}: no input keeps the barrier")
                )
        outcome = safe.outcome
        self.u_prev = safe.u
        self.info = {
            "mode": 0.0 if self.mode == "approach" else 1.0,
            "solve_time": step.solve_time,
            "iterations": float(step.iterations),
            "solve_ok": float(step.success),
            "gap": gap,
            "beta_hat": beta_hat,
            "label": 0.0 if mode is None else float(LABELS.index((mode.side, mode.root)) + 1),
            "filter": float(FILTER_OUTCOMES.index(outcome)),
        }
        return float(safe.u[0]), float(safe.u[1])
