"""Leader-follower control (thesis Ch. 5): closed forms, centroid laws, bad input."""

import math

import networkx as nx
import numpy as np
import pytest
from scipy.integrate import quad

import distswarm as ds
from distswarm.behaviors import (
    LeaderFollower,
    Ramp,
    Step,
    Waypoints,
    choose_leader,
    controllability,
    controllable_subspace,
    kalman_rank,
    linearize,
    symmetric_controllable_rank,
)
from distswarm.graphs.rigidity import normalized_rigidity_matrix
from distswarm.potentials import DistancePotential, swarm_control, swarm_hessian
from distswarm.sim import Status
from distswarm.sim.leader import aggregated_start, critical_speed, keeps_connectivity
from distswarm.sim.metrics import leader_metrics
from tolerances import EXACT, FINITE_DIFF, ODE

R, S = 1.0, 1.5


def _lf(mode, ref=None, leader=0, **kw):
    return LeaderFollower(
        r=R, s=S, leader=leader, mode=mode, reference=ref or Step([0.1, 0.0]), **kw
    )


@pytest.fixture(scope="module")
def rest12():
    x, res = aggregated_start(12, r=R, s=S, rng=np.random.default_rng(3), tol=1e-10, t_final=5000.0)
    assert res.status is Status.CONVERGED
    return x


# -- references ---------------------------------------------------------------------
REFS = [
    Step([0.3, -0.1], t0=2.0),
    Ramp([0.01, 0.02], t0=1.0, t1=7.0),
    Ramp([0.01, 0.0]),
    Waypoints([[0, 0], [2, 0], [2, 1], [0, 3]], speed=0.5, t0=1.5),
]


@pytest.mark.parametrize("ref", REFS, ids=repr)
def test_reference_displacement_is_the_integral_of_velocity(ref):
    brk = [b for b in ref.breakpoints(30.0)]
    for t in (0.0, 0.7, 3.3, 6.9, 12.0, 30.0):
        want = [
            quad(lambda tau, c=c: ref.velocity(tau)[c], 0.0, t, points=brk or None, limit=200)[0]
            for c in range(2)
        ]
        np.testing.assert_allclose(ref.displacement(t), want, atol=1e-9)


def test_waypoints_walk_the_polyline():
    w = Waypoints([[0, 0], [3, 0], [3, 4]], speed=2.0)
    np.testing.assert_allclose(w.breakpoints(100.0), [1.5, 3.5])
    np.testing.assert_allclose(w.velocity(1.0), [2.0, 0.0])
    np.testing.assert_allclose(w.velocity(2.0), [0.0, 2.0])
    np.testing.assert_allclose(w.velocity(4.0), [0.0, 0.0])
    np.testing.assert_allclose(w.displacement(10.0), [3.0, 4.0], atol=EXACT)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Step([0.0, 0.0]), "velocity must be non-zero"),
        (lambda: Step([np.nan, 1.0]), "velocity must be a finite 2-vector"),
        (lambda: Step([1.0, 2.0, 3.0]), "velocity must be a finite 2-vector"),
        (lambda: Step.polar(0.0), "speed must be > 0, got speed=0"),
        (lambda: Step.polar(math.inf), "speed must be finite"),
        (lambda: Ramp([0.0, 0.0]), "acceleration must be non-zero"),
        (lambda: Ramp([1.0, 0.0], t0=2.0, t1=1.0), "t1 must be > t0=2"),
        (lambda: Waypoints([[0, 0]], speed=1.0), "k >= 2"),
        (lambda: Waypoints([[0, 0], [0, 0]], speed=1.0), "waypoints 0 and 1 coincide"),
        (lambda: Waypoints([[0, 0], [1, 0]], speed=-1.0), "speed must be > 0"),
        (lambda: _lf("sideways"), "mode must be one of"),
        (lambda: _lf("stubborn", leader=-1), "leader must be an agent index >= 0"),
        (
            lambda: LeaderFollower(r=1.0, s=1.0, leader=0, mode="mixed", reference=Step([1, 0])),
            "s must be > r",
        ),
        (lambda: _lf("feedback", isolated="wander"), "isolated must be one of"),
    ],
)
def test_bad_input_names_the_value(make, match):
    with pytest.raises(ds.ParameterError, match=match):
        make()


def test_leader_out_of_range_and_too_few_agents():
    b = _lf("stubborn", leader=5)
    with pytest.raises(
        ds.ParameterError, match=r"leader must be in \[0, 2\] for n=3, got leader=5"
    ):
        ds.simulate(b, [[0, 0], [1, 0], [2, 0]])
    with pytest.raises(ds.ParameterError, match="at least 2"):
        ds.simulate(_lf("stubborn"), [[0.0, 0.0]])
    with pytest.raises(ds.ParameterError, match=r"leader index must be in \[0, 2\]"):
        choose_leader([[0, 0], [1, 0], [2, 0]], s=S, rule="index", index=3)


# -- the three architectures ---------------------------------------------------------
def test_field_matches_each_equation(rest12):
    x = rest12
    e = ds.proximity_graph(x, S).edges
    proto = swarm_control(DistancePotential(R, S), x, e)
    ref = Step([0.07, -0.02])
    for mode in ("mixed", "stubborn", "feedback"):
        b = _lf(mode, ref, leader=4)
        u = b.field(x, e, 1.0)
        np.testing.assert_array_equal(np.delete(u, 4, axis=0), np.delete(proto, 4, axis=0))
        nb = [j for i, j in e.tolist() if i == 4] + [i for i, j in e.tolist() if j == 4]
        psi = (np.linalg.norm(x[4] - x[nb].mean(axis=0)) - R) / (S - R)
        want = {
            "mixed": proto[4] + ref.v,  # eq. 5.2
            "stubborn": ref.v,  # eq. 5.6
            "feedback": ref.v * (1 - psi),  # eq. 5.10
        }[mode]
        np.testing.assert_allclose(u[4], want, atol=EXACT)


def test_psi_is_zero_at_r_one_at_s_and_the_leader_stops_at_s():
    ref = Step([0.2, 0.1])
    b = _lf("feedback", ref, leader=0)
    for d, psi in ((R, 0.0), (S, 1.0), (0.5 * (R + S), 0.5), (0.75 * R, -0.25 * R / (S - R))):
        x = np.array([[0.0, 0.0], [d, 0.0]])
        e = np.array([[0, 1]])
        assert b.psi(x) == pytest.approx(psi, abs=EXACT)
        np.testing.assert_allclose(b.field(x, e, 0.0)[0], ref.v * (1 - psi), atol=EXACT)
    x = np.array([[0.0, 0.0], [S, 0.0]])
    np.testing.assert_allclose(b.field(x, np.array([[0, 1]]), 0.0)[0], [0.0, 0.0], atol=EXACT)
    # ψ uses the neighbours' centroid (eq. 5.8): two neighbours at s on opposite sides
    x = np.array([[0.0, 0.0], [S, 0.0], [-S, 0.0]])
    assert b.psi(x) == pytest.approx(-R / (S - R), abs=EXACT)


def test_isolated_feedback_leader_rule():
    x = np.array([[0.0, 0.0], [3.0, 0.0]])  # farther than s: no neighbours
    e = np.zeros((0, 2), dtype=np.int64)
    ref = Step([0.1, 0.0])
    stop = _lf("feedback", ref, isolated="stop")
    go = _lf("feedback", ref, isolated="reference")
    np.testing.assert_array_equal(stop.field(x, e, 0.0)[0], [0.0, 0.0])
    np.testing.assert_array_equal(go.field(x, e, 0.0)[0], [0.1, 0.0])
    np.testing.assert_array_equal(stop.measurement(x), [0.0, 0.0])


def test_measurement_is_the_neighbours_mean_velocity(rest12):
    b = _lf("feedback", leader=2)
    e = ds.proximity_graph(rest12, S).edges
    u = swarm_control(b.pair_potential, rest12, e)
    nb = b.neighbors(e)
    assert nb.size
    np.testing.assert_allclose(b.measurement(rest12), u[nb].mean(axis=0), atol=EXACT)


@pytest.mark.parametrize("ref", [Step([0.15, 0.05]), Ramp([0.02, 0.0], t1=4.0)], ids=repr)
def test_mixed_centroid_velocity_is_u_over_n_at_every_step(rest12, ref):
    """Eq. (5.3), measured on the recorded discrete trajectory."""
    b = _lf("mixed", ref, leader=7)
    dt = 0.02
    res = ds.simulate(b, rest12, method="discrete", dt=dt, t_final=10.0, tol=1e-12)
    v = np.diff(res.centroid, axis=0) / dt
    want = np.array([ref.velocity(t) for t in res.times[:-1]]) / res.n
    assert np.abs(v - want).max() <= 1e-9


@pytest.mark.parametrize("mode", ["stubborn", "feedback"])
def test_leader_centroid_velocity_follows_eq_5_7_at_every_step(rest12, mode):
    """ẋ̂ = (A_ℓᵀδ + u_ℓ)/n with A from the normalized rigidity matrix."""
    ref = Step([0.3, 0.0])
    b = _lf(mode, ref, leader=7)
    dt = 0.02
    res = ds.simulate(b, rest12, method="discrete", dt=dt, t_final=10.0, tol=1e-12)
    worst = 0.0
    for k in range(res.times.size - 1):
        x = res.positions[k]
        e = ds.proximity_graph(x, S).edges
        delta = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) - R
        a_l = (normalized_rigidity_matrix(x, e).T @ delta)[14:16]
        u_l = (res.positions[k + 1, 7] - x[7]) / dt
        v = (res.centroid[k + 1] - res.centroid[k]) / dt
        worst = max(worst, float(np.linalg.norm(v - (a_l + u_l) / res.n)))
    assert worst <= 1e-9


def test_continuous_runner_integrates_across_reference_jumps(rest12):
    """A stubborn leader moves by u_ref only: x_ℓ(t) = x_ℓ(0) + ∫u_ref, exactly."""
    ref = Waypoints([[0, 0], [1, 0], [1, 1], [0, 1]], speed=0.2, t0=2.0)
    b = _lf("stubborn", ref, leader=3)
    res = ds.simulate(b, rest12, t_final=25.0, tol=1e-9, rtol=1e-11, atol=1e-12)
    assert res.status is Status.FINAL_TIME  # at rest before t0, yet not "converged" there
    for t_b in ref.breakpoints(25.0):
        assert np.any(np.isclose(res.times, t_b, rtol=0, atol=1e-12))
    want = rest12[3] + np.array([ref.displacement(t) for t in res.times])
    assert np.abs(res.positions[:, 3] - want).max() <= ODE
    m = leader_metrics(res, b)  # the path ends at t = 2 + 3/0.2 = 17: the leader waits
    assert m["leader_speed_final"] == 0.0 and m["reference_speed"] == 0.0


def test_mixed_centroid_closed_form_in_continuous_time(rest12):
    ref = Step([0.12, -0.04], t0=1.0)
    res = ds.simulate(_lf("mixed", ref, leader=0), rest12, t_final=20.0, rtol=1e-11, atol=1e-13)
    want = res.centroid[0] + np.array([ref.displacement(t) for t in res.times]) / res.n
    assert np.abs(res.centroid - want).max() <= 1e-9


# -- two agents: closed forms ---------------------------------------------------------
def _pair(d0=R):
    return np.array([[0.0, 0.0], [d0, 0.0]])  # follower 0, leader 1 moving +x (away)


def test_two_agents_stubborn_split_time_closed_form():
    """Follower speed d − r: d(t) = r + v(1 − e^{−t}), split at t = ln(v/(v − (s − r)))."""
    v = 2 * (S - R)
    kept, res = keeps_connectivity(
        _pair(), r=R, s=S, leader=1, mode="stubborn", speed=v, t_final=10.0
    )
    assert not kept and res.status is Status.DISCONNECTED
    t_split = res.events_of("connectivity_lost")[0].time
    assert t_split == pytest.approx(math.log(v / (v - (S - R))), abs=ODE)


def test_two_agents_critical_speed_is_s_minus_r():
    c = critical_speed(_pair(), r=R, s=S, leader=1, t_final=200.0, rel_tol=0.01)
    assert c["critical_speed"] <= S - R <= c["upper"]
    assert (c["upper"] - c["critical_speed"]) / c["upper"] < 0.01
    assert c["broken_at_leader"]


def test_two_agents_mixed_critical_speed_is_twice_s_minus_r():
    """Mixed: ḋ = v − 2(d − r), so d* = r + v/2 and the split needs v > 2(s − r)."""
    c = critical_speed(_pair(), r=R, s=S, leader=1, mode="mixed", t_final=200.0, rel_tol=0.01)
    assert c["critical_speed"] <= 2 * (S - R) <= c["upper"]


def test_two_agents_feedback_never_splits_and_settles_at_closed_form():
    """d − r = v(1 − ψ), ψ = (d − r)/(s − r): d* = r + v(s − r)/(s − r + v) < s."""
    v = 5.0
    b = _lf("feedback", Step([v, 0.0]), leader=1)
    res = ds.simulate(b, _pair(), t_final=100.0, tol=1e-10, rtol=1e-11, atol=1e-13)
    assert res.status is Status.CONVERGED and res.connected.all()
    d = np.linalg.norm(res.final_positions[1] - res.final_positions[0])
    assert d == pytest.approx(R + v * (S - R) / (S - R + v), abs=1e-8)
    m = leader_metrics(res, b)
    assert m["leader_speed_final"] == pytest.approx(v * (S - R) / (S - R + v), rel=1e-7)
    assert m["followers_with_leader"] == 1.0 and m["time_to_disconnect"] is None


def test_leader_metrics_of_a_split(rest12):
    b = _lf("stubborn", Step([0.6, 0.0]), leader=5)
    res = ds.simulate(b, rest12, t_final=40.0)
    m = leader_metrics(res, b)
    lost = res.events_of("connectivity_lost")
    assert lost and m["time_to_disconnect"] == lost[0].time
    assert m["broken_edges"] and all(
        any(ev.time == lost[0].time and [ev.i, ev.j] == be for ev in res.events_of("edge_lost"))
        for be in m["broken_edges"]
    )
    g = nx.Graph(res.final_edges.tolist())
    g.add_nodes_from(range(res.n))
    want = (len(nx.node_connected_component(g, 5)) - 1) / (res.n - 1)
    assert m["followers_with_leader"] == pytest.approx(want)
    assert m["reference_speed"] == pytest.approx(0.6)
    assert m["psi_max"] <= 1.0


# -- leader choice ---------------------------------------------------------------------
def test_choose_leader_by_centrality_closed_forms():
    path = np.c_[np.arange(5.0), np.zeros(5)]  # a path graph at s = 1.2
    assert choose_leader(path, s=1.2, rule="closeness") == 2
    assert choose_leader(path, s=1.2, rule="eigenvector") == 2
    assert choose_leader(path, s=1.2, rule="degree") == 1  # 1, 2, 3 tie: the lowest
    assert choose_leader(path, s=1.2, rule="last") == 4
    star = np.array([[1.0, 0], [0, 1], [0, 0], [-1, 0], [0, -1]])  # hub at index 2
    for rule in ("degree", "closeness", "eigenvector"):
        assert choose_leader(star, s=1.2, rule=rule) == 2
    a = choose_leader(star, s=1.2, rule="random", rng=np.random.default_rng(9))
    assert a == choose_leader(star, s=1.2, rule="random", rng=np.random.default_rng(9))
    with pytest.raises(ds.ParameterError, match="rule must be one of"):
        choose_leader(star, s=1.2, rule="loudest")


# -- linearisation and controllability --------------------------------------------------
def test_hessian_is_minus_the_jacobian_of_the_control(rest12):
    p = DistancePotential(R, S)
    x = rest12 + np.random.default_rng(0).normal(scale=0.05, size=rest12.shape)
    e = ds.proximity_graph(x, S).edges
    H = swarm_hessian(p, x, e)
    h = 1e-6
    J = np.empty_like(H)
    for c in range(x.size):
        dx = np.zeros(x.size)
        dx[c] = h
        up = swarm_control(p, x + dx.reshape(x.shape), e).ravel()
        dn = swarm_control(p, x - dx.reshape(x.shape), e).ravel()
        J[:, c] = (up - dn) / (2 * h)
    assert np.abs(J + H).max() <= FINITE_DIFF
    np.testing.assert_allclose(H, H.T, atol=EXACT)


def test_hessian_is_a_transpose_a_at_zero_potential():
    x = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2]])  # equilateral, side r
    e = ds.proximity_graph(x, S).edges
    A = normalized_rigidity_matrix(x, e).toarray()
    np.testing.assert_allclose(swarm_hessian(DistancePotential(R, S), x, e), A.T @ A, atol=EXACT)


def _pbh_rank_symmetric(F, G, tol=1e-8):
    """Controllable dimension of a symmetric F: Σ over eigenspaces of rank(Vᵀ G)."""
    w, V = np.linalg.eigh(F)
    total, k = 0, 0
    while k < w.size:
        j = k
        while j + 1 < w.size and abs(w[j + 1] - w[k]) < tol:
            j += 1
        block = V[:, k : j + 1].T @ G
        total += int(np.sum(np.linalg.svd(block, compute_uv=False) > tol))
        k = j + 1
    return total


def test_controllable_subspace_matches_pbh_for_mixed_input(rest12):
    b = _lf("mixed", leader=3)
    F, G = linearize(b, rest12)
    np.testing.assert_allclose(F, F.T, atol=EXACT)
    assert controllable_subspace(F, G).shape[1] == _pbh_rank_symmetric(F, G)


def test_symmetric_configuration_loses_controllability():
    """Leader on a mirror axis (ref. [53]): mirror-antisymmetric modes are uncontrollable."""
    x = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2]])  # leader 2 on the axis
    b = LeaderFollower(r=R, s=S, leader=2, mode="mixed", reference=Step([0.1, 0]))
    F, G = linearize(b, x)
    rank = controllable_subspace(F, G).shape[1]
    assert rank == _pbh_rank_symmetric(F, G)
    x2 = x + np.array([[0.0, 0.0], [0.05, -0.03], [0.0, 0.0]])  # break the symmetry
    F2, G2 = linearize(b, x2)
    assert controllable_subspace(F2, G2).shape[1] > rank


@pytest.mark.parametrize("mode", ["mixed", "stubborn", "feedback"])
def test_rotation_about_the_leader_is_uncontrollable(rest12, mode):
    b = _lf(mode, leader=6)
    c = controllability(b, rest12)
    assert c["rotation_uncontrollable"] and c["rank"] <= c["dimension"] - 1
    F, G = linearize(b, rest12)
    rot = ((rest12 - rest12[6]) @ np.array([[0.0, 1.0], [-1.0, 0.0]])).ravel()
    assert np.abs(rot @ F).max() <= 1e-9 and np.abs(rot @ G).max() <= EXACT
    small = rest12[:5] - rest12[:5].mean(axis=0)
    b5 = _lf(mode, leader=1)
    F5, G5 = linearize(b5, small)
    assert controllable_subspace(F5, G5).shape[1] == kalman_rank(F5, G5)


def test_symmetric_pbh_rank_agrees_with_krylov_and_kalman_on_generic_systems():
    rng = np.random.default_rng(5)
    for n_state, n_in, k_zero in ((6, 1, 0), (8, 2, 0), (7, 1, 2)):
        Q, _ = np.linalg.qr(rng.normal(size=(n_state, n_state)))
        w = rng.uniform(0.5, 3.0, size=n_state)
        B = rng.normal(size=(n_state, n_in))
        if k_zero:  # a repeated eigenvalue: one input cannot reach both of its modes
            w[:k_zero] = 1.0
        K = Q @ np.diag(w) @ Q.T
        want = n_state - (k_zero - n_in if k_zero > n_in else 0)
        assert symmetric_controllable_rank(K, B) == want
        assert controllable_subspace(-K, B).shape[1] == want
        assert kalman_rank(-K, B) == want


def test_stubborn_rank_is_two_plus_the_follower_pair():
    x = np.array([[0.0, 0.0], [1.1, 0.1], [0.4, 0.9], [1.3, 1.2]])  # not an equilibrium
    b = LeaderFollower(r=R, s=S, leader=3, mode="stubborn", reference=Step([0.1, 0]))
    c = controllability(b, x)
    F, G = linearize(b, x)
    assert c["rank"] == kalman_rank(F, G) == controllable_subspace(F, G).shape[1] == 8
    fb = LeaderFollower(r=R, s=S, leader=0, mode="feedback", reference=Step([0.1, 0]))
    at_s = np.array([[0.0, 0.0], [S, 0.0]])  # ψ = 1: the leader's gain is 0
    assert controllability(fb, at_s)["rank"] == 0


# -- sweep tasks and the command line ---------------------------------------------------
@pytest.mark.slow
def test_leader_tasks_return_their_schema_and_replay():
    from distswarm.experiments.tasks import TASKS

    for name, extra in (
        ("critical_speed", {"n": 4, "t_final": 30.0, "rel_tol": 0.2, "compare_centrality": True}),
        ("leader_step", {"n": 4, "t_final": 20.0, "speed": 0.3}),
    ):
        kind = TASKS[name]
        params = {**kind.defaults, **extra}
        row = kind.func(params, 11)
        assert list(row) == list(kind.columns)
        assert row == kind.func(params, 11)  # the seed replays the task
        assert row["status"] == "ok" and row["start_connected"]
    row = TASKS["critical_speed"].func(
        {**TASKS["critical_speed"].defaults, "n": 4, "t_final": 30.0, "rel_tol": 0.2}, 11
    )
    assert 0 < row["critical_speed"] < row["upper"] and row["critical_speed_degree"] is None


def test_cli_run_leader_follower(tmp_path, capsys):
    import json

    from distswarm.cli import main

    out = tmp_path / "lf"
    argv = ["run", "leader-follower", "--mode", "feedback", "--speed", "0.3", "--n", "6"]
    assert main([*argv, "--t-final", "30", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    lm = summary["leader_metrics"]
    assert lm["mode"] == "feedback" and lm["reference"]["velocity"] == [0.3, 0.0]
    res = ds.load(out / "run.nc")
    assert res.n == 6 and (out / "run.png").stat().st_size > 1000
    argv = ["run", "leader-follower", "--reference", "waypoints", "--waypoints", "0,0;1,0;1,1"]
    assert main([*argv, "--speed", "0.1", "--leader", "degree", "--t-final", "25"]) == 0
    assert "stubborn leader" in capsys.readouterr().out
    for bad, msg in (
        (["--leader", "99"], "leader index must be in [0, 11], got index=99"),
        (["--leader", "loudest"], "leader must be an index or one of"),
        (["--speed", "0"], "speed must be > 0, got speed=0"),
        (["--s-over-r", "1.0"], "s_over_r must be > 1, got s_over_r=1.0"),
        (["--n", "1"], "n must be >= 2"),
        (["--reference", "ramp"], "needs ramp_end (--ramp-end"),
        (["--reference", "waypoints", "--waypoints", "a,b"], "waypoints must read"),
    ):
        assert main(["run", "leader-follower", *bad]) == 2
        assert msg in capsys.readouterr().err


def test_discrete_runner_stops_on_disconnect():
    b = _lf("stubborn", Step([2 * (S - R), 0.0]), leader=1)
    res = ds.simulate(b, _pair(), method="discrete", dt=0.01, t_final=10.0, stop_on_disconnect=True)
    assert res.status is Status.DISCONNECTED and not res.connected[-1]
    # Euler on d' = v − (d − r): the split time agrees with the closed form to O(dt)
    assert res.times[-1] == pytest.approx(math.log(2.0), abs=0.02)


def test_feedback_steady_state_against_the_two_agent_closed_form():
    """The leader-step study's steady speed (issue 18): two agents under a feedback leader
    settle at d* = r + v(s − r)/(s − r + v) and move at v(s − r)/(s − r + v); the centroid
    with them. Continued from an unsettled run, as the study does."""
    from distswarm.experiments.tasks import feedback_steady_state

    v = 0.5
    b = _lf("feedback", Step([v, 0.0]), leader=1)
    early = ds.simulate(b, _pair(), t_final=3.0, tol=1e-10)
    assert early.status is Status.FINAL_TIME
    st = feedback_steady_state(b, early, tol=1e-10)
    assert st["steady"] and st["time"] > 3.0
    assert st["speed_ratio"] == pytest.approx((S - R) / (S - R + v), rel=1e-6)
    # a run that has already settled is read as it is
    done = ds.simulate(b, _pair(), t_final=500.0, tol=1e-10)
    assert done.status is Status.CONVERGED
    again = feedback_steady_state(b, done, tol=1e-10)
    assert again["time"] == done.times[-1]
    assert again["speed_ratio"] == pytest.approx(st["speed_ratio"], rel=1e-6)
    # one that ended (final time) already settled to the tolerance: read from its records
    finer = ds.simulate(b, _pair(), t_final=500.0, tol=1e-14)
    assert finer.status is Status.CONVERGED and finer.times[-1] > done.times[-1]
    late = ds.simulate(b, _pair(), t_final=(done.times[-1] + finer.times[-1]) / 2, tol=1e-14)
    assert late.status is Status.FINAL_TIME
    at_end = feedback_steady_state(b, late, tol=1e-10)
    assert at_end["steady"] and at_end["time"] == late.times[-1]
    assert at_end["speed_ratio"] == pytest.approx(st["speed_ratio"], rel=1e-6)
    # a stubborn leader too fast for its follower splits the pair: no steady state
    split = _lf("stubborn", Step([2 * (S - R), 0.0]), leader=1)
    gone = ds.simulate(split, _pair(), t_final=1.0)
    out = feedback_steady_state(split, gone, tol=1e-10, horizon=50.0)
    assert out["steady"] is False and np.isnan(out["speed_ratio"])
    with pytest.raises(ds.ParameterError, match="a step from t = 0"):
        feedback_steady_state(_lf("feedback", Step([v, 0.0], t0=1.0)), early, tol=1e-10)
