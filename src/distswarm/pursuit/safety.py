"""Separation by construction: a one-step control barrier function on the pursuer's input.

Whatever the MPC asks for, the pursuer applies an input that keeps it out of the
evader's zone at the next sample, for every position the evader can reach in one
period, whatever policy it runs (speed ``v_e``, turn rate at most ``omega_e_max``):

    min over the evader's reach of ‖q_p⁺(u) − q_e⁺‖ − R  >=  (1 − α)·(‖q_p − q_e‖ − R)

(a discrete-time control barrier function, h = distance − R, decay α ∈ (0, 1]). The
pursuer's next position ``q_p⁺(u)`` is its exact unicycle step; the evader's reach is
the arc of its exact steps over the turn rates, sampled, with the sampling error
subtracted. The filter changes the MPC's input only when it violates the condition,
by the smallest change (a two-variable problem solved by SciPy's SLSQP on the exact
constraint). If the robust condition cannot be met it tries the evader it models (its
next position known exactly); if that fails too it applies the backup manoeuvre: the
input on a grid that maximises the smaller of the next distance and the closest
approach of the straight-line continuation (eq. 3.7). Each outcome is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .._validate import check_positive
from ..avoidance.cone import closest_approach
from ..dynamics import unicycle_step
from ..errors import ParameterError

__all__ = ["FILTER_OUTCOMES", "SafeInput", "SafetyFilter"]

#: what the filter did: kept the input, changed it (robust), changed it for the modelled
#: evader only, or applied the backup manoeuvre
FILTER_OUTCOMES = ("kept", "filtered", "modelled", "backup")


@dataclass(frozen=True)
class SafeInput:
    """The input to apply and what the filter did to get it.

    Parameters
    ----------
    u : ndarray (2,)
        The input ``(v_p, ω_p)`` to apply.
    outcome : str
        What the filter did, one of :data:`FILTER_OUTCOMES`.
    margin : float
        The robust barrier's left side minus its right side at ``u`` (>= 0: the
        robust condition holds; NaN for the backup manoeuvre of an infeasible MPC).
    """

    u: np.ndarray  #: (2,) v_p, ω_p
    outcome: str  #: one of :data:`FILTER_OUTCOMES`
    margin: float  #: the robust barrier's left side minus its right side at ``u``


class SafetyFilter:
    """The one-step barrier of the module docstring.

    Parameters
    ----------
    R : float
        The distance kept, > 0 (the hijack uses the evader's cone radius
        ``R_pz·(1 + margin)``, beyond R_pz).
    dt : float
        Control period, > 0.
    v_bounds : (float, float)
        The pursuer's speed bounds ``0 <= v_min <= v_max``.
    omega_max : float
        The pursuer's turn-rate bound, > 0.
    v_e : float
        The evader's speed, > 0.
    omega_e_max : float
        The evader's turn-rate bound, > 0 (``inf``: its reach is the disc of radius
        ``v_e·dt``).
    alpha : float, optional
        The barrier's decay α in (0, 1] (default 0.5).
    samples : int, optional
        Turn rates sampled on the evader's reach (default 33).
    """

    def __init__(
        self,
        *,
        R: float,
        dt: float,
        v_bounds,
        omega_max: float,
        v_e: float,
        omega_e_max: float,
        alpha: float = 0.5,
        samples: int = 33,
    ):
        self.R = check_positive("R", R)
        self.dt = check_positive("dt", dt)
        lo, hi = (float(v) for v in v_bounds)
        if not (0 <= lo <= hi and math.isfinite(hi)):
            raise ParameterError(
                f"v_bounds must satisfy 0 <= v_min <= v_max < inf, got {v_bounds!r}"
            )
        self.v_bounds = (lo, hi)
        self.omega_max = check_positive("omega_max", omega_max)
        self.v_e = check_positive("v_e", v_e)
        self.omega_e_max = check_positive("omega_e_max", omega_e_max, allow_inf=True)
        self.alpha = check_positive("alpha", alpha)
        if self.alpha > 1.0:
            raise ParameterError(f"alpha must be in (0, 1], got alpha={alpha!r}")
        if int(samples) < 3:
            raise ParameterError(f"samples must be >= 3, got samples={samples!r}")
        self.samples = int(samples)

    def reach(self, evader_pose) -> tuple[np.ndarray, float]:
        """The evader's positions after one period, sampled, and the sampling error bound.

        Parameters
        ----------
        evader_pose : array_like (3,)
            The evader's pose now.

        Returns
        -------
        points : ndarray (k, 2)
            Its exact unicycle steps at ``samples`` turn rates in ``[−ω_e, ω_e]``; with
            an unbounded turn rate, its position now (the reach is the disc about it).
        error : float
            A bound on the distance from any reachable position to the nearest point:
            half the spacing of the samples along the arc (``|dq/dω| <= v_e·dt²/2``), or
            ``v_e·dt`` for the disc.
        """
        e = np.asarray(evader_pose, dtype=np.float64)
        if not math.isfinite(self.omega_e_max):
            return e[None, :2].copy(), self.v_e * self.dt
        w = np.linspace(-self.omega_e_max, self.omega_e_max, self.samples)
        pts = unicycle_step(np.tile(e, (w.size, 1)), self.v_e, w, self.dt)[:, :2]
        spacing = 2.0 * self.omega_e_max / (self.samples - 1)
        return pts, 0.25 * self.v_e * self.dt**2 * spacing

    def _next(self, pursuer_pose, u):
        return unicycle_step(
            np.asarray(pursuer_pose, float).reshape(1, 3), float(u[0]), float(u[1]), self.dt
        )[0]

    def _h(self, pursuer_pose, u, points, error):
        q = self._next(pursuer_pose, u)[:2]
        return float(np.min(np.hypot(*(points - q).T))) - error - self.R

    def filter(self, evader_pose, pursuer_pose, u, *, evader_next=None) -> SafeInput:
        """The input to apply in place of ``u``.

        Parameters
        ----------
        evader_pose : array_like (3,)
            The evader's pose now.
        pursuer_pose : array_like (3,)
            The pursuer's pose now.
        u : array_like (2,)
            The input the MPC asks for (clipped to the bounds first).
        evader_next : array_like (2,), optional
            The evader's next position as the pursuer's model predicts it (keyword-only);
            tried when the robust condition cannot be met.

        Returns
        -------
        SafeInput
            The input, the outcome (:data:`FILTER_OUTCOMES`) and the robust margin.
        """
        e = np.asarray(evader_pose, dtype=np.float64)
        p = np.asarray(pursuer_pose, dtype=np.float64)
        u = self._clip(np.asarray(u, dtype=np.float64))
        h_now = max(float(np.hypot(*(p[:2] - e[:2]))) - self.R, 0.0)
        rhs = (1.0 - self.alpha) * h_now
        points, error = self.reach(e)
        margin = self._h(p, u, points, error) - rhs
        if margin >= 0.0:
            return SafeInput(u, "kept", margin)
        sets = [("filtered", points, error)]
        if evader_next is not None:
            sets.append(("modelled", np.asarray(evader_next, float).reshape(1, 2), 0.0))
        for outcome, pts, err in sets:
            v = self._closest(p, u, pts, err, rhs)
            if v is not None:
                return SafeInput(v, outcome, self._h(p, v, points, error) - rhs)
        v = self.backup(e, p, points, error)
        return SafeInput(v, "backup", self._h(p, v, points, error) - rhs)

    def _closest(self, p, u, pts, err, rhs):
        """The input nearest ``u`` (scaled by the bounds) meeting the barrier on ``pts``: the
        nearest feasible input of a fine grid, refined by SLSQP (local: the constraint is not
        convex) from it and from ``u``; None if no grid input and no refinement is feasible."""
        scale = np.array([max(self.v_bounds[1], 1e-9), self.omega_max])
        grid = self._grid()
        h = self._h_many(p, grid, pts, err) - rhs
        cost = np.sum(((grid - u) / scale) ** 2, axis=1)
        feasible = np.flatnonzero(h >= 0.0)
        candidates = [grid[feasible[np.argmin(cost[feasible])]]] if feasible.size else []
        bounds = [self.v_bounds, (-self.omega_max, self.omega_max)]
        cons = {"type": "ineq", "fun": lambda x: self._h(p, x, pts, err) - rhs}
        for x0 in [u, *candidates]:
            r = minimize(
                lambda x: float(np.sum(((x - u) / scale) ** 2)),
                x0,
                method="SLSQP",
                bounds=bounds,
                constraints=[cons],
                options={"maxiter": 50, "ftol": 1e-10},
            )
            candidates.append(self._clip(r.x))
        best = None
        for x in candidates:
            if self._h(p, x, pts, err) - rhs >= 0.0:
                c = float(np.sum(((x - u) / scale) ** 2))
                if best is None or c < best[0]:
                    best = (c, x)
        return None if best is None else best[1]

    def _clip(self, x):
        return np.array(
            [np.clip(x[0], *self.v_bounds), np.clip(x[1], -self.omega_max, self.omega_max)]
        )

    def _grid(self):
        v = np.linspace(*self.v_bounds, 25)
        w = np.linspace(-self.omega_max, self.omega_max, 41)
        return np.array([[a, b] for a in v for b in w])

    def _h_many(self, p, inputs, pts, err):
        q = unicycle_step(np.tile(p, (len(inputs), 1)), inputs[:, 0], inputs[:, 1], self.dt)
        d = np.hypot(q[:, None, 0] - pts[None, :, 0], q[:, None, 1] - pts[None, :, 1])
        return d.min(axis=1) - err - self.R

    def backup(self, evader_pose, pursuer_pose, points=None, error=None) -> np.ndarray:
        """The backup manoeuvre: on a grid of inputs, the one that maximises the smaller of
        the next robust distance and the closest approach (eq. 3.7) of the straight-line
        continuation of both (the evader along its heading at ``v_e``).

        Parameters
        ----------
        evader_pose : array_like (3,)
            The evader's pose now.
        pursuer_pose : array_like (3,)
            The pursuer's pose now.
        points, error : optional
            The evader's reach (:meth:`reach`), computed if not given.

        Returns
        -------
        ndarray (2,)
            The input ``(v_p, ω_p)``.
        """
        e = np.asarray(evader_pose, dtype=np.float64)
        p = np.asarray(pursuer_pose, dtype=np.float64)
        if points is None:
            points, error = self.reach(e)
        e1 = unicycle_step(e.reshape(1, 3), self.v_e, 0.0, self.dt)[0]
        ve = self.v_e * np.array([math.cos(e1[2]), math.sin(e1[2])])
        grid = self._grid()
        nxt = self._h_many(p, grid, points, error)
        q = unicycle_step(np.tile(p, (len(grid), 1)), grid[:, 0], grid[:, 1], self.dt)
        later = np.array(
            [
                closest_approach(
                    qk[:2] - e1[:2], ve - vk * np.array([math.cos(qk[2]), math.sin(qk[2])])
                ).distance
                for qk, vk in zip(q, grid[:, 0], strict=True)
            ]
        )
        return grid[int(np.argmax(np.minimum(nxt, later - self.R)))]
