"""Ch. 3: unicycle runner, evader safety filter, guard set, MPC pursuer, navigation function."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from distswarm import ParameterError
from distswarm.avoidance import collision_headings, turn_crosses
from distswarm.avoidance.encounters import random_encounter
from distswarm.avoidance.evader import (
    AvoidingUnicycle,
    CollisionAvoidance,
    ConstantVelocity,
    Navigator,
)
from distswarm.avoidance.navigation import herding_point, navigation_velocity
from distswarm.dynamics import UnicycleLimits, unicycle_step
from distswarm.geometry import arc_contains, wrap_angle
from distswarm.params import EncounterParams, HijackParams
from distswarm.pursuit import (
    ApproachMPC,
    ForcingMPC,
    check_weight,
    guard_bearing,
    guard_pose,
    guard_residual,
    guard_set,
    heading_gap,
    to_global,
    to_relative,
)
from distswarm.pursuit.model import approach_step, boundary_heading, pair_step
from distswarm.sim import EventKind
from distswarm.sim.encounters import encounter_metrics, run_encounter
from distswarm.sim.hijack import hijack_metrics, run_hijack
from distswarm.sim.navigation import run_navigation
from distswarm.sim.unicycle import load_unicycle, simulate_unicycles


# -- dynamics -------------------------------------------------------------------------------
def test_unicycle_step_is_exact_against_an_ode_solver():
    rng = np.random.default_rng(1)
    p = rng.uniform(-3, 3, (20, 3))
    v = rng.uniform(0, 2, 20)
    w = rng.uniform(-3, 3, 20)
    w[:3] = 0.0  # straight lines too
    dt = 0.7
    got = unicycle_step(p, v, w, dt)
    for i in range(20):
        sol = solve_ivp(
            lambda t, s, i=i: [v[i] * math.cos(s[2]), v[i] * math.sin(s[2]), w[i]],
            (0, dt),
            p[i],
            rtol=1e-12,
            atol=1e-12,
        )
        ref = sol.y[:, -1]
        np.testing.assert_allclose(got[i, :2], ref[:2], atol=1e-9)
        assert abs(wrap_angle(got[i, 2] - ref[2])) < 1e-9


def test_limits_clip_and_validate():
    lim = UnicycleLimits(0.2, 1.0, 0.5)
    v, w = lim.clip(np.array([0.0, 2.0]), np.array([-1.0, 0.1]))
    assert v.tolist() == [0.2, 1.0] and w.tolist() == [-0.5, 0.1]
    with pytest.raises(ParameterError, match="v_max"):
        UnicycleLimits(1.0, 0.5)
    with pytest.raises(ParameterError, match="omega_max"):
        UnicycleLimits(0.0, 1.0, 0.0)


# -- guard set ------------------------------------------------------------------------------
@pytest.mark.parametrize("side", [1, -1])
def test_guard_pose_puts_the_evader_heading_on_the_boundary_of_B_ep(side):
    rng = np.random.default_rng(2)
    for _ in range(200):
        d = rng.uniform(1.2, 8.0)
        psi = rng.uniform(-math.pi, math.pi)
        vp = rng.uniform(0.05, 0.95)
        rel = guard_pose(d, psi, 1.0, vp, 1.0, side=side)
        assert abs(guard_residual(rel, 1.0, vp, 1.0, side=side)) < 1e-12
        # in the evader's frame its heading is 0; B_ep, computed independently, has 0 as an end
        vel = vp * np.array([math.cos(rel[2]), math.sin(rel[2])])
        arcs = collision_headings([0.0, 0.0], 1.0, rel[:2], vel, 1.0)
        ends = [a for arc in arcs for a in arc]
        w = np.array([1.0 - vp * math.cos(psi), -vp * math.sin(psi)])
        if w @ rel[:2] > 0:  # closing: the tangent is ahead, so the boundary is real
            assert min(abs(wrap_angle(e)) for e in ends) < 1e-9
            # side +1 (λ_f): the heading is the counter-clockwise end, the arc lies clockwise of it
            assert arc_contains(arcs, -side * 1e-6) and not arc_contains(arcs, side * 1e-6)


def test_guard_equal_speeds_is_eq_3_19():
    for psi in np.linspace(-3.0, 3.0, 13):
        if abs(psi) < 1e-3:
            continue
        rel = guard_pose(3.0, psi, 1.0, 1.0, 1.0, side=1)
        lam = math.atan2(rel[1], rel[0]) + math.asin(1.0 / 3.0)  # (3.16)
        assert math.tan(lam) == pytest.approx(
            math.sin(psi) / (math.cos(psi) - 1.0), rel=1e-9, abs=1e-9
        )


def test_guard_set_and_frames():
    pts = guard_set(np.linspace(1.5, 5, 6), np.linspace(-3, 3, 7), 1.0, 0.7, 1.0)
    assert pts.shape[1] == 3 and len(pts) > 0
    assert np.all(np.abs(guard_residual(pts, 1.0, 0.7, 1.0)) < 1e-12)
    e = np.array([1.0, -2.0, 0.8])
    rel = np.array([2.0, 0.5, -1.0])
    np.testing.assert_allclose(to_relative(e, to_global(e, rel)), rel, atol=1e-14)
    with pytest.raises(ParameterError, match="distance"):
        guard_bearing(0.5, 0.0, 1.0, 0.5, 1.0)
    with pytest.raises(ParameterError, match="side"):
        guard_pose(3.0, 0.0, 1.0, 0.5, 1.0, side=0)


# -- prediction model -----------------------------------------------------------------------
def test_boundary_heading_matches_the_exact_collision_arc():
    rng = np.random.default_rng(3)
    for _ in range(300):
        r = rng.uniform(-6, 6, 2)
        if np.hypot(*r) < 1.3:
            continue
        vp = rng.uniform(-0.7, 0.7, 2)
        arcs = collision_headings([0.0, 0.0], 1.0, r, vp, 1.0)
        assert len(arcs) == 1  # v_p < v_e: one arc
        lo, hi = arcs[0]
        b_plus = float(boundary_heading([0.0, 0.0], r, vp, 1.0, 1.0, 1))
        b_minus = float(boundary_heading([0.0, 0.0], r, vp, 1.0, 1.0, -1))
        assert abs(wrap_angle(b_plus - hi)) < 1e-9 and abs(wrap_angle(b_minus - lo)) < 1e-9


class _Fixed:
    """A controller holding given inputs."""

    def __init__(self, u):
        self.u, self.info, self.events, self.done, self.limits = u, {}, [], True, None

    def control(self, *args):
        return float(self.u[0]), float(self.u[1])


def test_pair_step_predicts_the_plant_one_period():
    """The MPC's model equals the runner with the real evader while it avoids on side +1."""
    av = CollisionAvoidance(R_pz=1.0, margin=0.05)
    R_ev = 1.05
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(200):
        rel = guard_pose(rng.uniform(1.6, 4), rng.uniform(-3, 3), 1.0, 0.6, R_ev)
        e0 = np.array([0.0, 0.0, 0.7])
        p0 = to_global(e0, rel)
        p0[:2] += rng.normal(0, 0.05, 2)
        u = np.array([rng.uniform(0.2, 0.9), rng.uniform(-1, 1)])
        ev = AvoidingUnicycle(1.0, Navigator(heading=0.7), av, gain=2.0, omega_max=1.0)
        held = 0.6
        vel = np.array(
            [[math.cos(0.7), math.sin(0.7)], held * np.array([math.cos(p0[2]), math.sin(p0[2])])]
        )
        ev.control(0, 0.0, np.array([e0, p0]), vel, 0.1, rng)
        if ev.info["nu"] != 1.0 or ev.info["blocked"]:
            continue
        b_plus = float(boundary_heading(e0[:2], p0[:2], vel[1], 1.0, R_ev, 1))
        if abs(wrap_angle(ev.info["target"] - b_plus)) > 1e-9:
            continue  # the evader chose the other side this time
        ev2 = AvoidingUnicycle(1.0, Navigator(heading=0.7), av, gain=2.0, omega_max=1.0)

        res = simulate_unicycles(
            np.array([e0, p0]), [ev2, _Fixed(u)], dt=0.1, t_final=0.1, speeds0=[1.0, held]
        )
        pred = np.asarray(
            pair_step(
                np.concatenate([e0, p0, [held]]),
                u,
                dt=0.1,
                v_e=1.0,
                gain=2.0,
                omega_max=1.0,
                R=R_ev,
                side=1,
            )
        ).ravel()
        np.testing.assert_allclose(pred[:2], res.poses[1, 0, :2], atol=1e-12)
        assert abs(wrap_angle(pred[2] - res.poses[1, 0, 2])) < 1e-12
        np.testing.assert_allclose(pred[3:5], res.poses[1, 1, :2], atol=1e-12)
        checked += 1
    assert checked > 30


def test_approach_model_is_the_relative_kinematics():
    """Eq. (3.24)'s Euler step in the evader's frame agrees with the exact motion to O(dt²)."""
    e = np.array([0.3, -0.2, 0.4])
    p = np.array([2.0, 1.0, 2.0])
    vp, wp, we = 0.8, 0.5, -0.3
    for dt, tol in ((0.01, 2e-4), (0.001, 2e-6)):
        z = np.asarray(
            approach_step(to_relative(e, p), [vp, wp], dt=dt, v_e=1.0, omega_e=we)
        ).ravel()
        e1 = unicycle_step(e[None], 1.0, we, dt)[0]
        p1 = unicycle_step(p[None], vp, wp, dt)[0]
        exact = to_relative(e1, p1)
        assert np.max(np.abs(z - exact)) < tol


# -- MPC ------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("method", ["ltv", "nlp"])
def test_forcing_holds_the_target_heading(method):
    res = run_hijack(HijackParams(method=method, t_final=12.0))
    m = hijack_metrics(res, tolerance=0.02, hold=6.0)
    assert m["captured"], m
    assert m["separation_kept"] and m["min_distance"] > 1.0
    assert m["max_heading_error_hold"] < 1e-3


FORCING_KW = dict(
    target_heading=1.25,
    desired_heading=0.7,
    v_e=1.0,
    gain=2.0,
    omega_e_max=1.0,
    R_evader=1.05,
    R_pz=1.0,
)


def test_ltv_qp_solvers_agree():
    """qpOASES (active set) and OSQP (ADMM) on the same linearised QP: the same optimum."""
    kw = dict(FORCING_KW, method="ltv", horizon=10)
    x0 = np.concatenate(
        [[0, 0, 0.7], to_global([0, 0, 0.7], guard_pose(3.0, 2.6, 1.0, 0.8, 1.05)), [0.8]]
    )
    a = ForcingMPC(qp_solver="qpoases", **kw).solve(x0, [0.8, 0.0])
    b = ForcingMPC(qp_solver="osqp", **kw).solve(x0, [0.8, 0.0])
    assert a.success and b.success, (a.status, b.status)
    assert a.iterations > 0
    assert abs(a.cost - b.cost) <= 1e-4 * max(1.0, abs(a.cost))
    np.testing.assert_allclose(a.u, b.u, atol=1e-3)
    with pytest.raises(ParameterError, match="qp_solver"):
        ForcingMPC(qp_solver="gurobi", **kw)


@pytest.mark.slow
def test_approach_reaches_the_guard_and_switches():
    res = run_hijack(
        HijackParams(
            approach=True,
            start="pose",
            start_x=6.0,
            start_y=-3.0,
            start_heading=0.0,
            v_p=0.5,
            t_final=4.0,
            method="ltv",
        )
    )
    sw = res.events_of(EventKind.MODE_SWITCH)
    assert len(sw) == 1
    gap = res.info["gap"][:, 1]
    k = int(np.argmax(res.info["mode"][:, 1] == 1))
    assert gap[0] > 0 and gap[k] < 0 and abs(gap[k]) < 0.1
    assert res.info["nu"][k, 0] == 1.0 or res.info["nu"][k + 1, 0] == 1.0


def test_a_failed_solve_is_an_event_not_a_zero_input():
    forcing = ForcingMPC(**FORCING_KW, method="nlp", max_iter=1, v_bounds=(0.1, 1.0))
    x0 = np.concatenate(
        [[0, 0, 0.7], to_global([0, 0, 0.7], guard_pose(3.0, 2.6, 1.0, 0.8, 1.05)), [0.8]]
    )
    step = forcing.solve(x0, [0.8, 0.0])
    assert not step.success and step.status
    assert 0.1 <= step.u[0] <= 1.0 and abs(step.u[1]) <= 2.0 and np.all(np.isfinite(step.u))


def test_mpc_bad_input():
    with pytest.raises(ParameterError, match="positive semi-definite"):
        check_weight("R", [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]], 3)
    with pytest.raises(ParameterError, match="symmetric"):
        check_weight("Q", [[1.0, 0.5], [0.0, 1.0]], 2)
    with pytest.raises(ParameterError, match="horizon"):
        ApproachMPC(target=[1, 0, 0], v_e=1.0, horizon=0)
    with pytest.raises(ParameterError, match="v_e"):
        ApproachMPC(target=[1, 0, 0], v_e=0.0)
    with pytest.raises(ParameterError, match="gain"):
        ForcingMPC(
            target_heading=1.0,
            desired_heading=0.5,
            v_e=1.0,
            gain=20.0,
            omega_e_max=1.0,
            R_evader=1.0,
            R_pz=1.0,
            dt=0.1,
        )
    with pytest.raises(ParameterError, match=r"unknown pursuit parameter.*horizn.*valid: R_pz"):
        HijackParams.from_dict({"horizn": 3})
    with pytest.raises(TypeError, match="horizn"):
        HijackParams(horizn=3)
    with pytest.raises(ParameterError, match=r"params must be a distswarm\.params\.HijackParams"):
        run_hijack({"horizon": 3})


# -- the evader as a safety filter ----------------------------------------------------------
def _encounter(rng, policy="deterministic"):
    return random_encounter(rng=rng, intruders=int(rng.integers(1, 4)), policy=policy)


@pytest.mark.slow
def test_evader_never_crosses_B_ep_nor_loses_separation_in_1000_encounters():
    """1,000 random encounters with 1-3 straight-line intruders, each on a collision course."""
    rng = np.random.default_rng(5)
    worst, crossings, checked = np.inf, 0, 0
    for _ in range(1000):
        p0, ctrls, sp = _encounter(rng)
        res = simulate_unicycles(
            p0, ctrls, dt=0.1, t_final=24.0, R_pz=1.0, speeds0=sp, rng=rng, stop_when_done=False
        )
        P = res.poses
        worst = min(
            worst, float(np.hypot(P[:, 1:, 0] - P[:, :1, 0], P[:, 1:, 1] - P[:, :1, 1]).min())
        )
        turned = np.nonzero(np.abs(wrap_angle(np.diff(P[:, 0, 2]))) > 0)[0]
        for k in turned:
            vel = res.speed[k, 1:, None] * np.stack([np.cos(P[k, 1:, 2]), np.sin(P[k, 1:, 2])], -1)
            arcs = collision_headings(P[k, 0, :2], 1.0, P[k, 1:, :2], vel, 1.0)
            a, b = P[k, 0, 2], P[k + 1, 0, 2]
            if arc_contains(arcs, a):
                continue  # on a collision course already (the intruder appeared so): escaping
            checked += 1
            crossings += turn_crosses(arcs, a, b, 1 if wrap_angle(b - a) > 0 else -1)
        # separation: no intruder ever came within R_pz of the evader (sampled inside each period)
        assert not any(e.kind is EventKind.COLLISION and 0 in (e.i, e.j) for e in res.events)
    assert worst >= 1.0, worst
    assert crossings == 0 and checked > 10_000


@pytest.mark.slow
def test_stochastic_policies_draw_both_sides_and_keep_separation():
    rng = np.random.default_rng(6)
    sides, worst = set(), np.inf
    for _ in range(60):
        p0, ctrls, sp = _encounter(rng, policy="random")
        res = simulate_unicycles(
            p0, ctrls, dt=0.1, t_final=24.0, R_pz=1.0, speeds0=sp, rng=rng, stop_when_done=False
        )
        P = res.poses
        worst = min(
            worst, float(np.hypot(P[:, 1:, 0] - P[:, :1, 0], P[:, 1:, 1] - P[:, :1, 1]).min())
        )
        sides |= set(res.info["side"][:-1, 0].tolist())
        tgt = res.info["target"][:, 0]
        assert np.all(np.isfinite(tgt[:-1]))
    assert {-1.0, 1.0} <= sides
    assert worst >= 1.0


def test_evader_reaches_its_goal_and_the_run_stops():
    ev = AvoidingUnicycle(
        1.0,
        Navigator(waypoints=[[3.0, 0.0], [3.0, 3.0]], tolerance=0.05),
        CollisionAvoidance(R_pz=1.0),
        gain=5.0,
        omega_max=2.0,
    )
    res = simulate_unicycles([[0.0, 0.0, 0.0]], [ev], dt=0.05, t_final=30.0)
    assert res.status.value == "arrived"
    assert np.hypot(*(res.poses[-1, 0, :2] - [3.0, 3.0])) <= 0.05 + 0.05
    assert res.events_of("goal_reached")


def test_unicycle_result_round_trip(tmp_path):
    res = run_hijack(HijackParams(method="ltv", t_final=1.0))
    back = load_unicycle(res.save(tmp_path / "run.nc"))
    np.testing.assert_array_equal(back.poses, res.poses)
    np.testing.assert_array_equal(back.info["solve_time"], res.info["solve_time"])
    assert back.parameters == res.parameters and back.events == res.events


def test_unicycle_bad_input():
    with pytest.raises(ParameterError, match="R_pz"):
        CollisionAvoidance(R_pz=0.0)
    with pytest.raises(ParameterError, match="speed"):
        AvoidingUnicycle(0.0, Navigator(heading=0.0), CollisionAvoidance(R_pz=1.0))
    with pytest.raises(ParameterError, match="policy"):
        CollisionAvoidance(R_pz=1.0, policy="smart")
    with pytest.raises(ParameterError, match="one controller per agent"):
        simulate_unicycles(np.zeros((2, 3)), [ConstantVelocity(1.0)], dt=0.1, t_final=1.0)
    # inside each other's protected zone at the start: a recorded event, and the evader flees
    ev = AvoidingUnicycle(
        1.0, Navigator(heading=0.0), CollisionAvoidance(R_pz=1.0), gain=5.0, omega_max=3.0
    )
    res = simulate_unicycles(
        [[0, 0, 0], [0.5, 0, math.pi]], [ev, ConstantVelocity(0.0)], dt=0.1, t_final=3.0, R_pz=1.0
    )
    assert res.events_of("collision")[0].time == 0.0
    assert np.hypot(*(res.poses[-1, 0, :2] - [0.5, 0])) > 1.0
    with pytest.raises(ParameterError, match="within R_pz"):
        collision_headings([0, 0], 1.0, [0.5, 0], [0, 0], 1.0)


def test_heading_gap_sign():
    e = np.array([0.0, 0.0, 0.0])
    assert heading_gap(e, 1.0, 0.0, np.array([5.0, 0.0, math.pi]), 0.5, 1.0) < 0  # head-on
    assert heading_gap(e, 1.0, 0.0, np.array([0.0, 5.0, 0.0]), 0.5, 1.0) > 0  # abeam, parallel


# -- navigation function (§3.5) -------------------------------------------------------------
def test_navigation_velocity_and_herding_point():
    rng = np.random.default_rng(7)
    for _ in range(50):
        qe, qG, cT = rng.uniform(-5, 5, (3, 2))
        qp = herding_point(qe, qG, cT, k_ca=1.3, k_g=0.7)
        u = navigation_velocity(qe, qp, qG, k_ca=1.3, k_g=0.7)
        want = (cT - qe) / np.linalg.norm(cT - qe)
        np.testing.assert_allclose(u, 0.7 * want, atol=1e-10)
    u = navigation_velocity(
        np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 2.0]), k_ca=2.0, k_g=1.0
    )
    np.testing.assert_allclose(u, [-2.0, 1.0])  # (3.31) as read: 2 (−1, 0)/1 + 1 (0, 2)/2


def test_navigation_scenario_reaches_target_only_with_the_pursuer():
    kw = dict(
        q_e0=[0, 0], q_p0=[-1, -1], q_G=[10, 0], target_center=[6, 3], target_radius=1.0, v_p=2.0
    )
    herded, alone = run_navigation(**kw), run_navigation(**kw, herd=False)
    assert herded.reached_target and not alone.reached_target
    assert np.all(alone.pursuer == alone.pursuer[0])


def test_encounter_metrics_and_geometry():
    res = run_encounter(EncounterParams(intruders=1, t_final=24.0), seed=3)
    m = encounter_metrics(res)
    assert m["separation_kept"] and m["min_distance"] >= 1.0
    assert m["time_avoiding"] > 0  # the intruder was on a collision course
    # without avoidance the same intruder would have come within R_pz: the nominal path collides
    p0 = res.poses[0]
    v = res.speed[0, 1] * np.array([math.cos(p0[1, 2]), math.sin(p0[1, 2])])
    t = np.linspace(0, 24, 24001)
    gap = np.hypot(t - (p0[1, 0] + v[0] * t), 0 - (p0[1, 1] + v[1] * t))
    assert gap.min() < 1.0


@pytest.mark.slow
def test_cli_pursuit_avoidance_and_reproduce(tmp_path, capsys):
    import json

    from distswarm.cli import main

    assert (
        main(
            [
                "run",
                "pursuit",
                "--method",
                "ltv",
                "--t-final",
                "2",
                "--out",
                str(tmp_path / "p"),
                "--json",
                "--no-figures",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"]["method"] == "ltv" and out["metrics"]["solves"] == 20
    assert load_unicycle(tmp_path / "p" / "run.nc").n == 2
    assert main(["run", "avoidance", "--encounters", "3", "--intruders", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["separation_kept"] == 3 and len(out["encounters"]) == 3
    assert (
        main(["reproduce", "--only", "fig3.11", "--out", str(tmp_path / "r"), "--no-figures"]) == 0
    )
    claims = json.loads((tmp_path / "r" / "claims.json").read_text())
    assert [c["scenario"] for c in claims] == ["fig3.11"] and claims[0]["holds"]
    assert main(["run", "pursuit", "--horizon", "0"]) == 2


# -- ORCA, for comparison -------------------------------------------------------------------
def test_orca_half_planes_are_reciprocally_safe():
    """ORCA's theorem: if A and B both pick velocities in their half-planes, no collision
    within τ (checked by the closest approach over [0, τ], eqs. 3.5-3.7)."""
    from distswarm.avoidance.orca import orca_halfplane

    rng = np.random.default_rng(8)
    R, tau, checked = 1.0, 4.0, 0
    for _ in range(400):
        qa, qb = rng.uniform(-4, 4, (2, 2))
        if np.hypot(*(qb - qa)) <= R * 1.01:
            continue
        va, vb = rng.uniform(-1, 1, (2, 2))
        pa, da = orca_halfplane(qa, va, qb, vb, R, tau)
        pb, db = orca_halfplane(qb, vb, qa, va, R, tau)
        na, nb = np.array([-da[1], da[0]]), np.array([-db[1], db[0]])
        for _ in range(20):
            a, b = rng.uniform(-2, 2, (2, 2))
            if (a - pa) @ na < 0 or (b - pb) @ nb < 0:
                continue
            r, w = qb - qa, a - b
            t = float(np.clip(r @ w / max(w @ w, 1e-300), 0.0, tau))
            assert np.hypot(*(-r + w * t)) >= R - 1e-9
            checked += 1
    assert checked > 500


def test_orca_policy_avoids_a_cooperating_partner_and_is_recorded():
    """Two ORCA evaders head-on: each takes its share, both keep separation."""
    av = CollisionAvoidance(R_pz=1.0, policy="orca", orca_horizon=5.0)
    a = AvoidingUnicycle(1.0, Navigator.to_goal([20.0, 0.1]), av, gain=5.0, omega_max=2.0)
    b = AvoidingUnicycle(1.0, Navigator.to_goal([-20.0, -0.1]), av, gain=5.0, omega_max=2.0)
    res = simulate_unicycles(
        [[-8, 0, 0], [8, 0, math.pi]],
        [a, b],
        dt=0.05,
        t_final=30.0,
        R_pz=1.0,
        speeds0=[1.0, 1.0],
        stop_when_done=False,
    )
    assert res.separation_kept and np.min(res.min_distance) >= 1.0
    assert np.nanmax(res.info["nu"][:, 0]) == 1.0 and np.nanmax(res.info["nu"][:, 1]) == 1.0


# -- the Ch. 3 sweep tasks ------------------------------------------------------------------
@pytest.mark.slow
def test_hijack_and_encounter_tasks_and_their_studies():
    from distswarm.experiments import study_spec
    from distswarm.experiments.tasks import TASKS

    hj = TASKS["hijack"]
    ltv = dict(method="ltv", qp_solver="qpoases", horizon=10)  # the countermeasures study's MPC
    row = hj.func(dict(hj.defaults, **ltv, t_final=2.0, hold=1.0), 11)
    assert set(row) == set(hj.columns)
    assert 2.0 <= row["guard_distance"] <= 5.0 and row["separation_kept"]
    again = hj.func(dict(hj.defaults, **ltv, t_final=2.0, hold=1.0), 11)  # pure in (params, seed)
    assert all(row[k] == again[k] or (row[k] != row[k] and again[k] != again[k]) for k in row)
    enc = TASKS["encounter"]
    row = enc.func(dict(enc.defaults, intruders=1), 4)
    assert set(row) == set(enc.columns)
    # the goal is 40 ahead at v_e = 1 and counts as reached within 1
    assert 38.9 <= row["time_to_goal"] < 45.0 and row["path_added"] >= 0.0
    for name, task in (("countermeasures", "hijack"), ("defence-cost", "encounter")):
        spec = study_spec(name)
        assert spec.task == task and spec.replicas >= 200
        assert "orca" in spec.grid["policy"] and "deterministic" in spec.grid["policy"]
