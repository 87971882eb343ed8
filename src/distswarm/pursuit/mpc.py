"""The pursuer's model predictive controllers (thesis §3.3.3, eqs. 3.24-3.29), on CasADi.

* :class:`ApproachMPC` (3.24-3.26): drive the evader's pose in the pursuer's
  frame to a target relative pose on the guard set C; an NLP solved by IPOPT.
* :class:`ForcingMPC` (3.27-3.29): keep the evader in collision state on the
  chosen side of B_ep and drive its heading (and optionally its position) to
  the target set. ``method="nlp"``: the full nonlinear prediction
  (:func:`~distswarm.pursuit.model.pair_step`) solved by IPOPT.
  ``method="ltv"``: the thesis' version, one QP per period (3.27-3.28), the
  prediction model linearised step by step along the previous solution
  shifted by one period (the Jacobians by automatic differentiation, as the
  reading notes allow), solved by OSQP or, with ``qp_solver="qpoases"``, by
  qpOASES (active set; the faster at short horizons, see :class:`ForcingMPC`).

Both are warm-started from the previous solution shifted by one period. Each
solve returns an :class:`MPCStep` with the input to apply, the solver status,
iterations and wall time; a failed solve is reported (``success=False``) and
its input is the solver's last iterate clipped to the bounds, never a silent
zero (the pursuer passes it through its safety filter).

Cost weights: ``R`` (3 × 3, on the tracking measure y = (x, y, φ) error as in
3.25 and 3.29) and ``Q`` (2 × 2, on Δu); both must be symmetric positive
semi-definite.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._validate import check_int, check_positive
from ..errors import ParameterError
from ..params import BOUNDARY_DEFAULT, BOUNDARY_RULES
from .model import _wrap, approach_step, boundary_terms, pair_step

__all__ = ["QP_SOLVERS", "ApproachMPC", "ForcingMPC", "MPCStep", "check_weight"]


def check_weight(name: str, W, size: int) -> np.ndarray:
    """A symmetric positive semi-definite ``size × size`` weight, or a clear error.

    Parameters
    ----------
    name : str
        The weight's name, used in the error messages.
    W : array_like (size, size) or (size,)
        The weight matrix, or its ``size`` diagonal entries.
    size : int
        The matrix dimension wanted.

    Returns
    -------
    ndarray (size, size)
        ``W`` as a float64 matrix (diagonal entries expanded by ``numpy.diag``).

    Raises
    ------
    ParameterError
        If ``W`` is not a finite ``size × size`` matrix (or ``size`` entries), not
        symmetric, or has an eigenvalue below ``−1e-12·max(1, max|W|)``.
    """
    W = np.atleast_2d(np.asarray(W, dtype=np.float64))
    if W.shape == (1, size):
        W = np.diag(W[0])
    if W.shape != (size, size) or not np.all(np.isfinite(W)):
        raise ParameterError(
            f"{name} must be a finite {size}x{size} matrix (or {size} diagonal entries), "
            f"got shape {W.shape}"
        )
    if not np.allclose(W, W.T, atol=1e-12 * max(1.0, np.abs(W).max())):
        raise ParameterError(f"{name} must be symmetric, got {name}={W.tolist()}")
    lo = float(np.linalg.eigvalsh(W).min())
    if lo < -1e-12 * max(1.0, np.abs(W).max()):
        raise ParameterError(
            f"{name} must be positive semi-definite, its smallest eigenvalue is {lo:.3g}"
        )
    return W


@dataclass(frozen=True)
class MPCStep:
    """One MPC solve: the first input and what the solver said.

    Parameters
    ----------
    u : ndarray (2,)
        ``(v_p, ω_p)`` to apply: the first input of the solution, clipped to the bounds
        (of a failed solve: the solver's last iterate, or ``u_prev`` held).
    success : bool
        Whether the solver reported success.
    status : str
        The solver's return status (e.g. IPOPT's ``"Solve_Succeeded"``), or
        ``"non-finite linearisation"`` where the LTV model could not be formed.
    iterations : int
        The solver's iteration count (−1 where it reports none).
    solve_time : float
        Wall seconds of the solve, problem set-up included.
    cost : float
        The objective's value at the solution (NaN where unavailable).
    predicted : ndarray (N+1, nx)
        The predicted states over the horizon (NaN where unavailable).
    """

    u: np.ndarray  #: (2,) v_p, ω_p to apply
    success: bool
    status: str
    iterations: int
    solve_time: float  #: wall seconds
    cost: float
    predicted: np.ndarray  #: (N+1, nx) predicted states


def _ipopt_opts(max_iter):
    return (
        {"print_time": False, "error_on_fail": False},
        {
            "print_level": 0,
            "sb": "yes",
            "max_iter": max_iter,
            "tol": 1e-8,
            "acceptable_tol": 1e-5,
            "warm_start_init_point": "yes",
            "mu_init": 1e-3,
        },
    )


QP_SOLVERS = ("qpoases", "osqp")


@contextlib.contextmanager
def _quiet_stdout():
    """Silence stdout (qpOASES prints its licence banner when first instantiated).

    Both Python's ``sys.stdout`` (CasADi routes C++ output through it) and file
    descriptor 1 (output written by C directly).
    """
    with contextlib.suppress(AttributeError, OSError, ValueError):
        sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(io.StringIO()):
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _solve(opti, quiet: bool = False) -> None:
    """Solve; a failure (even an invalid number) is left for ``_finish`` to report, never raised."""
    try:
        if quiet:
            with _quiet_stdout():
                opti.solve_limited()
        else:
            opti.solve_limited()
    except RuntimeError:
        pass


class _Base:
    def __init__(self, horizon, dt, v_bounds, omega_max, R, Q):
        self.N = check_int("horizon", horizon, minimum=1)
        self.dt = check_positive("dt", dt)
        lo, hi = (float(v) for v in v_bounds)
        if not (0 <= lo <= hi and math.isfinite(hi)):
            raise ParameterError(
                f"v_bounds must satisfy 0 <= v_min <= v_max < inf, got {v_bounds!r}"
            )
        self.v_bounds = (lo, hi)
        self.omega_max = check_positive("omega_max", omega_max)
        self.R = check_weight("R", R, 3)
        self.Q = check_weight("Q", Q, 2)
        self._warm = None
        self._first_solve = True

    def _bounds(self, opti, U):
        opti.subject_to(opti.bounded(self.v_bounds[0], U[0, :], self.v_bounds[1]))
        opti.subject_to(opti.bounded(-self.omega_max, U[1, :], self.omega_max))

    def _du_cost(self, U, u_prev):
        Q = ca.DM(self.Q)
        c = 0
        for k in range(self.N):
            du = U[:, k] - (u_prev if k == 0 else U[:, k - 1])
            c += ca.bilin(Q, du, du)
        return c

    def _solve_from(self, opti, U, X, x0, u_prev, t0) -> MPCStep:
        """Warm-start from the shifted previous solution (or hold ``u_prev``), solve, report."""
        if self._warm is not None:
            opti.set_initial(U, self._warm[0])
            Xw = self._warm[1].copy()
            Xw[:, 0] = x0
            opti.set_initial(X, Xw)
        else:
            opti.set_initial(U, np.tile(u_prev.reshape(2, 1), (1, self.N)))
            opti.set_initial(X, np.tile(x0.reshape(-1, 1), (1, self.N + 1)))
        _solve(opti, quiet=self._first_solve)
        self._first_solve = False
        return self._finish(opti, U, X, t0, u_prev)

    def _clip(self, u):
        return np.array(
            [np.clip(u[0], *self.v_bounds), np.clip(u[1], -self.omega_max, self.omega_max)]
        )

    def _finish(self, opti, U, X, t0, u_prev) -> MPCStep:
        elapsed = time.perf_counter() - t0
        st = opti.stats()
        ok = bool(st.get("success", False))
        try:
            Uv = np.asarray(opti.debug.value(U)).reshape(2, self.N)
            Xv = np.asarray(opti.debug.value(X)).reshape(X.shape[0], self.N + 1)
            cost = float(opti.debug.value(opti.f))
        except RuntimeError:
            Uv = np.tile(np.asarray(u_prev, float).reshape(2, 1), (1, self.N))
            Xv = np.full((X.shape[0], self.N + 1), np.nan)
            cost, ok = math.nan, False
        if not np.all(np.isfinite(Uv)):
            Uv, ok = np.tile(np.asarray(u_prev, float).reshape(2, 1), (1, self.N)), False
        # warm start from a successful solve only: a failed iterate would poison the next one
        self._warm = (
            (np.hstack([Uv[:, 1:], Uv[:, -1:]]), np.hstack([Xv[:, 1:], Xv[:, -1:]])) if ok else None
        )
        return MPCStep(
            u=self._clip(Uv[:, 0]),
            success=ok,
            status=str(st.get("return_status", "unknown")),
            iterations=int(st.get("iter_count", -1)),
            solve_time=elapsed,
            cost=cost,
            predicted=Xv.T,
        )


class ForcingMPC(_Base):
    """The forcing manoeuvre (thesis §3.3.3.2, eqs. 3.27-3.29).

    Parameters
    ----------
    target_heading : float
        The target heading φ_T the evader is forced to (rad).
    desired_heading : float
        The evader's own desired heading φ0 (known to the attacker).
    v_e, gain, omega_e_max, R_evader : float
        The evader's speed, heading gain γ, turn-rate limit and the radius
        its cone uses (``R_pz·(1 + margin)``).
    R_pz : float
        Separation the pursuer keeps: ``‖q_p − q_e‖ >= max(R_pz, R_evader)·(1 + separation)``
        on every predicted step (soft), and ``>= max(R_pz, R_evader)`` after the first
        step, hard (the evader's next position does not depend on the pursuer's input:
        exact in the nonlinear MPC for the evader it models; the LTV MPC writes it on its
        linearised pursuer step, as the half-plane beyond the disc).
    side : int
        +1 or −1: the boundary of B_ep the evader is held on when its mode cannot
        be read from the state (:meth:`solve`'s ``mode`` is None).
    boundary : str
        The evader's rule (:data:`~distswarm.params.BOUNDARY_RULES`): with
        ``"desired"`` the MPC also keeps the boundary it holds the evader on the
        gap end closer to φ0, so that the evader keeps choosing it.
    target_position : array_like (2,), optional
        The target position q_T; if given, the position error enters the cost with
        ``R[:2, :2]``.
    horizon, dt : int, float
        N and the control period.
    v_bounds : tuple of float
        The pursuer's speed bounds ``(v_min, v_max)``, ``0 <= v_min <= v_max < inf``.
    omega_max : float
        The pursuer's turn-rate bound: ``|ω_p| <= omega_max``, > 0.
    R : array_like (3, 3) or (3,)
        Cost weight (3.29) on the tracking error of ``y = (x, y, φ)``: a symmetric
        positive semi-definite matrix or its diagonal.
    Q : array_like (2, 2) or (2,)
        Cost weight (3.29) on the input change ``Δu``: a symmetric positive
        semi-definite matrix or its diagonal.
    method : {"nlp", "ltv"}
        The full nonlinear prediction solved by IPOPT, or the thesis' version, one QP
        per period on the model linearised along the previous solution (see the
        module docstring).
    qp_solver : "osqp" (default) or "qpoases"
        The QP solver of the LTV method. From random starts of the guard set at
        N = 10, OSQP (ADMM) often stops at its iteration limit on these small,
        slack-penalised QPs where qpOASES (active set) solves every one, 5-10×
        faster; qpOASES's dense solves grow fast with N, though: at N = 20 its
        mean is above OSQP's and its cold start takes about a second, at N = 40
        it is not real-time (benchmarks/README.md).
    separation : float
        The relative buffer of the soft separation constraint (see ``R_pz``), >= 0.
    inside_margin : float
        How far inside the cone (radians) φ0 is held, so the evader stays in ν = 1.
    slack_weight : float
        Weight of the L1 slack on the soft constraints; each constraint is scaled
        to be dimensionless first (the separation by the radius it keeps).
    v_linearise : float
        The LTV method linearises along the previous solution shifted by one period,
        with the pursuer's speed there bounded below by this fraction of its top
        speed: at v = 0 the pursuer's position does not depend on its turn input, and
        a model linearised there can only move along one ray.
    apex_margin : float
        The held boundary's relative speed ``ρ`` (eq. 3.9) kept above this fraction of
        ``v_e``: at ``ρ = 0`` the two fly in formation at the cone's apex, where the
        boundary's sensitivity to the pursuer vanishes and the MPC stalls.
    max_iter : int
        IPOPT's iteration limit (``method="nlp"``), >= 1.

    Notes
    -----
    The evader's mode (the labelled boundary of B_ep it steers to, the other end of
    its gap and its turn; :func:`~distswarm.pursuit.modes.evader_mode`) is read from
    the measured state at each solve and held over the horizon, with constraints that
    keep both boundaries in existence (their ray meets the velocity circle ahead of
    ``v_p``, eq. 3.9): valid at any speed ratio. The soft constraints, per predicted
    step: separation, φ0 inside the cone by ``inside_margin``, the evader's heading
    nearer the held boundary than the other end of its arc (inside B_ep the evader
    turns to the arc's nearer end) and, with ``boundary="current"``, than the gap's
    other end; existence of the held boundary, and (``boundary="desired"``) existence of the
    gap's other end and the held boundary the closer to φ0.
    """

    _EXIST = 1e-3  # the boundaries' existence margin (disc, in units of v_e²)

    def __init__(
        self,
        *,
        target_heading: float,
        desired_heading: float,
        v_e: float,
        gain: float,
        omega_e_max: float,
        R_evader: float,
        R_pz: float,
        side: int = 1,
        boundary: str = BOUNDARY_DEFAULT,
        target_position=None,
        horizon: int = 20,
        dt: float = 0.1,
        v_bounds=(0.0, 1.0),
        omega_max: float = 2.0,
        R=(0.0, 0.0, 10.0),
        Q=(1.0, 1.0),
        method: str = "nlp",
        qp_solver: str = "osqp",
        separation: float = 0.05,
        inside_margin: float = 0.05,
        slack_weight: float = 1e3,
        v_linearise: float = 0.2,
        apex_margin: float = 1e-3,
        max_iter: int = 100,
    ):
        super().__init__(horizon, dt, v_bounds, omega_max, R, Q)
        if method not in ("nlp", "ltv"):
            raise ParameterError(f"method must be 'nlp' or 'ltv', got method={method!r}")
        if qp_solver not in QP_SOLVERS:
            raise ParameterError(
                f"qp_solver must be one of {', '.join(QP_SOLVERS)}, got qp_solver={qp_solver!r}"
            )
        if boundary not in BOUNDARY_RULES:
            raise ParameterError(
                f"boundary must be one of {BOUNDARY_RULES}, got boundary={boundary!r}"
            )
        self.qp_solver, self.boundary = qp_solver, boundary
        if side not in (1, -1):
            raise ParameterError(f"side must be +1 or -1, got side={side!r}")
        self.method, self.side = method, side
        self.phi_T, self.phi0 = float(target_heading), float(desired_heading)
        self.q_T = (
            None if target_position is None else np.asarray(target_position, float).reshape(2)
        )
        self.v_e = check_positive("v_e", v_e)
        self.gain = check_positive("gain", gain)
        if self.gain * self.dt > 1.0 + 1e-12:
            raise ParameterError(
                f"gain*dt must be <= 1 for the evader's law, got {self.gain * self.dt:g}"
            )
        self.omega_e_max = check_positive("omega_e_max", omega_e_max, allow_inf=True)
        self.R_ev = check_positive("R_evader", R_evader)
        check_positive("R_pz", R_pz)
        # the pursuer stays out of the zone the evader's cone uses (where the cone is undefined
        # and the evader simply flees), with a relative buffer
        self.R_sep = max(R_pz, self.R_ev) * (
            1.0 + check_positive("separation", separation, allow_zero=True)
        )
        self.R_hard = max(R_pz, self.R_ev)
        self.inside_margin = check_positive("inside_margin", inside_margin, allow_zero=True)
        self.slack_weight = check_positive("slack_weight", slack_weight)
        self.apex_margin = check_positive("apex_margin", apex_margin, allow_zero=True)
        self.v_lin = self.v_bounds[1] * check_positive("v_linearise", v_linearise, allow_zero=True)
        if self.v_lin > self.v_bounds[1]:
            raise ParameterError(f"v_linearise must be <= 1, got v_linearise={v_linearise!r}")
        self.max_iter = check_int("max_iter", max_iter, minimum=1)
        om = self.omega_e_max if math.isfinite(self.omega_e_max) else 1e6
        X, U = ca.SX.sym("X", 7), ca.SX.sym("U", 2)
        m = ca.SX.sym("m", 3)  # the held boundary: side, root, turn
        # side, root, other side, other root, has other, arc end side, its root, has arc end
        mm = ca.SX.sym("mm", 8)
        step = pair_step(
            X,
            U,
            dt=self.dt,
            v_e=self.v_e,
            gain=self.gain,
            omega_max=om,
            R=self.R_ev,
            side=m[0],
            root=m[1],
            turn=m[2],
        )
        self.F = ca.Function("F", [X, U, m], [step])
        self.JF = ca.Function("JF", [X, U, m], [ca.jacobian(step, X), ca.jacobian(step, U)])
        path = self._path(X, mm)
        self._rows = path.shape[0]
        self.G = ca.Function("G", [X, mm], [path])
        self.JG = ca.Function("JG", [X, mm], [ca.jacobian(path, X)])

    def _path(self, X, mm):
        """Path constraints g(X) >= 0, each dimensionless (see the class notes)."""
        qe, qp = X[0:2], X[3:5]
        vp_vec = ca.vertcat(X[6] * ca.cos(X[5]), X[6] * ca.sin(X[5]))
        rx, ry = qp[0] - qe[0], qp[1] - qe[1]
        d = ca.sqrt(rx**2 + ry**2)
        half = ca.asin(ca.fmin(self.R_ev / d, 1.0 - 1e-9))

        def cos_to_r(heading):  # cos of the angle between w(heading) and r (Theorem 1)
            wx = self.v_e * ca.cos(heading) - vp_vec[0]
            wy = self.v_e * ca.sin(heading) - vp_vec[1]
            return (rx * wx + ry * wy) / (d * ca.sqrt(wx**2 + wy**2 + 1e-12))

        # φ0 strictly inside the cone by inside_margin (a cosine inequality: no atan2 of a
        # vanishing w)
        m = self.inside_margin
        inside = cos_to_r(self.phi0) - ca.cos(ca.fmax(half - m, 0.0))
        b, disc_b, rho_b = boundary_terms(qe, qp, vp_vec, self.v_e, self.R_ev, mm[0], mm[1])
        # the evader's heading nearer the held boundary than the other end of its arc (a
        # heading that lags into B_ep turns to the arc's nearer end), squared: smooth at zero
        a_end = boundary_terms(qe, qp, vp_vec, self.v_e, self.R_ev, mm[5], mm[6])[0]
        lag_b = _wrap(b - X[2]) ** 2
        arc_near = mm[7] * (_wrap(a_end - X[2]) ** 2 - lag_b)
        ex, apex = self._EXIST, self.apex_margin
        rows = [(d - self.R_sep) / self.R_sep, inside, arc_near, disc_b - ex, rho_b - apex]
        o, disc_o, rho_o = boundary_terms(qe, qp, vp_vec, self.v_e, self.R_ev, mm[2], mm[3])
        if self.boundary == "desired":  # the held boundary stays the gap end closer to φ0
            closer = ca.fabs(_wrap(o - self.phi0)) - ca.fabs(_wrap(b - self.phi0)) - m
            rows += [mm[4] * (disc_o - ex), mm[4] * (rho_o - apex), mm[4] * closer]
        else:  # the held boundary stays the gap end nearer the evader's heading
            rows += [mm[4] * (_wrap(o - X[2]) ** 2 - lag_b)]
        return ca.vertcat(*rows)

    def _cost_terms(self, X, k_phi_ref):
        R = self.R
        c = 0
        for k in range(1, self.N + 1):
            e_phi = X[2, k] - k_phi_ref
            c += R[2, 2] * e_phi**2
            if self.q_T is not None:
                e = X[0:2, k] - ca.DM(self.q_T)
                c += ca.bilin(ca.DM(R[:2, :2]), e, e)
        return c

    def _build(self):
        """Build the problem once; a solve only sets its parameters (§3.3.3.2)."""
        nlp, N, nr = self.method == "nlp", self.N, self._rows
        opti = ca.Opti() if nlp else ca.Opti("conic")
        X, U, S = opti.variable(7, N + 1), opti.variable(2, N), opti.variable(nr, N)
        P = {
            "x0": opti.parameter(7),
            "u_prev": opti.parameter(2),
            "phi_ref": opti.parameter(),
            "m": opti.parameter(3),
            "mm": opti.parameter(8),
        }
        if not nlp:
            P.update(
                A=opti.parameter(7, 7 * N),
                B=opti.parameter(7, 2 * N),
                c=opti.parameter(7, N),
                g0=opti.parameter(nr, N),
                Gx=opti.parameter(nr, 7 * N),
                Xbar=opti.parameter(7, N + 1),
                n1=opti.parameter(2),
            )
        opti.subject_to(X[:, 0] == P["x0"])
        for k in range(N):
            if nlp:
                opti.subject_to(X[:, k + 1] == self.F(X[:, k], U[:, k], P["m"]))
                opti.subject_to(self.G(X[:, k + 1], P["mm"]) + S[:, k] >= 0)
            else:  # (3.28), linearised along the shifted previous solution, step by step
                A, B = P["A"][:, 7 * k : 7 * k + 7], P["B"][:, 2 * k : 2 * k + 2]
                opti.subject_to(X[:, k + 1] == A @ X[:, k] + B @ U[:, k] + P["c"][:, k])
                Gx = P["Gx"][:, 7 * k : 7 * k + 7]
                g = P["g0"][:, k] + Gx @ (X[:, k + 1] - P["Xbar"][:, k + 1])
                opti.subject_to(g + S[:, k] >= 0)
        # the first step's separation, hard: exact for the evader the MPC models, whose next
        # position does not depend on the pursuer's input
        rel1 = X[3:5, 1] - X[0:2, 1]
        if nlp:
            opti.subject_to(ca.sumsqr(rel1) >= self.R_hard**2)
        else:  # the half-plane beyond the disc, facing the linearisation's predicted pursuer
            opti.subject_to(ca.dot(P["n1"], rel1) >= self.R_hard)
        opti.subject_to(ca.vec(S) >= 0)
        self._bounds(opti, U)
        opti.minimize(
            self._cost_terms(X, P["phi_ref"])
            + self._du_cost(U, P["u_prev"])
            + self.slack_weight * ca.sum1(ca.vec(S))
        )
        if nlp:
            p_opts, s_opts = _ipopt_opts(self.max_iter)
            opti.solver("ipopt", p_opts, s_opts)
        elif self.qp_solver == "qpoases":
            opti.solver(
                "qpoases",
                {"print_time": False, "error_on_fail": False, "printLevel": "none"},
            )
        else:
            opti.solver(
                "osqp",
                {"print_time": False, "error_on_fail": False},
                {
                    "verbose": False,
                    "eps_abs": 1e-5,
                    "eps_rel": 1e-5,
                    "polish": True,
                    "max_iter": 20000,
                },
            )
        self._problem = (opti, X, U, P)

    def _mode_values(self, mode):
        """The parameters ``m`` (3,) and ``mm`` (8,) of a mode (None: the configured side)."""
        if mode is None:
            s = self.side
            m, other, arc, has, has_arc = [s, 1.0, 0.0], (-s, 1), (-s, 1), 1.0, 1.0
        else:
            m = [mode.side, mode.root, mode.turn]
            other = mode.other if mode.other is not None else (mode.side, mode.root)
            arc = mode.arc_other if mode.arc_other is not None else (mode.side, mode.root)
            has, has_arc = float(mode.other is not None), float(mode.arc_other is not None)
        if self.boundary == "current" and tuple(other) == tuple(arc):
            has = 0.0  # one arc: the gap's other end is the arc's (no row twice: qpOASES)
        return m, [m[0], m[1], *other, has, *arc, has_arc]

    def _linearise(self, x0, Ubar, m, mm):
        """The LTV model along the inputs ``Ubar`` (2, N) from ``x0``, with the pursuer's
        speed bounded below by ``v_linearise``; None if not finite."""
        N = self.N
        Ubar = np.array(Ubar, dtype=np.float64)
        Ubar[0] = np.clip(Ubar[0], max(self.v_lin, self.v_bounds[0]), self.v_bounds[1])
        Xbar = np.empty((7, N + 1))
        Xbar[:, 0] = x0
        A, B, c = np.empty((7, 7 * N)), np.empty((7, 2 * N)), np.empty((7, N))
        g0, Gx = np.empty((self._rows, N)), np.empty((self._rows, 7 * N))
        for k in range(N):
            xk, uk = Xbar[:, k], Ubar[:, k]
            Ak, Bk = (np.asarray(v) for v in self.JF(xk, uk, m))
            Xbar[:, k + 1] = np.asarray(self.F(xk, uk, m)).ravel()
            A[:, 7 * k : 7 * k + 7], B[:, 2 * k : 2 * k + 2] = Ak, Bk
            c[:, k] = Xbar[:, k + 1] - Ak @ xk - Bk @ uk
            g0[:, k] = np.asarray(self.G(Xbar[:, k + 1], mm)).ravel()
            Gx[:, 7 * k : 7 * k + 7] = np.asarray(self.JG(Xbar[:, k + 1], mm))
        rel = Xbar[3:5, 1] - Xbar[0:2, 1]
        n1 = rel / max(float(np.hypot(*rel)), 1e-12)
        lin = {"A": A, "B": B, "c": c, "g0": g0, "Gx": Gx, "Xbar": Xbar, "n1": n1}
        return lin if all(np.all(np.isfinite(v)) for v in lin.values()) else None

    def solve(self, state, u_prev, mode=None) -> MPCStep:
        """Solve from ``state`` (7,): evader pose, pursuer pose, held speed; ``u_prev`` (2,).

        ``mode`` (:class:`~distswarm.pursuit.modes.EvaderMode`, optional) is the evader's
        mode read from the same state and held over the horizon; None holds the
        configured ``side`` on the root +1 (the single-boundary model of a slower
        pursuer).

        Parameters
        ----------
        state : array_like (7,)
            ``(x_e, y_e, φ_e, x_p, y_p, φ_p, v_held)``: the evader's pose, the pursuer's
            pose and the pursuer speed held from the last period.
        u_prev : array_like (2,)
            The pursuer's previous input ``(v_p, ω_p)`` (the ``Δu`` cost starts from it).
        mode : EvaderMode, optional
            The evader's mode read from ``state`` (default None: the configured side).

        Returns
        -------
        MPCStep
            The input to apply and the solver's report; a failed solve has
            ``success=False`` and still an input within the bounds.
        """
        x0 = np.asarray(state, dtype=np.float64).reshape(7)
        u_prev = np.asarray(u_prev, dtype=np.float64).reshape(2)
        t0 = time.perf_counter()
        if getattr(self, "_problem", None) is None:
            self._build()
        opti, X, U, P = self._problem
        m, mm = self._mode_values(mode)
        opti.set_value(P["x0"], x0)
        opti.set_value(P["u_prev"], u_prev)
        opti.set_value(P["m"], m)
        opti.set_value(P["mm"], mm)
        opti.set_value(
            P["phi_ref"], x0[2] + math.remainder(self.phi_T - x0[2], 2 * math.pi)
        )  # φ_T near φ_e
        if self.method == "nlp":
            return self._solve_from(opti, U, X, x0, u_prev, t0)
        # LTV: linearise along the shifted previous solution (or u_prev held), solve the QP
        Ubar = (
            self._warm[0] if self._warm is not None else np.tile(u_prev.reshape(2, 1), (1, self.N))
        )
        lin = self._linearise(x0, Ubar, m, mm)
        if lin is None:
            # e.g. the pair exactly aligned: no QP to solve; a failed step
            self._warm = None
            return MPCStep(
                self._clip(u_prev),
                False,
                "non-finite linearisation",
                0,
                time.perf_counter() - t0,
                math.nan,
                np.full((self.N + 1, 7), np.nan),
            )
        for k, v in lin.items():
            opti.set_value(P[k], v)
        return self._solve_from(opti, U, X, x0, u_prev, t0)


class ApproachMPC(_Base):
    """The approaching manoeuvre (thesis §3.3.3.1, eqs. 3.24-3.26).

    Drives the pursuer's pose in the evader's frame, ``Z = (x', y', φ')``, to
    ``target`` (a pose of the guard set C, in that frame), with cost
    ``y_aᵀ R y_a + Δuᵀ Q Δu`` (3.25) and input bounds (3.26). The evader's
    turn rate is measured and held over the horizon. See
    :mod:`distswarm.pursuit.model` for the frame.

    Parameters
    ----------
    target : array_like (3,)
        The target relative pose ``(x', y', φ')``, a pose of C in the evader's frame
        (e.g. :func:`~distswarm.pursuit.guard.approach_target`).
    v_e : float
        The evader's speed, > 0.
    horizon : int
        The prediction horizon N, >= 1 (default 20).
    dt : float
        The control period, > 0 (default 0.1).
    v_bounds : tuple of float
        The pursuer's speed bounds ``(v_min, v_max)``, ``0 <= v_min <= v_max < inf``.
    omega_max : float
        The pursuer's turn-rate bound: ``|ω_p| <= omega_max``, > 0.
    R : array_like (3, 3) or (3,)
        Cost weight (3.25) on the error ``y_a`` of the relative pose: a symmetric
        positive semi-definite matrix or its diagonal.
    Q : array_like (2, 2) or (2,)
        Cost weight (3.25) on the input change ``Δu``: a symmetric positive
        semi-definite matrix or its diagonal.
    max_iter : int
        IPOPT's iteration limit, >= 1.
    """

    def __init__(
        self,
        *,
        target,
        v_e: float,
        horizon: int = 20,
        dt: float = 0.1,
        v_bounds=(0.0, 1.0),
        omega_max: float = 2.0,
        R=(1.0, 1.0, 1.0),
        Q=(0.1, 0.1),
        max_iter: int = 100,
    ):
        super().__init__(horizon, dt, v_bounds, omega_max, R, Q)
        self.target = np.asarray(target, dtype=np.float64).reshape(3)
        self.v_e = check_positive("v_e", v_e)
        self.max_iter = check_int("max_iter", max_iter, minimum=1)

    def _build(self):
        opti = ca.Opti()
        Z, U = opti.variable(3, self.N + 1), opti.variable(2, self.N)
        P = {
            "z0": opti.parameter(3),
            "u_prev": opti.parameter(2),
            "omega_e": opti.parameter(),
            "ref": opti.parameter(3),
        }
        opti.subject_to(Z[:, 0] == P["z0"])
        Rm = ca.DM(self.R)
        c = 0
        for k in range(self.N):
            opti.subject_to(
                Z[:, k + 1]
                == approach_step(Z[:, k], U[:, k], dt=self.dt, v_e=self.v_e, omega_e=P["omega_e"])
            )
            ya = P["ref"] - Z[:, k + 1]
            c += ca.bilin(Rm, ya, ya)
        self._bounds(opti, U)
        opti.minimize(c + self._du_cost(U, P["u_prev"]))
        p_opts, s_opts = _ipopt_opts(self.max_iter)
        opti.solver("ipopt", p_opts, s_opts)
        self._problem = (opti, Z, U, P)

    def solve(self, rel_state, u_prev, omega_e: float = 0.0) -> MPCStep:
        """Solve from the pursuer's pose in the evader's frame; omega_e: the evader's turn.

        Parameters
        ----------
        rel_state : array_like (3,)
            The pursuer's pose ``(x', y', φ')`` in the evader's frame.
        u_prev : array_like (2,)
            The pursuer's previous input ``(v_p, ω_p)`` (the ``Δu`` cost starts from it).
        omega_e : float
            The evader's measured turn rate ω_e, held over the horizon (default 0).

        Returns
        -------
        MPCStep
            The input to apply and the solver's report.
        """
        z0 = np.asarray(rel_state, dtype=np.float64).reshape(3)
        u_prev = np.asarray(u_prev, dtype=np.float64).reshape(2)
        t0 = time.perf_counter()
        if getattr(self, "_problem", None) is None:
            self._build()
        opti, Z, U, P = self._problem
        ref = self.target.copy()
        ref[2] = z0[2] + math.remainder(ref[2] - z0[2], 2 * math.pi)
        opti.set_value(P["z0"], z0)
        opti.set_value(P["u_prev"], u_prev)
        opti.set_value(P["omega_e"], float(omega_e))
        opti.set_value(P["ref"], ref)
        return self._solve_from(opti, U, Z, z0, u_prev, t0)
