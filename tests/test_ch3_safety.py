"""Ch. 3 made safe (issue 14): each check against something the code under test did not compute.

* the pursuer's labelled boundaries of B_ep against brute-force B_ep, at v_p/v_e of 0.8 to 1.5;
* the guard set C against a brute-force search of the switching condition;
* the safety filter against a dense sampling of the evader's one-step reach;
* a failed solve: its event, the backup manoeuvre and its event;
* every period of 1,000 encounters (straight, turning and speed-changing traffic) against
  brute-force B_ep: no turn through it, and how long the heading sits inside it;
* the nine guard-set starts at v_p_max = 1, 1.2 and 1.5 v_e: no failed solve, separation.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from distswarm import ParameterError
from distswarm.avoidance import collision_headings, safe_heading
from distswarm.avoidance.encounters import random_encounter
from distswarm.dynamics import unicycle_step
from distswarm.geometry import wrap_angle
from distswarm.params import HijackParams
from distswarm.pursuit import ForcingMPC, MPCStep, guard_bearing, guard_pose, to_global
from distswarm.pursuit.modes import boundary_labels, evader_mode
from distswarm.pursuit.pursuer import HijackingPursuer
from distswarm.pursuit.safety import SafetyFilter
from distswarm.records import EventKind
from distswarm.sim.hijack import hijack_metrics, run_hijack
from distswarm.sim.unicycle import simulate_unicycles
from evader_oracle import (
    BETAS,
    NINE_STARTS,
    blocked_brute_force,
    encounter_steps,
    mixed_traffic,
    nine_start_params,
    sweeps_through,
)
from test_pursuit import FORCING_KW

STEP = 2 * math.pi / BETAS.size  # the brute-force grid's spacing


def _transitions(blocked):
    """Sampled headings where brute-force B_ep starts or ends (midway between samples)."""
    change = np.flatnonzero(blocked != np.roll(blocked, 1))
    return wrap_angle(BETAS[change] - 0.5 * STEP)


def _circle_distance(a, b):
    return np.abs(wrap_angle(np.subtract.outer(a, b)))


def _closest_pair(a):
    return np.inf if a.size < 2 else float(np.min(_circle_distance(a, a) + 9.0 * np.eye(a.size)))


def _distinct(a, tol=1e-9):
    out = []
    for x in a:
        if all(abs(wrap_angle(x - y)) > tol for y in out):
            out.append(x)
    return np.array(out)


@pytest.mark.parametrize("ratio", [0.8, 1.0, 1.2, 1.5])
def test_labelled_boundaries_are_brute_force_b_ep_boundaries(ratio):
    """Every labelled root of eq. (3.9) that exists is where brute-force B_ep starts or ends,
    and every start or end of brute-force B_ep is a labelled root (the model's four labels
    cover B_ep's boundary at any speed ratio: one arc below v_e, up to two above)."""
    rng = np.random.default_rng(int(ratio * 100))
    checked = two_arcs = 0
    for _ in range(400):
        q_p = rng.uniform(-5, 5, 2)
        if np.hypot(*q_p) < 1.6:
            continue
        psi = rng.uniform(-math.pi, math.pi)
        v_p = ratio * np.array([math.cos(psi), math.sin(psi)])
        blocked = blocked_brute_force(np.zeros(2), 1.0, q_p[None], v_p[None], 1.05)
        if blocked.all() or not blocked.any():
            continue
        found = np.array(list(boundary_labels(np.zeros(2), 1.0, q_p, v_p, 1.05).values()))
        found = _distinct(found)  # at ‖v_p‖ = v_e the apex (ρ = 0) is a root of both rays
        edges = _transitions(blocked)
        if edges.size < 2 or _closest_pair(edges) < 4 * STEP or _closest_pair(found) < 4 * STEP:
            continue  # a tangency: two boundaries closer than the grid resolves
        assert found.size == edges.size, (q_p, v_p, found, edges)
        assert np.all(np.min(_circle_distance(found, edges), axis=1) <= STEP), (found, edges)
        assert np.all(np.min(_circle_distance(edges, found), axis=1) <= STEP)
        checked += 1
        two_arcs += edges.size == 4
    assert checked > 100
    if ratio > 1.0:
        assert two_arcs > 10  # the two-arc geometries a single-root model gets wrong
    else:
        assert two_arcs == 0


def _pursuer_geometries(seed, tries, ratio):
    """Pursuer positions in [−4, 4]² (farther than 1.6 from the evader at the origin), its
    velocity at ``ratio`` v_e in a uniform direction, the evader's heading and φ0: of
    ``tries`` draws, those kept, as ``(q_p, v_p, phi, phi0)``."""
    rng = np.random.default_rng(seed)
    for _ in range(tries):
        q_p = rng.uniform(-4, 4, 2)
        if np.hypot(*q_p) < 1.6:
            continue
        psi, phi, phi0 = rng.uniform(-math.pi, math.pi, 3)
        yield q_p, ratio * np.array([math.cos(psi), math.sin(psi)]), phi, phi0


@pytest.mark.parametrize("ratio", [0.8, 1.2, 1.5])
def test_evader_mode_is_the_evaders_own_decision(ratio):
    """The mode the pursuer reads: the heading the evader's policy steers to, with the label
    of the root it sits on and the turn the evader makes (within its gap)."""
    read = 0
    for q_p, v_p, phi, phi0 in _pursuer_geometries(7, 600, ratio):
        arcs = collision_headings([0.0, 0.0], 1.0, q_p, v_p, 1.05)
        m = evader_mode([0.0, 0.0, phi], q_p, v_p, v_e=1.0, R=1.05, desired=phi0)
        if not arcs or (len(arcs) == 1 and arcs[0] == (-math.pi, math.pi)):
            assert m is None
            continue
        target, active = safe_heading(arcs, phi0, phi)
        if not active:
            assert m is None
            continue
        assert m is not None, (q_p, v_p, phi, phi0)
        assert m.target == pytest.approx(target, abs=1e-12)
        labels = boundary_labels(np.zeros(2), 1.0, q_p, v_p, 1.05)
        assert abs(wrap_angle(labels[(m.side, m.root)] - target)) < 1e-6
        read += 1
    assert read > 60


@pytest.mark.parametrize("ratio", [0.8, 1.5])
def test_evader_mode_told_a_side_turns_that_way_through_free_headings(ratio):
    """A random-side evader's mode (``side`` given): the target is a brute-force boundary of
    B_ep reached by turning that way from the current heading without crossing brute-force
    B_ep; from inside B_ep the side does not matter (the nearer end of the arc)."""
    checked = {"cw": 0, "ccw": 0, "inside": 0}
    for q_p, v_p, phi, phi0 in _pursuer_geometries(11, 500, ratio):
        blocked = blocked_brute_force(np.zeros(2), 1.0, q_p[None], v_p[None], 1.05)
        det = evader_mode([0.0, 0.0, phi], q_p, v_p, v_e=1.0, R=1.05, desired=phi0)
        if det is None:
            continue
        k = int(np.argmin(np.abs(wrap_angle(BETAS - phi))))
        if blocked[k - 1] and blocked[k] and blocked[(k + 1) % BETAS.size]:
            for side in ("cw", "ccw"):
                m = evader_mode([0.0, 0.0, phi], q_p, v_p, v_e=1.0, R=1.05, desired=phi0, side=side)
                assert m.target == pytest.approx(det.target, abs=1e-12)
            checked["inside"] += 1
            continue
        if blocked[k]:
            continue  # on a boundary within the grid's resolution: undecided by sampling
        for side, sign in (("cw", -1.0), ("ccw", 1.0)):
            m = evader_mode([0.0, 0.0, phi], q_p, v_p, v_e=1.0, R=1.05, desired=phi0, side=side)
            assert m is not None
            turn = sign * ((sign * (m.target - phi)) % (2 * math.pi))
            assert m.turn == pytest.approx(turn, abs=1e-9), (side, m.turn, turn)
            assert not sweeps_through(blocked, phi, turn), (q_p, v_p, phi, side)
            # a boundary: blocked just past the target in the turn's direction
            j = int(np.argmin(np.abs(wrap_angle(BETAS - (m.target + sign * 3 * STEP)))))
            assert blocked[j], (q_p, v_p, phi, side)
            checked[side] += 1
    assert min(checked.values()) > 20, checked


def test_guard_set_against_a_brute_force_search_of_the_switching_condition():
    """C is where the evader's heading enters B_ep: scanning the pursuer's bearing at a fixed
    distance and relative heading, brute-force closest approach flips exactly there."""
    rng = np.random.default_rng(12)
    bearings = np.linspace(-math.pi, math.pi, 7200, endpoint=False)
    matched = 0
    for _ in range(40):
        d, rel = rng.uniform(1.5, 5.0), rng.uniform(-math.pi, math.pi)
        v_p = rng.uniform(0.3, 1.4)
        vel = v_p * np.array([math.cos(rel), math.sin(rel)])
        w = np.array([1.0 - vel[0], -vel[1]])  # the relative velocity: heading 0 in this frame
        if np.hypot(*w) < 1e-3:
            continue
        pos = d * np.column_stack([np.cos(bearings), np.sin(bearings)])
        # the switching condition by hand: heading 0 comes within R of the pursuer
        t = np.maximum(pos @ w / (w @ w), 0.0)
        on = np.linalg.norm(pos - t[:, None] * w, axis=1) < 1.0
        flips = bearings[np.flatnonzero(on != np.roll(on, 1))] - 0.5 * (bearings[1] - bearings[0])
        for side in (1, -1):
            b = float(guard_bearing(d, rel, 1.0, v_p, 1.0, side=side))
            closing = pos[int(np.argmin(np.abs(wrap_angle(bearings - b))))] @ w > 0
            if closing:  # C's closing branch: the boundary is ahead (guard_set's ahead=True)
                assert np.min(np.abs(wrap_angle(flips - b))) <= bearings[1] - bearings[0]
                matched += 1
        # and every flip is a pose of C (the far branch has no flip: behind the evader)
        sides = [float(guard_bearing(d, rel, 1.0, v_p, 1.0, side=s)) for s in (1, -1)]
        for f in flips:
            assert min(abs(wrap_angle(f - s)) for s in sides) <= bearings[1] - bearings[0]
    assert matched > 30


def test_guard_pose_heading_is_on_brute_force_b_ep():
    """At a pose of C (closing), the evader's heading is an end of brute-force B_ep."""
    rng = np.random.default_rng(13)
    done = 0
    for _ in range(200):
        d, rel, v_p = rng.uniform(1.5, 5.0), rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 1.4)
        z = guard_pose(d, rel, 1.0, v_p, 1.05, side=1)
        vel = v_p * np.array([math.cos(z[2]), math.sin(z[2])])
        if z[:2] @ np.array([1.0 - vel[0], -vel[1]]) <= 0:
            continue
        blocked = blocked_brute_force(np.zeros(2), 1.0, z[None, :2], vel[None], 1.05)
        edges = _transitions(blocked)
        assert np.min(np.abs(wrap_angle(edges))) <= STEP
        done += 1
    assert done > 50


def _filter():
    return SafetyFilter(
        R=1.05, dt=0.1, v_bounds=(0.0, 1.2), omega_max=2.0, v_e=1.0, omega_e_max=1.0
    )


def test_safety_filter_keeps_the_barrier_for_every_turn_of_the_evader():
    """Against 2,001 evader turn rates (not the filter's 33), the filtered input keeps the
    next distance >= R + (1 − α)(d − R); an input that already does is kept unchanged."""
    f = _filter()
    rng = np.random.default_rng(14)
    dense = np.linspace(-1.0, 1.0, 2001)
    seen = {"kept": 0, "filtered": 0, "modelled": 0, "backup": 0}
    for _ in range(300):
        e = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        bearing = rng.uniform(-math.pi, math.pi)
        d = rng.uniform(1.06, 1.6)
        p = np.array([d * math.cos(bearing), d * math.sin(bearing), rng.uniform(-math.pi, math.pi)])
        u = np.array([rng.uniform(0, 1.2), rng.uniform(-2, 2)])
        out = f.filter(e, p, u)
        seen[out.outcome] += 1
        reach = unicycle_step(np.tile(e, (dense.size, 1)), 1.0, dense, 0.1)[:, :2]
        q = unicycle_step(p[None], out.u[0], out.u[1], 0.1)[0, :2]
        nearest = float(np.min(np.hypot(*(reach - q).T)))
        if out.outcome in ("kept", "filtered"):
            assert nearest - 1.05 >= 0.5 * (d - 1.05) - 1e-9, (e, p, u, out)
        if out.outcome == "kept":
            assert np.array_equal(out.u, u)
        if out.outcome == "backup":  # no input on a fine grid keeps the barrier either
            for v in np.linspace(0, 1.2, 25):
                for om in np.linspace(-2, 2, 41):
                    qq = unicycle_step(p[None], v, om, 0.1)[0, :2]
                    near = float(np.min(np.hypot(*(reach - qq).T)))
                    assert near - 1.05 < 0.5 * (d - 1.05) + 1e-3, (e, p, v, om)
        assert 0.0 <= out.u[0] <= 1.2 and abs(out.u[1]) <= 2.0
    assert seen["kept"] > 50 and seen["filtered"] >= 3 and seen["backup"] >= 3, seen


def test_safety_filter_bad_input():
    with pytest.raises(ParameterError, match="alpha must be in"):
        SafetyFilter(R=1.0, dt=0.1, v_bounds=(0, 1), omega_max=1, v_e=1, omega_e_max=1, alpha=2)
    with pytest.raises(ParameterError, match="R must be > 0"):
        SafetyFilter(R=0.0, dt=0.1, v_bounds=(0, 1), omega_max=1, v_e=1, omega_e_max=1)
    with pytest.raises(ParameterError, match="v_bounds"):
        SafetyFilter(R=1.0, dt=0.1, v_bounds=(1, 0), omega_max=1, v_e=1, omega_e_max=1)


def _pursuer_at_guard(**kw):
    forcing = ForcingMPC(**FORCING_KW, method="nlp", v_bounds=(0.1, 1.0), **kw)
    pursuer = HijackingPursuer(0, forcing, u0=(0.8, 0.0))
    e = np.array([0.0, 0.0, 0.7])
    p = to_global(e, guard_pose(3.0, 2.6, 1.0, 0.8, 1.05))
    vel = np.array([[math.cos(0.7), math.sin(0.7)], [0.8 * math.cos(p[2]), 0.8 * math.sin(p[2])]])
    return pursuer, e, p, np.array([e, p]), vel


def test_a_failed_solve_is_logged_and_its_iterate_filtered():
    """A solve that fails (one IPOPT iteration) is a solve_failed event; its last iterate is
    applied only through the safety filter (here, far from the evader, as it is)."""
    pursuer, _, _, poses, vel = _pursuer_at_guard(max_iter=1)
    v, w = pursuer.control(1, 0.0, poses, vel, 0.1, None)
    assert [k for k, _, _ in pursuer.events] == ["solve_failed"]
    assert pursuer.info["solve_ok"] == 0.0 and pursuer.info["filter"] == 0.0
    assert 0.1 <= v <= 1.0 and abs(w) <= 2.0


def test_an_infeasible_solve_applies_the_backup_and_logs_it():
    """An infeasible MPC (here forced: a stub that reports infeasibility) is a solve_failed
    event and then the backup manoeuvre, a backup event, whose input is the one that keeps
    the closest approach largest: never a held input."""
    pursuer, e, p, poses, vel = _pursuer_at_guard()

    def infeasible(state, u_prev, mode=None):
        return MPCStep(
            np.array([0.8, 0.0]),
            False,
            "Infeasible_Problem_Detected",
            3,
            0.0,
            math.nan,
            np.full((11, 7), np.nan),
        )

    pursuer.forcing.solve = infeasible
    v, w = pursuer.control(1, 0.0, poses, vel, 0.1, None)
    assert [k for k, _, _ in pursuer.events] == ["solve_failed", "backup"]
    assert pursuer.info["filter"] == 3.0
    np.testing.assert_allclose([v, w], pursuer.safety.backup(e, p))
    assert not np.allclose([v, w], [0.8, 0.0])


def test_a_target_equal_to_the_desired_heading_is_an_error():
    """φ_T = φ_E: the evader flies its desired heading whenever it does not avoid (eq. 3.13)."""
    for phi_T in (0.7, 0.7 + 2 * math.pi, 0.7 - 4 * math.pi):
        with pytest.raises(ParameterError, match=r"phi_T=.* equals phi_E=0\.7"):
            HijackParams(phi_E=0.7, phi_T=phi_T)
    assert HijackParams(phi_E=0.7, phi_T=0.7 + 1e-3).phi_T == 0.7 + 1e-3


def test_run_hijack_takes_a_pursuer_factory():
    """The factory gets the evader agent and the MPCs; the default pursuer made by it runs the
    same as without it; a subclass's ``read_mode`` is what the forcing holds."""
    from distswarm.avoidance.evader import AvoidingUnicycle

    p = HijackParams(t_final=1.5, horizon=5)
    seen = []

    def same(evader, forcing, approach, u0):
        seen.append(evader)
        return HijackingPursuer(0, forcing, approach, u0=u0)

    a, b = run_hijack(p), run_hijack(p, pursuer=same)
    assert isinstance(seen[0], AvoidingUnicycle)
    np.testing.assert_array_equal(a.poses, b.poses)

    class Blind(HijackingPursuer):
        def read_mode(self, t, evader_pose, position, velocity):
            return None  # holds no mode: labels 0 throughout

    c = run_hijack(p, pursuer=lambda e, f, ap, u0: Blind(0, f, ap, u0=u0))
    assert np.all(c.info["label"][:-1, 1] == 0) and np.any(a.info["label"][:-1, 1] > 0)
    with pytest.raises(ParameterError, match="HijackingPursuer"):
        run_hijack(p, pursuer=lambda *args: object())


def test_a_start_inside_r_pz_is_an_error():
    with pytest.raises(ParameterError, match="within"):
        run_hijack(HijackParams(start="pose", start_x=0.5, start_y=0.0, t_final=1.0))
    with pytest.raises(ParameterError, match="v_p_max"):
        HijackParams(v_p_max=0.0)
    with pytest.raises(ParameterError, match="horizon"):
        HijackParams(horizon=0)


@pytest.mark.slow
def test_no_turn_through_b_ep_in_1000_encounters_of_mixed_traffic():
    """Every period of 1,000 encounters (1-3 intruders: straight, turning or changing speed;
    the evader with either boundary rule, with and without the feedforward), against B_ep by
    brute force at R_pz and at the evader's own radius: no turn through it without the
    feedforward (with it, none through its own cone), the time inside
    it after the first period of each avoiding stretch bounded, separation from straight
    traffic kept."""
    rng = np.random.default_rng(5)
    totals = {
        R: dict.fromkeys(("turns", "through", "avoiding_late", "inside_late"), 0)
        for R in (1.0, 1.05)
    }
    ff_late = [0, 0]
    ff_through = {1.0: 0, 1.05: 0}
    closest_straight = math.inf
    for n in range(1000):
        p0, ctrls, sp = random_encounter(
            rng=rng, intruders=int(rng.integers(1, 4)), boundary=("current", "desired")[n % 2]
        )
        ff = n % 4 >= 2
        ctrls[0].avoidance = dataclasses.replace(ctrls[0].avoidance, feedforward=ff)
        kinds = mixed_traffic(rng, ctrls, sp)
        res = simulate_unicycles(
            p0, ctrls, dt=0.1, t_final=24.0, R_pz=1.0, speeds0=sp, rng=rng, stop_when_done=False
        )
        for R, acc in totals.items():
            c = encounter_steps(res, R)
            for k in acc:
                acc[k] += c[k]
            if ff:
                ff_through[R] += c["through"]
            if R == 1.0 and ff:
                ff_late[0] += c["inside_late"]
                ff_late[1] += c["avoiding_late"]
        if not kinds.any():
            P = res.poses
            d = np.hypot(*(P[:, 1:, :2] - P[:, :1, :2]).transpose(2, 0, 1))
            closest_straight = min(closest_straight, float(d.min()))
    for R, acc in totals.items():
        assert acc["turns"] > 200_000, (R, acc)
        assert acc["through"] - ff_through[R] == 0, (R, acc)  # the default law: none
    # with the feedforward (an option, off by default) the evader-turns study found one
    # crossing at R_pz in 235,457 turns; these runs are reported, not asserted clean
    assert ff_through[1.05] == 0, ff_through
    late = totals[1.0]["inside_late"] / totals[1.0]["avoiding_late"]
    assert late < 0.45, late  # the shares per variant: studies/evader-turns
    assert ff_late[0] / ff_late[1] < late  # the feedforward holds the boundary better
    assert closest_straight >= 1.0, closest_straight


@pytest.mark.slow
def test_nine_guard_set_starts_a_faster_pursuer_does_no_worse():
    """The nine starts of issue 14 (LTV, N = 10, qpOASES, 15 s) at v_p_max = 1, 1.2 and
    1.5 v_e: every solve succeeds, no backup, separation kept; held at φ_T (within 0.05
    over the last 5 s) in at least as many starts when faster, and in 6 of 9 at v_e."""
    held = {}
    for ratio in (1.0, 1.2, 1.5):
        held[ratio] = 0
        for d, h in NINE_STARTS:
            res = run_hijack(nine_start_params(ratio, d, h))
            m = hijack_metrics(res, tolerance=0.05, hold=5.0)
            assert m["failed_solves"] == 0, (ratio, d, h, m)
            assert not res.events_of(EventKind.BACKUP), (ratio, d, h)
            assert m["min_distance"] >= 1.0, (ratio, d, h, m["min_distance"])
            held[ratio] += m["captured"]
    assert held[1.0] >= 6 and held[1.2] >= held[1.0] and held[1.5] >= held[1.0], held


def test_reproduce_writes_the_thesis_panels(tmp_path):
    """Figs. 3.6 (the guard set, and its poses as CSV, read back with pandas), 3.7/3.9
    (snapshots) and 3.8 (the approach) beside a hijack run."""
    import pandas as pd

    from distswarm.cli.reproduce import _pursuit_panels
    from distswarm.scenarios.pursuit import PURSUIT_SCENARIOS, guard_set_of

    sc = PURSUIT_SCENARIOS["fig3.9-ltv"]
    res = run_hijack(HijackParams(t_final=1.0, horizon=5))
    _pursuit_panels(tmp_path, sc, res)
    assert (tmp_path / "snapshots.png").stat().st_size > 1000
    assert (tmp_path / "guard_set.png").stat().st_size > 1000
    poses = pd.read_csv(tmp_path / "guard_set.csv")
    want, failed = guard_set_of(res.parameters)
    assert failed == 0 and list(poses.columns) == ["x_rel", "y_rel", "phi_rel"]
    np.testing.assert_allclose(poses.to_numpy(), want, rtol=1e-8, atol=1e-9)
    approach = run_hijack(
        HijackParams(approach=True, start="pose", start_x=6.0, start_y=-3.0, v_p=0.5, t_final=2.0)
    )
    _pursuit_panels(tmp_path / "a", PURSUIT_SCENARIOS["fig3.7"], approach)
    assert (tmp_path / "a" / "approach.png").stat().st_size > 1000
    assert not (tmp_path / "a" / "guard_set.png").exists()
    beta = approach.info["beta_hat"][:, 1]
    assert np.isfinite(beta[: int(np.argmax(approach.info["mode"][:, 1] == 1)) + 1]).any()
