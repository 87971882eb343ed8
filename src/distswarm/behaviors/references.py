"""Reference velocity signals for a leader (thesis §5.3): steps, ramps, waypoints.

Functions of time only, so the runner integrates across their jumps exactly.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from .._serial import Serialisable
from .._validate import check_positive
from ..errors import ParameterError

__all__ = ["Ramp", "Reference", "Step", "Waypoints", "reference_from_params"]


def _vector(name: str, value, *, nonzero: bool = True) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (2,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} must be a finite 2-vector, got {name}={value!r}")
    if nonzero and not np.any(v):
        raise ParameterError(f"{name} must be non-zero, got {name}={value!r}")
    return v


def _time(name: str, value) -> float:
    return check_positive(name, value, allow_zero=True)


class Reference(ABC, Serialisable):
    """A reference velocity signal ``u_ref(t)`` in R² (a function of time only)."""

    @abstractmethod
    def velocity(self, t: float) -> np.ndarray:
        """``u_ref(t)``, shape (2,).

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            The reference velocity at ``t``.
        """

    @abstractmethod
    def displacement(self, t: float) -> np.ndarray:
        """``∫₀ᵗ u_ref(τ) dτ``, shape (2,): where the reference has gone by ``t``.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            The displacement, 0 at ``t = 0``.
        """

    @abstractmethod
    def breakpoints(self, t_final: float) -> np.ndarray:
        """Times where ``u_ref`` jumps (or its slope does).

        Parameters
        ----------
        t_final : float
            The run's final time.

        Returns
        -------
        ndarray, shape (k,)
            The times in ``(0, t_final)``, ascending.
        """

    @abstractmethod
    def as_dict(self) -> dict:
        """JSON-ready description.

        Returns
        -------
        dict
            ``"kind"`` (``"step"``, ``"ramp"`` or ``"waypoints"``) and the
            signal's arguments, lists for vectors.
        """

    _peak_speed: float

    @property
    def peak_speed(self) -> float:
        """The largest ``‖u_ref(t)‖`` over all t (inf for a ramp that never ends)."""
        return self._peak_speed


class Step(Reference):
    """Step velocity: ``u_ref(t) = velocity`` for ``t >= t0``, 0 before (as in thesis §5.3).

    Parameters
    ----------
    velocity : array_like, shape (2,)
        Finite, non-zero.
    t0 : float
        Step time, >= 0.
    """

    def __init__(self, velocity, *, t0: float = 0.0):
        self.v = _vector("velocity", velocity)
        self.t0 = _time("t0", t0)
        self._peak_speed = float(np.linalg.norm(self.v))

    def _init_args(self) -> dict:
        return {"velocity": self.v, "t0": self.t0}

    @classmethod
    def polar(cls, speed: float, heading: float = 0.0, *, t0: float = 0.0) -> Step:
        """A step of the given speed (> 0) along ``heading`` (radians).

        Parameters
        ----------
        speed : float
            The step's speed ``‖u_ref‖``, > 0.
        heading : float
            Its direction in radians, finite (default 0: along +x).
        t0 : float, keyword-only
            Step time, >= 0 (default 0).

        Returns
        -------
        Step
            ``Step(speed · (cos heading, sin heading), t0=t0)``.
        """
        speed = check_positive("speed", speed)
        if not np.isfinite(heading):
            raise ParameterError(f"heading must be finite, got heading={heading!r}")
        return cls(speed * np.array([np.cos(heading), np.sin(heading)]), t0=t0)

    def velocity(self, t):
        """``u_ref(t)``, shape (2,): ``velocity`` from ``t0`` on, 0 before.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            The reference velocity at ``t``.
        """
        return self.v.copy() if t >= self.t0 else np.zeros(2)

    def displacement(self, t):
        """``∫₀ᵗ u_ref(τ) dτ``, shape (2,): ``velocity · max(0, t − t0)``.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            Where the reference has gone by ``t``.
        """
        return self.v * max(0.0, t - self.t0)

    def breakpoints(self, t_final):
        """Times in ``(0, t_final)`` where ``u_ref`` jumps: ``t0`` where it lies there.

        Parameters
        ----------
        t_final : float
            The run's final time.

        Returns
        -------
        ndarray, shape (k,)
            The breakpoints, ascending.
        """
        return np.array([self.t0]) if 0.0 < self.t0 < t_final else np.empty(0)

    def as_dict(self):
        """JSON-ready description: ``{"kind": "step", "velocity": [vx, vy], "t0": t0}``.

        Returns
        -------
        dict
            The signal's kind and arguments, lists for vectors.
        """
        return {"kind": "step", "velocity": self.v.tolist(), "t0": self.t0}

    def __repr__(self):
        return f"Step(velocity={self.v.tolist()!r}, t0={self.t0!r})"


class Ramp(Reference):
    """Ramp velocity: ``u_ref(t) = acceleration · clip(t − t0, 0, t1 − t0)``.

    Parameters
    ----------
    acceleration : array_like, shape (2,)
        Finite, non-zero.
    t0 : float
        Start of the ramp, >= 0.
    t1 : float, optional
        End of the ramp (> t0): the velocity holds its value after it. Default:
        the ramp never ends.
    """

    def __init__(self, acceleration, *, t0: float = 0.0, t1: float | None = None):
        self.a = _vector("acceleration", acceleration)
        self.t0 = _time("t0", t0)
        if t1 is not None:
            t1 = check_positive("t1", t1)
            if not t1 > self.t0:
                raise ParameterError(f"t1 must be > t0={self.t0:g}, got t1={t1!r}")
        self.t1 = t1
        a = float(np.linalg.norm(self.a))
        self._peak_speed = math.inf if t1 is None else a * (t1 - self.t0)

    def _init_args(self) -> dict:
        return {"acceleration": self.a, "t0": self.t0, "t1": self.t1}

    def _tau(self, t):
        tau = max(0.0, t - self.t0)
        return tau if self.t1 is None else min(tau, self.t1 - self.t0)

    def velocity(self, t):
        """``u_ref(t)``, shape (2,): ``acceleration · clip(t − t0, 0, t1 − t0)``.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            The reference velocity at ``t``.
        """
        return self.a * self._tau(t)

    def displacement(self, t):
        """``∫₀ᵗ u_ref(τ) dτ``, shape (2,): quadratic along the ramp, linear after ``t1``.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            Where the reference has gone by ``t``.
        """
        tau = self._tau(t)
        return self.a * (0.5 * tau**2 + tau * max(0.0, t - self.t0 - tau))

    def breakpoints(self, t_final):
        """Times in ``(0, t_final)`` where the slope of ``u_ref`` jumps: ``t0`` and ``t1``.

        Each where it lies in the range (``t1`` where the ramp ends).

        Parameters
        ----------
        t_final : float
            The run's final time.

        Returns
        -------
        ndarray, shape (k,)
            The breakpoints, ascending.
        """
        b = [self.t0] + ([] if self.t1 is None else [self.t1])
        return np.array([v for v in b if 0.0 < v < t_final])

    def as_dict(self):
        """JSON-ready description.

        ``{"kind": "ramp", "acceleration": [ax, ay], "t0": t0, "t1": t1}``.

        Returns
        -------
        dict
            The signal's kind and arguments, lists for vectors.
        """
        return {"kind": "ramp", "acceleration": self.a.tolist(), "t0": self.t0, "t1": self.t1}

    def __repr__(self):
        return f"Ramp(acceleration={self.a.tolist()!r}, t0={self.t0!r}, t1={self.t1!r})"


class Waypoints(Reference):
    """A polyline at constant speed: the reference velocity that walks ``points``.

    ``u_ref`` is ``speed`` along segment k while the path is on it, zero before
    ``t0`` and after the last point. The path is relative: the leader is asked
    to move *by* the path's displacements, from wherever it starts.

    Parameters
    ----------
    points : array_like, shape (k, 2)
        The path's k >= 2 finite points, consecutive points distinct.
    speed : float
        Path speed, > 0.
    t0 : float
        Start time, >= 0.
    """

    def __init__(self, points, *, speed: float, t0: float = 0.0):
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise ParameterError(
                f"points must be a finite (k, 2) array with k >= 2, got shape {p.shape}"
            )
        seg = np.diff(p, axis=0)
        length = np.linalg.norm(seg, axis=1)
        if not np.all(length > 0):
            k = int(np.argmin(length))
            raise ParameterError(f"waypoints {k} and {k + 1} coincide: {p[k].tolist()}")
        self.points = p
        self.speed = check_positive("speed", speed)
        self.t0 = _time("t0", t0)
        self._dirs = seg / length[:, None]
        self._times = self.t0 + np.concatenate([[0.0], np.cumsum(length)]) / self.speed
        self._peak_speed = self.speed

    def _segment(self, t) -> int:
        """Index of the segment in force at t, or -1 before / after the path."""
        if t < self.t0 or t >= self._times[-1]:
            return -1
        return int(np.searchsorted(self._times, t, side="right") - 1)

    def velocity(self, t):
        """``u_ref(t)``, shape (2,): ``speed`` along the segment in force.

        Zero before ``t0`` and after the last point.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            The reference velocity at ``t``.
        """
        k = self._segment(t)
        return np.zeros(2) if k < 0 else self.speed * self._dirs[k]

    def displacement(self, t):
        """``∫₀ᵗ u_ref(τ) dτ``, shape (2,): the point reached, relative to the first one.

        Parameters
        ----------
        t : float
            Time.

        Returns
        -------
        ndarray, shape (2,)
            Where the reference has gone by ``t``.
        """
        tc = min(max(t, self.t0), self._times[-1])
        k = min(int(np.searchsorted(self._times, tc, side="right") - 1), len(self._dirs) - 1)
        base = self.points[k] - self.points[0]
        return base + self.speed * (tc - self._times[k]) * self._dirs[k]

    def breakpoints(self, t_final):
        """Times in ``(0, t_final)`` where ``u_ref`` jumps: ``t0`` and the arrival at each point.

        Parameters
        ----------
        t_final : float
            The run's final time.

        Returns
        -------
        ndarray, shape (k,)
            The breakpoints, ascending.
        """
        return self._times[(self._times > 0.0) & (self._times < t_final)].copy()

    def as_dict(self):
        """JSON-ready description.

        ``{"kind": "waypoints", "points": [[x, y], ...], "speed": speed, "t0": t0}``.

        Returns
        -------
        dict
            The signal's kind and arguments, lists for vectors.
        """
        return {
            "kind": "waypoints",
            "points": self.points.tolist(),
            "speed": self.speed,
            "t0": self.t0,
        }

    def __repr__(self):
        return f"Waypoints(points={self.points.tolist()!r}, speed={self.speed!r}, t0={self.t0!r})"


def reference_from_params(p) -> Reference:
    """The reference signal a :class:`~distswarm.params.LeaderFollowerParams` describes.

    ``reference="step"``: :meth:`Step.polar` of ``speed`` along ``heading`` from ``t0``;
    ``"ramp"``: a ramp from ``t0`` reaching ``speed`` at ``ramp_end``; ``"waypoints"``:
    the points of ``waypoints`` (``"x,y;x,y;..."``) at ``speed``, from ``t0``.

    Parameters
    ----------
    p : LeaderFollowerParams
        Its ``reference`` (``"step"``, ``"ramp"``, or anything else for
        ``"waypoints"``), ``speed`` (length/time, > 0), ``heading`` (radians;
        step and ramp only), ``t0`` (time, >= 0), ``ramp_end`` (time, > ``t0``;
        ramp only: the acceleration is ``speed / (ramp_end − t0)`` along
        ``heading``) and ``waypoints`` (waypoints only).

    Returns
    -------
    Reference
        A :class:`Step`, :class:`Ramp` or :class:`Waypoints`.

    Raises
    ------
    ParameterError
        If ``waypoints`` does not read as ``"x,y;x,y;..."``, or the signal's
        own checks refuse the values.
    """
    if p.reference == "step":
        return Step.polar(p.speed, p.heading, t0=p.t0)
    if p.reference == "ramp":  # LeaderFollowerParams checked ramp_end > t0
        acc = p.speed / (p.ramp_end - p.t0)
        return Ramp([acc * math.cos(p.heading), acc * math.sin(p.heading)], t0=p.t0, t1=p.ramp_end)
    try:
        pts = [[float(v) for v in q.split(",")] for q in p.waypoints.split(";") if q.strip()]
    except ValueError:
        pts = None
    if pts is None or any(len(q) != 2 for q in pts):
        raise ParameterError(f"waypoints must read 'x,y;x,y;...', got {p.waypoints!r}")
    return Waypoints(pts, speed=p.speed, t0=p.t0)
