"""The hybrid evader of thesis eq. (3.13): navigation, collision cone, deconfliction.

An :class:`AvoidingUnicycle` flies at constant speed toward its goal (a fixed
heading, a goal point or waypoints: :class:`Navigator`) and, every control
period, computes its collision headings B_ep from the neighbours it senses
(positions and velocities, eqs. 3.10-3.11), picks the heading to steer to by
the deconfliction policy (:func:`~distswarm.avoidance.safe_heading`, eq. 3.12
as read in the notes) and turns toward it with the proportional law
``φ̇ = γ·wrap(target − φ)`` saturated at the turn-rate limit (eq. 3.13 as
read in the notes). It is a safety filter on any nominal heading and works
for any number of agents: every agent of a swarm can carry one.

Policies (:class:`CollisionAvoidance`): ``"deterministic"`` (the thesis),
``"random-side"`` (at each activation, the boundary to turn to is drawn with
probability ½ each), ``"random-margin"`` (at each activation, the protected
radius is inflated by a margin drawn uniformly in ``[0, margin_spread]``),
and ``"random"`` (both): the stochastic countermeasures of thesis §7.1.
``"orca"`` replaces the cone rule by ORCA-style reciprocal avoidance
(:mod:`distswarm.avoidance.orca`) for comparison: the closest heading inside
every neighbour's ORCA half-plane, horizon ``orca_horizon``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import check_positive
from ..dynamics import UnicycleLimits
from ..errors import ParameterError
from ..geometry import FULL_CIRCLE, arc_contains, arc_union, wrap_angle
from ..params import BOUNDARY_DEFAULT, BOUNDARY_RULES, ENCOUNTER_POLICIES
from .cone import collision_headings
from .deconfliction import _ccw, _gap, gap_turn, least_bad_heading, safe_heading, turn_crosses
from .orca import orca_blocked_headings

__all__ = ["POLICIES", "AvoidingUnicycle", "CollisionAvoidance", "ConstantVelocity", "Navigator"]

POLICIES = ENCOUNTER_POLICIES  #: the avoidance policies (defined in distswarm.params)
_FF_JUMP = 0.2  # rad: β̂ moving more than this in one period is another boundary, not a rate


@dataclass(frozen=True)
class CollisionAvoidance:
    """How an agent detects and resolves conflicts (thesis §3.2.2-3.2.3).

    Parameters
    ----------
    R_pz : float
        Protected-zone radius: separation is lost below it (Definition 1).
    margin : float
        The cone is computed for ``R_pz·(1 + margin)``, so that the grazing
        manoeuvre keeps a buffer against the discrete control period.
    sensing_range : float
        Neighbours farther than this are ignored (``inf``: all).
    policy : str
        One of :data:`POLICIES`.
    margin_spread : float
        Upper bound of the random extra margin (``"random-margin"``, ``"random"``).
    orca_horizon : float
        The time horizon τ of the ``"orca"`` policy, > 0.
    boundary : str
        Which end of the current gap eq. (3.12) steers to when the desired
        heading is blocked (:data:`~distswarm.params.BOUNDARY_RULES`):
        ``"current"`` (default, eq. 3.12 as the reading notes read it) the end
        closest to the current heading along the gap, ``"desired"`` the end
        closest to φ0. Either way the turn stays in the gap.
    feedforward : bool
        Add the boundary's rate (β̂'s change over the last period) to the heading
        law while tracking a boundary, saturated at the turn-rate limit and kept
        within the current gap (default False: eq. 3.13 as read, the law the
        pursuer's model predicts).
    """

    R_pz: float
    margin: float = 0.05
    sensing_range: float = math.inf
    policy: str = "deterministic"
    margin_spread: float = 0.5
    orca_horizon: float = 5.0
    boundary: str = BOUNDARY_DEFAULT
    feedforward: bool = False

    def __post_init__(self):
        check_positive("R_pz", self.R_pz)
        check_positive("margin", self.margin, allow_zero=True)
        check_positive("sensing_range", self.sensing_range, allow_inf=True)
        check_positive("margin_spread", self.margin_spread, allow_zero=True)
        check_positive("orca_horizon", self.orca_horizon)
        if self.policy not in POLICIES:
            raise ParameterError(f"policy must be one of {POLICIES}, got policy={self.policy!r}")
        if self.boundary not in BOUNDARY_RULES:
            raise ParameterError(
                f"boundary must be one of {BOUNDARY_RULES}, got boundary={self.boundary!r}"
            )

    @property
    def random_side(self) -> bool:
        """Whether the policy draws the boundary to turn to (``"random-side"``, ``"random"``)."""
        return self.policy in ("random-side", "random")

    @property
    def random_margin(self) -> bool:
        """Whether the policy draws an extra margin (``"random-margin"``, ``"random"``)."""
        return self.policy in ("random-margin", "random")


@dataclass
class Navigator:
    """The desired heading φ0: a fixed heading, or toward a goal through waypoints.

    ``waypoints`` (k, 2) are visited in order; the last one is the goal. A
    waypoint within ``tolerance`` counts as reached. With ``heading`` set the
    agent has no goal and never arrives.

    Parameters
    ----------
    heading : float, optional
        A fixed desired heading in radians, finite; give it or ``waypoints``.
    waypoints : array_like, shape (k, 2), optional
        Finite points to visit in order, k >= 1; give them or ``heading``.
    tolerance : float, default 0.1
        Distance within which a waypoint counts as reached, > 0.
    """

    heading: float | None = None
    waypoints: np.ndarray | None = None
    tolerance: float = 0.1
    index: int = field(default=0, init=False)

    def __post_init__(self):
        if (self.heading is None) == (self.waypoints is None):
            raise ParameterError(
                "give exactly one of heading= or waypoints= (a goal is one waypoint)"
            )
        if self.waypoints is not None:
            w = np.asarray(self.waypoints, dtype=np.float64).reshape(-1, 2)
            if len(w) == 0 or not np.all(np.isfinite(w)):
                raise ParameterError(
                    f"waypoints must be finite (k, 2) with k >= 1, got {self.waypoints!r}"
                )
            self.waypoints = w
        elif not math.isfinite(self.heading):
            raise ParameterError(f"heading must be finite, got heading={self.heading!r}")
        check_positive("tolerance", self.tolerance)

    @classmethod
    def to_goal(cls, goal, *, tolerance: float = 0.1) -> Navigator:
        """A navigator to one goal point.

        Parameters
        ----------
        goal : array_like, shape (2,)
            The goal position.
        tolerance : float, keyword-only
            Distance within which the goal counts as reached, > 0 (default 0.1).

        Returns
        -------
        Navigator
            With ``waypoints`` the single point ``goal``.
        """
        return cls(waypoints=np.asarray(goal, dtype=np.float64).reshape(1, 2), tolerance=tolerance)

    @property
    def goal(self) -> np.ndarray | None:
        """The last waypoint, shape (2,), or None with a fixed heading."""
        return None if self.waypoints is None else self.waypoints[-1]

    def desired(self, q) -> tuple[float, bool]:
        """``(φ0, arrived)`` at position ``q``; advances past reached waypoints.

        Parameters
        ----------
        q : ndarray, shape (2,)
            The agent's position.

        Returns
        -------
        phi0 : float
            The desired heading in radians: the fixed heading, or the direction
            to the next waypoint not yet reached (to the goal once all are).
        arrived : bool
            Whether the goal (the last waypoint) is reached; always False with a
            fixed heading.
        """
        if self.waypoints is None:
            return wrap_angle(self.heading), False
        while self.index < len(self.waypoints):
            d = self.waypoints[self.index] - q
            if math.hypot(d[0], d[1]) > self.tolerance:
                return math.atan2(d[1], d[0]), False
            self.index += 1
        d = self.waypoints[-1] - q
        return math.atan2(d[1], d[0]), True


class ConstantVelocity:
    """Non-reactive traffic: constant speed and turn rate (default straight).

    Parameters
    ----------
    speed : float
        The constant speed, >= 0.
    omega : float
        The constant turn rate in rad per unit time (default 0: a straight line).
    """

    def __init__(self, speed: float, omega: float = 0.0):
        self.speed = check_positive("speed", speed, allow_zero=True)
        self.omega = float(omega)
        self.info: dict = {}
        self.events: list = []
        self.done = False

    def control(self, i, t, poses, velocities, dt, rng):
        """The inputs for the next period: always ``(speed, omega)``.

        Parameters
        ----------
        i : int
            This agent's index in ``poses``.
        t : float
            The time now.
        poses : ndarray, shape (n, 3)
            Every agent's pose ``[x, y, heading]``.
        velocities : ndarray, shape (n, 2)
            Every agent's velocity vector now (its held speed along its heading).
        dt : float
            The control period, > 0.
        rng : numpy.random.Generator
            The run's randomness.

        Returns
        -------
        v : float
            The speed.
        omega : float
            The turn rate.
        """
        return self.speed, self.omega


class AvoidingUnicycle:
    """The evader of eq. (3.13), usable for every agent of a swarm.

    Parameters
    ----------
    speed : float
        Constant cruise speed v_e > 0 (avoidance by heading only, §3.2.1).
    navigator : Navigator
        Where it wants to go (φ0).
    avoidance : CollisionAvoidance
        How it detects and resolves conflicts (radius, margin, policy).
    gain : float
        The gain γ of the heading law, > 0; ``gain·dt <= 1`` keeps the zero-order hold from
        overshooting (the turn is also capped at the remaining error).
    omega_max : float
        Turn-rate limit.
    stop_at_goal : bool
        Stop (speed 0, no longer an obstacle that moves) when the goal is reached.

    Notes
    -----
    With a cone policy the turn toward the target goes the way that stays in
    the current gap of free headings
    (:func:`~distswarm.avoidance.deconfliction.gap_turn`, Definition 2), never
    the short way through B_ep, and never past the target in one period. (The
    ``"orca"`` policy turns the short way to its target: its permitted set is
    ORCA's, not B_ep.)

    After each :meth:`control` call, ``info`` holds ``nu`` (1 when avoiding),
    ``target`` (the heading steered to: φ0 or β̂), ``desired`` (φ0),
    ``blocked`` (1 when every heading collided), ``side`` (the drawn
    boundary of a stochastic policy: −1 clockwise, +1 counter-clockwise, 0
    the closest, eq. 3.12), ``inside`` (1 when the current heading is inside
    B_ep of the inflated radius, the cone it avoids) and ``inside_pz`` (inside
    B_ep at R_pz itself; the thesis assumes "φe ∉ B_ep at all times"); the
    ``"orca"`` policy does not compute B_ep and records 0 for both.
    """

    def __init__(
        self,
        speed: float,
        navigator: Navigator,
        avoidance: CollisionAvoidance,
        *,
        gain: float = 2.0,
        omega_max: float = math.inf,
        stop_at_goal: bool = True,
    ):
        self.speed = check_positive("speed", speed)
        self.navigator = navigator
        self.avoidance = avoidance
        self.gain = check_positive("gain", gain)
        self.limits = UnicycleLimits(0.0, self.speed, omega_max)
        self.stop_at_goal = bool(stop_at_goal)
        self.info: dict = {}
        self.events: list = []
        self.done = False
        self._side: str | None = None
        self._extra = 0.0
        self._active = False
        self._arcs: list | None = None  # B_ep of this period (None: not the cone policy)
        self._prev_target: float | None = None  # β̂ of the last period, while tracking it

    def _orca_target(self, i, poses, velocities, desired, dt):
        """ORCA: ``(target, active, blocked)``, the permitted heading closest to ``desired``."""
        av = self.avoidance
        q, phi = poses[i, :2], float(poses[i, 2])
        others = np.arange(len(poses)) != i
        near = np.hypot(*(poses[others, :2] - q).T) <= av.sensing_range
        if not np.any(near):
            return desired, False, False
        R = av.R_pz * (1.0 + av.margin)
        arcs = orca_blocked_headings(
            q,
            self.speed,
            phi,
            poses[others, :2][near],
            velocities[others][near],
            R,
            av.orca_horizon,
            dt=dt,
        )
        if arcs == [FULL_CIRCLE]:
            return (
                least_bad_heading(q, self.speed, poses[others, :2], velocities[others]),
                True,
                True,
            )
        for s, e in arcs:
            if arc_contains([(s, e)], desired):
                near_s = (desired - s) % (2 * math.pi) <= (e - desired) % (2 * math.pi)
                return (s if near_s else e), True, False
        return desired, False, False

    def collision_set(self, i, poses, velocities) -> list:
        """B_ep of agent i from the neighbours it senses (cone radius R_pz·(1 + margin)).

        Within the inflated zone of a neighbour, the half circle toward the
        nearest such one stands for its cone (the cone is undefined there).

        Parameters
        ----------
        i : int
            This agent's index in ``poses``.
        poses : ndarray, shape (n, 3)
            Every agent's pose ``[x, y, heading]``.
        velocities : ndarray, shape (n, 2)
            Every agent's velocity vector.

        Returns
        -------
        list of (start, end)
            The collision headings as merged counter-clockwise arcs, in radians;
            ``[(−π, π)]`` when every heading collides, ``[]`` when none does.
        """
        av = self.avoidance
        q = poses[i, :2]
        others = np.arange(len(poses)) != i
        rel = poses[others, :2] - q
        dist = np.hypot(rel[:, 0], rel[:, 1])
        near = dist <= av.sensing_range
        R = av.R_pz * (1.0 + av.margin + self._extra)
        if not np.any(near):
            return []
        qp, vp, d = poses[others, :2][near], velocities[others][near], dist[near]
        inside = d <= R
        if np.any(inside):
            # already within the (inflated) zone of someone: the cone is undefined;
            # escape straight away from the nearest such neighbour (its arc is half the circle),
            # and keep out of B_ep at R_pz itself of those it is not yet within R_pz of
            k = int(np.argmin(np.where(inside, d, np.inf)))
            away = math.atan2(-(qp[k, 1] - q[1]), -(qp[k, 0] - q[0]))
            toward = wrap_angle(away + math.pi)
            arcs = [(wrap_angle(toward - 0.5 * math.pi), wrap_angle(toward + 0.5 * math.pi))]
            band = inside & (d > av.R_pz)
            if np.any(band):
                arcs += collision_headings(q, self.speed, qp[band], vp[band], av.R_pz)
            rest = (
                collision_headings(q, self.speed, qp[~inside], vp[~inside], R)
                if np.any(~inside)
                else []
            )
            return arc_union(arcs + rest)
        return collision_headings(q, self.speed, qp, vp, R)

    def control(self, i, t, poses, velocities, dt, rng):
        """The inputs for the next period: the cruise speed and the heading law's turn rate.

        Eq. (3.13) as read: the turn toward φ0, or toward the heading the policy
        picks while avoiding; ``(0, 0)`` once the goal is reached with
        ``stop_at_goal``. Sets ``info`` (see the notes) and appends a
        ``goal_reached`` event when it arrives.

        Parameters
        ----------
        i : int
            This agent's index in ``poses``.
        t : float
            The time now.
        poses : ndarray, shape (n, 3)
            Every agent's pose ``[x, y, heading]``.
        velocities : ndarray, shape (n, 2)
            Every agent's velocity vector now (its held speed along its heading).
        dt : float
            The control period, > 0.
        rng : numpy.random.Generator
            The run's randomness.

        Returns
        -------
        v : float
            The speed: ``speed``, or 0 at the goal.
        omega : float
            The turn rate, within ``omega_max``, never past the target in one period.
        """
        q, phi = poses[i, :2], float(poses[i, 2])
        desired, arrived = self.navigator.desired(q)
        if arrived and self.stop_at_goal:
            if not self.done:
                self.events.append(("goal_reached", -1, f"agent {i} reached its goal"))
            self.done = True
            self.info = {
                "nu": 0.0,
                "target": desired,
                "desired": desired,
                "blocked": 0.0,
                "side": 0.0,
                "inside": 0.0,
                "inside_pz": 0.0,
            }
            return 0.0, 0.0
        self._arcs = None
        if self.avoidance.policy == "orca":
            target, active, blocked = self._orca_target(i, poses, velocities, desired, dt)
        else:
            target, active, blocked = self._cone_target(i, poses, velocities, desired, rng)
        self._active = active
        arcs = self._arcs if self._arcs is not None and not blocked else []
        err = gap_turn(arcs, phi, target)  # within the gap: never through B_ep
        # proportional, saturated, and never past the target in one period
        omega = math.copysign(min(self.gain * abs(err), self.limits.omega_max, abs(err) / dt), err)
        tracking = self._arcs is not None and active and not blocked
        if self.avoidance.feedforward and tracking and self._prev_target is not None:
            omega = self._feedforward(omega, arcs, phi, target, dt)
        self._prev_target = target if tracking else None
        side = {None: 0.0, "cw": -1.0, "ccw": 1.0}[self._side]
        cone = self._arcs is not None
        inside = cone and (blocked or (bool(arcs) and bool(arc_contains(arcs, phi))))
        self.info = {
            "nu": float(active),
            "target": target,
            "desired": desired,
            "blocked": float(blocked),
            "side": side,
            "inside": float(inside),
            "inside_pz": float(cone and self._inside_pz(i, poses, velocities, phi)),
        }
        return self.speed, omega

    def _feedforward(self, omega, arcs, phi, target, dt):
        """Add the boundary's rate (β̂ over the last period) to the turn, saturated at the
        turn-rate limit and kept within the current gap of free headings: a heading on a
        boundary that advances into the gap moves with it instead of lagging into B_ep. A
        heading already inside B_ep turns the way out toward where the boundary will be,
        never past it and never across the gap beyond it into another arc."""
        rate = wrap_angle(target - self._prev_target) / dt
        if abs(rate) * dt > _FF_JUMP or not arcs:
            return omega  # another boundary than last period's: no rate to follow
        lim = self.limits.omega_max
        if not arc_contains(arcs, phi):  # on the boundary, in the gap: follow it, in the gap
            omega = min(max(omega + rate, -lim), lim)
            left, right = _gap(arcs, phi)
            return min(max(omega, -_ccw(left, phi) / dt), _ccw(phi, right) / dt)
        # lagging inside B_ep: turn toward where the boundary will be, never past it, and only
        # the way out (the escape's direction)
        err = gap_turn(arcs, phi, target)
        ahead = err + rate * dt
        if ahead * err <= 0.0:
            return omega
        omega_ff = math.copysign(min(self.gain * abs(err) + abs(rate), lim, abs(ahead) / dt), err)
        past = omega_ff * dt - err  # beyond the arc's end, into the gap there
        if past * err > 0.0 and turn_crosses(arcs, target, target + past, 1 if err > 0 else -1):
            return math.copysign(min(abs(omega_ff), abs(err) / dt), err)  # the gap is narrower
        return omega_ff

    def _inside_pz(self, i, poses, velocities, phi) -> bool:
        """Whether the heading is inside B_ep at R_pz (not inflated), for the record."""
        if not self._arcs:
            return False  # nothing blocked at the inflated radius: nothing at R_pz either
        arcs = self._arcs_pz(i, poses, velocities)
        if arcs is None:
            return True  # within a protected zone: every heading counts
        return bool(arcs) and bool(arc_contains(arcs, phi))

    def _cone_target(self, i, poses, velocities, desired, rng):
        """Eq. (3.12) as read: ``(target, active, blocked)``; draws a stochastic policy's
        side and margin when avoidance switches on, and forgets them when it switches off."""
        q, phi = poses[i, :2], float(poses[i, 2])
        arcs = self.collision_set(i, poses, velocities)
        self._arcs = arcs
        if arcs == [FULL_CIRCLE]:
            others = np.arange(len(poses)) != i
            return (
                least_bad_heading(q, self.speed, poses[others, :2], velocities[others]),
                True,
                True,
            )
        rule = self.avoidance.boundary
        target, active = safe_heading(arcs, desired, phi, side=self._side, boundary=rule)
        if active and not self._active:
            self._activate(rng)
            if self._side is not None:
                target, _ = safe_heading(arcs, desired, phi, side=self._side, boundary=rule)
        elif not active and self._active:
            self._side, self._extra = None, 0.0
        if arc_contains(arcs, phi):
            target = self._escape(i, poses, velocities, arcs, phi, target)
        return target, active, False

    def _escape(self, i, poses, velocities, arcs, phi, target):
        """The heading to escape to from inside the (inflated) arcs: an end of the arc holding
        the heading, the nearer one unless its turn crosses an arc of B_ep at R_pz itself
        (other than one it starts in) while the other end's does not: the inflated arcs can
        merge arcs at R_pz, and the margin band can hold an inner arc between the heading
        and the nearer end. If both turns cross one, the heading leaves the arc at R_pz it is
        in by its nearer end, or (free at R_pz) is held."""
        inner = self._arcs_pz(i, poses, velocities)
        if inner is None or not inner or inner == [FULL_CIRCLE]:
            return target  # within R_pz of someone, or nothing to cross: the nearer end
        own = [a for a in inner if arc_contains([a], phi)]
        others = [a for a in inner if a not in own]
        s, e = next(a for a in arcs if arc_contains([a], phi))
        ok = {end: not turn_crosses(others, phi, end, d) for end, d in ((s, -1), (e, 1))}
        if not (ok[s] or ok[e]):
            if not own:
                return phi
            a, b = own[0]
            return a if _ccw(a, phi) <= _ccw(phi, b) else b
        near = s if abs(wrap_angle(target - s)) <= abs(wrap_angle(target - e)) else e
        far = e if near == s else s
        return far if ok[far] and not ok[near] else near

    def _arcs_pz(self, i, poses, velocities):
        """B_ep at R_pz itself (not inflated) from the neighbours sensed; None when within
        R_pz of one of them."""
        av = self.avoidance
        q = poses[i, :2]
        others = np.arange(len(poses)) != i
        dist = np.hypot(*(poses[others, :2] - q).T)
        near = dist <= av.sensing_range
        if np.any(dist[near] <= av.R_pz):
            return None
        return collision_headings(
            q, self.speed, poses[others, :2][near], velocities[others][near], av.R_pz
        )

    def _activate(self, rng):
        av = self.avoidance
        if av.random_side:
            self._side = "cw" if rng.random() < 0.5 else "ccw"
        if av.random_margin:
            self._extra = float(rng.uniform(0.0, av.margin_spread))
