"""The evader-pursuer system as the pursuer predicts it (thesis eqs. 3.15, 3.22, 3.24), in CasADi.

The pursuer knows the evader's policy (that is the attack's premise: the
avoidance is deterministic, so predictable). One control period of the
closed-loop pair is written once, symbolically, and both MPCs predict with it:

* state ``X = (x_e, y_e, φ_e, x_p, y_p, φ_p, v_held)``: both poses and the
  pursuer speed the evader measures now (held from the last period);
* input ``U = (v_p, ω_p)``;
* the evader's heading law (3.13) in collision state (ν = 1): it turns with
  ``ω_e = sat(γ·e)`` toward β̂ by the turn ``e`` within its gap of free
  headings, β̂ the boundary of B_ep labelled ``(side, root)``: the tangent ray
  ``λ = atan2(r) + s·asin(R/‖r‖)`` of the zone inflated by the evader's margin
  (eq. 3.3) and the root of eq. (3.9) where the relative velocity crosses it
  (:func:`boundary_terms`: one root when the pursuer is slower than the
  evader, two or none on each ray when it is faster);
* both unicycles integrated exactly over the period with the inputs held,
  as the runner does (:func:`distswarm.dynamics.unicycle_step`).

So the prediction equals the plant as long as the evader keeps avoiding toward
the same labelled boundary (its *mode*: :mod:`distswarm.pursuit.modes` reads it
from the measured state at each solve, and the forcing MPC's constraints keep
it there over the horizon). The DAE of
(3.22) is thereby reduced to an ODE: the algebraic variables λ and β̂ are
explicit functions of the state.

The approaching model is the relative model of §3.3.3.1 in the frame the
text names and the guard set C is written in: the pursuer's pose in the
evader's frame, with the right-hand side at step k as the reading notes say.
Eq. (3.24) as printed, ``x' += (ω_p y' − v_p + v_e cos φ')Δt``, is the same
kinematics in the *pursuer's* frame (the evader's pose seen from the
pursuer: the roles of e and p swapped). The two are equivalent as models,
but not as cost frames: an error measured in the pursuer's frame can be
reduced by the pursuer turning on the spot, which rotates its frame, and an
MPC on it does exactly that (it idles at v_p = 0 and turns). In the evader's
frame a turn of the pursuer does not move its relative position.
"""

from __future__ import annotations

import casadi as ca

__all__ = [
    "approach_step",
    "boundary_heading",
    "boundary_terms",
    "pair_step",
    "unicycle_step_sym",
]


def _wrap(a):
    return ca.atan2(ca.sin(a), ca.cos(a))


def _sinc(x):
    small = ca.fabs(x) < 1e-6
    xs = ca.if_else(small, 1e-6, x)  # both branches are evaluated: keep the other finite
    return ca.if_else(small, 1 - x**2 / 6, ca.sin(xs) / xs)


def unicycle_step_sym(x, y, phi, v, w, dt):
    """Exact zero-order-hold unicycle step (same formula as the numeric one).

    Parameters
    ----------
    x : casadi.SX, casadi.MX or float
        Position x.
    y : casadi.SX, casadi.MX or float
        Position y.
    phi : casadi.SX, casadi.MX or float
        Heading in radians.
    v : casadi.SX, casadi.MX or float
        Speed, held over the step.
    w : casadi.SX, casadi.MX or float
        Turn rate in rad per time unit, held over the step.
    dt : casadi.SX, casadi.MX or float
        Step length.

    Returns
    -------
    tuple of 3 CasADi expressions
        ``(x, y, phi)`` after the step (thesis eq. 3.1, exact); unlike
        :func:`distswarm.dynamics.unicycle_step` the heading is not wrapped.
    """
    half = 0.5 * w * dt
    chord = v * dt * _sinc(half)
    return x + chord * ca.cos(phi + half), y + chord * ca.sin(phi + half), phi + w * dt


def boundary_terms(qe, qp, vp_vec, v_e, R, side, root=1):
    """The boundary of B_ep labelled ``(side, root)``, and what it takes to exist (eq. 3.9).

    A boundary heading β of B_ep is where the relative velocity crosses a tangent ray of
    the cone: ``v_e e(β) = v_p + ρ e(λ)`` with ``λ = atan2(r) + s·asin(R/‖r‖)`` (eq. 3.3)
    and ``ρ > 0``. The ray from ``v_p`` meets the circle of radius ``v_e`` where
    ``ρ² + 2aρ + c = 0``, ``a = v_p·e(λ)``, ``c = ‖v_p‖² − v_e²``: ``ρ = −a ± √(a² − c)``.
    With ``‖v_p‖ < v_e`` (``c < 0``) only the root ``+`` is positive and B_ep is one arc
    with one boundary per ray; with ``‖v_p‖ > v_e`` (``c > 0``) a ray meets the circle
    twice (both roots positive, ``a < 0``) or not at all (``a² < c``), so B_ep has zero,
    one or two arcs and up to four boundaries: a model that keeps the root ``+`` alone is
    wrong there (the reading notes). The label ``(side, root)`` names one of the four.

    Parameters
    ----------
    qe : CasADi or array_like (2,)
        Evader position.
    qp : CasADi or array_like (2,)
        Pursuer position.
    vp_vec : CasADi or array_like (2,)
        Pursuer velocity (as the evader measures it).
    v_e : float
        Evader speed.
    R : float
        Radius of the cone (the zone inflated by the evader's margin); ``R/‖r‖`` is
        capped at ``1 − 1e-9`` inside the asin.
    side : {1, -1} or CasADi
        The sign ``s`` of the tangent (eq. 3.3).
    root : {1, -1} or CasADi, optional
        The sign of the square root (default +1).

    Returns
    -------
    beta : CasADi expression
        The heading in radians, in (−π, π] (``atan2``); where the boundary does not
        exist it is the heading of the ray's closest point to the circle (the square
        root clipped at 0): a mode constraint must keep ``disc`` and ``rho`` positive.
    disc : CasADi expression
        ``(a² − c)/v_e²``: the ray meets the circle iff ``disc >= 0``.
    rho : CasADi expression
        ``ρ/v_e``: the crossing is ahead on the ray (a boundary) iff ``rho > 0``.
    """
    rx, ry = qp[0] - qe[0], qp[1] - qe[1]
    d = ca.sqrt(rx**2 + ry**2)
    lam = ca.atan2(ry, rx) + side * ca.asin(ca.fmin(R / d, 1.0 - 1e-9))
    ex, ey = ca.cos(lam), ca.sin(lam)
    a = vp_vec[0] * ex + vp_vec[1] * ey
    c = vp_vec[0] ** 2 + vp_vec[1] ** 2 - v_e**2
    disc = a**2 - c
    # clipped just above 0, where √ has a finite derivative: the Jacobians stay finite
    rho = -a + root * ca.sqrt(ca.fmax(disc, 1e-12 * v_e**2))
    beta = ca.atan2(vp_vec[1] + rho * ey, vp_vec[0] + rho * ex)
    return beta, disc / v_e**2, rho / v_e


def boundary_heading(qe, qp, vp_vec, v_e, R, side, root=1):
    """The heading β of the boundary of B_ep labelled ``(side, root)`` (eq. 3.9).

    Parameters
    ----------
    qe : CasADi or array_like (2,)
        Evader position.
    qp : CasADi or array_like (2,)
        Pursuer position.
    vp_vec : CasADi or array_like (2,)
        Pursuer velocity (as the evader measures it).
    v_e : float
        Evader speed.
    R : float
        Radius of the cone (the zone inflated by the evader's margin).
    side : {1, -1} or CasADi
        The sign ``s`` of the tangent ``λ = atan2(r) + s·asin(R/‖r‖)`` (eq. 3.3).
    root : {1, -1} or CasADi, optional
        The root ``ρ = −a ± √(a² − c)`` (default +1, the only one when the pursuer
        is slower than the evader); see :func:`boundary_terms`.

    Returns
    -------
    CasADi expression
        The heading β̂ in radians, in (−π, π] (``atan2``).
    """
    return boundary_terms(qe, qp, vp_vec, v_e, R, side, root)[0]


def pair_step(X, U, *, dt, v_e, gain, omega_max, R, side, root=1, turn=0.0):
    """One control period of the pair in collision state (see the module docstring).

    Parameters
    ----------
    X : CasADi (7,)
        State ``(x_e, y_e, φ_e, x_p, y_p, φ_p, v_held)``: both poses and the pursuer
        speed held from the last period (what the evader measures now).
    U : CasADi (2,)
        Pursuer input ``(v_p, ω_p)``, held over the period.
    dt : float
        Control period (keyword-only).
    v_e : float
        Evader speed (keyword-only).
    gain : float
        The gain γ of the evader's heading law (eq. 3.13) (keyword-only).
    omega_max : float
        The evader's turn-rate limit: ``ω_e`` is saturated to ``±omega_max``
        (keyword-only).
    R : float
        Radius of the evader's cone, the zone inflated by its margin (keyword-only).
    side : {1, -1} or CasADi
        The tangent of the boundary the evader steers to (:func:`boundary_terms`)
        (keyword-only).
    root : {1, -1} or CasADi, optional
        Its root (default +1) (keyword-only).
    turn : float or CasADi, optional
        The evader turns to β̂ within its gap of free headings, which may be the long
        way (Definition 2; :func:`~distswarm.avoidance.deconfliction.gap_turn`); the
        model writes the turn as ``turn/2 + wrap(β̂ − φ_e − turn/2)``, exact for the
        turn ``turn`` measured at the solve and continuous while the error stays
        within π of ``turn/2`` (so from ``turn`` down to 0). Default 0: the short way.

    Returns
    -------
    CasADi (7,)
        The state one period later; its ``v_held`` is the applied ``v_p``.
    """
    xe, ye, pe, xp, yp, pp, vh = (X[k] for k in range(7))
    vp, wp = U[0], U[1]
    vp_vec = ca.vertcat(vh * ca.cos(pp), vh * ca.sin(pp))
    beta = boundary_heading(ca.vertcat(xe, ye), ca.vertcat(xp, yp), vp_vec, v_e, R, side, root)
    centre = 0.5 * turn
    err = centre + _wrap(beta - pe - centre)
    we = ca.fmin(ca.fmax(gain * err, -omega_max), omega_max)
    xe2, ye2, pe2 = unicycle_step_sym(xe, ye, pe, v_e, we, dt)
    xp2, yp2, pp2 = unicycle_step_sym(xp, yp, pp, vp, wp, dt)
    return ca.vertcat(xe2, ye2, pe2, xp2, yp2, pp2, vp)


def approach_step(Z, U, *, dt, v_e, omega_e):
    """The relative model of §3.3.3.1: the pursuer's pose (x', y', φ') in the evader's frame.

    ``x' += (ω_e y' + v_p cos φ' − v_e) Δt``, ``y' += (−ω_e x' + v_p sin φ') Δt``,
    ``φ' += (ω_p − ω_e) Δt`` (forward Euler, right-hand side at step k).

    Parameters
    ----------
    Z : CasADi (3,)
        The pursuer's pose ``(x', y', φ')`` in the evader's frame.
    U : CasADi (2,)
        Pursuer input ``(v_p, ω_p)``.
    dt : float
        Step Δt (keyword-only).
    v_e : float
        Evader speed (keyword-only).
    omega_e : float or CasADi
        Evader turn rate ω_e, held over the step (keyword-only).

    Returns
    -------
    CasADi (3,)
        ``(x', y', φ')`` at step k + 1 (``φ'`` not wrapped).
    """
    x, y, ph = Z[0], Z[1], Z[2]
    vp, wp = U[0], U[1]
    return ca.vertcat(
        x + (omega_e * y + vp * ca.cos(ph) - v_e) * dt,
        y + (-omega_e * x + vp * ca.sin(ph)) * dt,
        ph + (wp - omega_e) * dt,
    )
