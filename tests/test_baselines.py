"""The Ch. 2 baselines against independent references: consensus against the matrix
exponential and NetworkX's Laplacian, Vicsek's step against a naive loop, the flocking
force against a finite-difference gradient of the paper's potential (by quadrature),
the Metropolis-Hastings chain against an eigendecomposition; bad input; files."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import xarray as xr

import distswarm as ds
from distswarm.behaviors import Consensus, FixedGraphConsensus
from distswarm.behaviors.flocking import Flocking, bump, sigma_norm
from distswarm.behaviors.guidance import (
    GuidanceChain,
    grid_proposal,
    grid_target,
    keep_out_mask,
    metropolis_hastings,
)
from distswarm.behaviors.vicsek import order_parameter, vicsek_mean_reference, vicsek_step
from distswarm.errors import ParameterError
from distswarm.graphs.proximity import proximity_edges
from distswarm.params import ConsensusParams, FlockingParams, GuidanceParams, VicsekParams
from distswarm.sim.baselines import (
    BaselineRun,
    run_consensus,
    run_flocking,
    run_guidance,
    run_vicsek,
)

# -- consensus ----------------------------------------------------------------------------


def _start(n=10, seed=3):
    return ds.random_connected(n, r=1.0, s=1.2, rng=np.random.default_rng(seed))


def test_consensus_field_is_minus_networkx_laplacian_times_x():
    x = _start(15)
    e = proximity_edges(x, 1.2)
    g = nx.Graph()
    g.add_nodes_from(range(15))
    g.add_edges_from(e.tolist())
    L = nx.laplacian_matrix(g, nodelist=range(15)).toarray()
    np.testing.assert_allclose(Consensus(s=1.2).control(x), -L @ x, atol=1e-13)
    # coincident agents are no singularity of consensus
    y = np.vstack([x, x[:1]])
    assert np.all(np.isfinite(Consensus(s=1.2).control(y)))


def test_fixed_graph_consensus_equals_the_matrix_exponential():
    res = run_consensus(ConsensusParams(n=10, graph="fixed", t_final=8.0, tol=1e-12), seed=3)
    x0 = res.positions[0]
    L = FixedGraphConsensus(s=1.2, edges=proximity_edges(x0, 1.2)).laplacian(x0)
    for k in range(0, res.times.size, 20):
        want = scipy.linalg.expm(-L * res.times[k]) @ x0
        np.testing.assert_allclose(res.positions[k], want, atol=1e-7)
    assert res.system == "consensus"


def test_fixed_graph_keeps_its_edges_where_the_s_disk_graph_would_switch():
    # two agents at 1.0 with s = 1.2 on a fixed graph; a third far away stays alone
    x0 = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]])
    b = FixedGraphConsensus(s=1.2, edges=[[0, 2]])
    with pytest.warns(ds.sim.DisconnectedStartWarning):  # agent 1 has no edge
        res = ds.simulate(b, x0, t_final=30.0, tol=1e-9)
    np.testing.assert_allclose(res.positions[-1][0], res.positions[-1][2], atol=1e-8)
    np.testing.assert_allclose(res.positions[-1][1], x0[1])  # no edge: never moves
    assert not res.events_of("edge_born") and not res.events_of("edge_lost")


@pytest.mark.parametrize("graph", ["s-disk", "fixed"])
def test_consensus_claims_can_fail_when_the_law_is_changed(graph, monkeypatch):
    from distswarm.scenarios.baselines import baseline_claims

    res = run_consensus(ConsensusParams(graph=graph), seed=0)
    assert all(c.holds for c in baseline_claims(res)[:2])

    # a mutation: one-sided weights (i moves to j, j does not move to i) move the average
    def lopsided(self, x, edges, t=0.0):
        u = np.zeros_like(x)
        np.add.at(u, edges[:, 0], x[edges[:, 1]] - x[edges[:, 0]])
        return u

    monkeypatch.setattr(Consensus, "field", lopsided)
    bad = run_consensus(ConsensusParams(graph=graph), seed=0)
    assert not baseline_claims(bad)[0].holds


# -- Vicsek -------------------------------------------------------------------------------


def _naive_mean(x, th, box, R):
    out = []
    for i in range(len(x)):
        sx = sy = 0.0
        for j in range(len(x)):
            dx = (x[j][0] - x[i][0] + box / 2) % box - box / 2
            dy = (x[j][1] - x[i][1] + box / 2) % box - box / 2
            if dx * dx + dy * dy <= R * R:
                sx += math.cos(th[j])
                sy += math.sin(th[j])
        out.append(math.atan2(sy, sx))
    return np.array(out)


def _wrapdiff(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@pytest.mark.parametrize("n, box", [(12, 1.7), (40, 3.2), (150, 6.0), (600, 12.5)])
def test_vicsek_step_against_a_naive_loop(n, box):
    rng = np.random.default_rng(n)
    x = rng.uniform(0, box, size=(n, 2))
    x[:5] = [[0.01, 0.02], [box - 0.01, 0.03], [0.02, box - 0.02], [box / 2, 0.0], [0.0, 0.0]]
    th = rng.uniform(-np.pi, np.pi, n)
    want = _naive_mean(x.tolist(), th.tolist(), box, 1.0)
    assert _wrapdiff(vicsek_mean_reference(x, th, box, 1.0), want).max() < 1e-12
    for backend in ("numba", "reference"):
        x1, t1 = vicsek_step(
            x,
            th,
            box=box,
            radius=1.0,
            speed=0.03,
            eta=0.0,
            rng=np.random.default_rng(0),
            backend=backend,
        )
        assert _wrapdiff(t1, want).max() < 1e-12
        moved = (x + 0.03 * np.column_stack([np.cos(th), np.sin(th)])) % box
        np.testing.assert_allclose(x1, moved, atol=1e-12)
        assert np.all((x1 >= 0) & (x1 < box))


def test_vicsek_noise_is_uniform_of_width_eta():
    n, box = 2000, 40.0  # sparse: most particles alone, their mean heading is their own
    x = np.random.default_rng(1).uniform(0, box, size=(n, 2))
    th = np.zeros(n)
    _, t1 = vicsek_step(
        x, th, box=box, radius=0.01, speed=0.0, eta=1.0, rng=np.random.default_rng(2)
    )
    assert t1.min() >= -0.5 and t1.max() <= 0.5
    assert abs(t1.std() - 1.0 / math.sqrt(12)) < 0.02


def test_vicsek_order_parameter_and_its_limits():
    assert order_parameter(np.full(50, 0.3)) == pytest.approx(1.0)
    assert order_parameter(np.array([0.0, np.pi])) == pytest.approx(0.0, abs=1e-15)
    low = run_vicsek(VicsekParams(n=100, eta=0.1, steps=300), seed=0)
    high = run_vicsek(VicsekParams(n=100, eta=2 * math.pi, steps=300), seed=0)
    assert low.series["order"][-1] > 0.95
    assert high.series["order"][-20:].mean() < 0.3
    same = run_vicsek(VicsekParams(n=100, eta=1.0, steps=50, backend="reference"), seed=4)
    fast = run_vicsek(VicsekParams(n=100, eta=1.0, steps=50, backend="numba"), seed=4)
    np.testing.assert_allclose(same.series["order"], fast.series["order"], atol=1e-9)


def test_vicsek_exponent_recovers_a_known_power_law():
    from distswarm.scenarios.baselines import vicsek_exponent

    eta = np.linspace(0.2, 4.0, 20)
    va = 0.9 * (1 - eta / 4.3) ** 0.45
    fit = vicsek_exponent(eta, va)
    assert fit["beta"] == pytest.approx(0.45, abs=1e-3)
    assert fit["eta_c"] == pytest.approx(4.3, abs=1e-2)


# -- flocking -----------------------------------------------------------------------------


def _law(**kw):
    return Flocking.from_params(FlockingParams(**kw))


def test_flocking_gradient_term_is_minus_the_gradient_of_the_paper_potential():
    f = _law(d=1.0, gamma=False)
    rng = np.random.default_rng(0)
    q = rng.uniform(0, 2.0, size=(7, 2))
    p = np.zeros_like(q)

    def psi(z):  # ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds, by quadrature
        return scipy.integrate.quad(lambda s: float(f.phi_alpha(s)), f.d_alpha, z, limit=200)[0]

    def V(qq):
        tot = 0.0
        for i in range(len(qq)):
            for j in range(len(qq)):
                if i != j and np.linalg.norm(qq[j] - qq[i]) < f.r:
                    tot += 0.5 * psi(float(sigma_norm(qq[j] - qq[i], f.epsilon)))
                elif i != j:
                    tot += 0.5 * psi(f.r_alpha)  # constant beyond r: φ_α = 0 past r_α
        return tot

    u = f.control_reference(q, p)
    h = 1e-5
    for i in range(3):
        for c in range(2):
            e = np.zeros_like(q)
            e[i, c] = h
            grad = (V(q + e) - V(q - e)) / (2 * h)
            assert u[i, c] == pytest.approx(-grad, abs=1e-6)


def test_flocking_alignment_term_and_compiled_path():
    f = _law(d=7.0, gamma=True)
    rng = np.random.default_rng(5)
    q = rng.normal(scale=8.0, size=(40, 2))
    p = rng.uniform(-2, -1, size=(40, 2))
    g = (np.zeros(2), np.array([1.0, 0.0]))
    ref = f.control_reference(q, p, g)
    np.testing.assert_allclose(f.control(q, p, g), ref, atol=1e-12)
    # the velocity-dependent part: Σ_j a_ij (p_j − p_i) − c2 (p_i − p_r), by a loop
    dp = rng.normal(size=p.shape)
    diff = f.control_reference(q, p + dp, g) - ref
    want = np.zeros_like(q)
    for i in range(40):
        for j in range(40):
            dist = np.linalg.norm(q[j] - q[i])
            if i != j and dist < f.r:
                a = float(bump(sigma_norm(q[j] - q[i], f.epsilon) / f.r_alpha, f.h))
                want[i] += a * (dp[j] - dp[i])
    want -= f.c2 * dp
    np.testing.assert_allclose(diff, want, atol=1e-10)


def test_flocking_algorithm2_reaches_a_flock():
    res = run_flocking(FlockingParams(n=20, t_final=40.0), seed=1)
    s = res.series
    assert s["deviation_energy"][-1] < 0.2 * s["deviation_energy"][0]
    assert s["velocity_mismatch"][-1] < 1e-6 * s["velocity_mismatch"][0]
    assert s["connectivity"][-1] == 1.0


# -- guidance -----------------------------------------------------------------------------


@pytest.mark.parametrize("keep", ["none", "wall"])
@pytest.mark.parametrize("target", ["ring", "blob", "uniform"])
def test_mh_chain_against_its_eigendecomposition(keep, target):
    mask = keep_out_mask(8, 9, keep)
    pi = grid_target(8, 9, target, mask)
    M = metropolis_hastings(pi, grid_proposal(8, 9, mask, 0.1), mask)
    sup = pi > 0
    w, v = np.linalg.eig(M[np.ix_(sup, sup)])
    k = int(np.argmin(np.abs(w - 1)))
    stat = np.real(v[:, k])
    stat /= stat.sum()
    np.testing.assert_allclose(stat, pi[sup], atol=1e-10)
    assert np.abs(M @ pi - pi).max() <= 1e-12
    flow = M * pi[None]
    assert np.abs(flow - flow.T).max() <= 1e-12
    assert M.min() >= 0 and np.abs(M.sum(axis=0) - 1).max() < 1e-12
    assert sorted(np.abs(w))[-2] < 1 - 1e-6  # one class: λ = 1 is simple


def test_agents_sample_the_chain_columns():
    mask = keep_out_mask(5, 5, "none")
    pi = grid_target(5, 5, "blob", mask)
    M = metropolis_hastings(pi, grid_proposal(5, 5, mask), mask)
    ch = GuidanceChain(M)
    N = 200_000
    nxt = ch.step(np.full(N, 12), rng=np.random.default_rng(0))
    freq = np.bincount(nxt, minlength=25) / N
    se = np.sqrt(M[:, 12] * (1 - M[:, 12]) / N)
    assert np.all(np.abs(freq - M[:, 12]) <= 5 * se + 1e-12)


def test_guidance_self_heals_and_follows_the_density():
    res = run_guidance(GuidanceParams(agents=20_000, steps=300, remove_at=150), seed=2)
    d, pred = res.series["distance"], res.series["predicted"]
    assert d[150] > 0.3  # the removal moved the histogram away from π
    assert d[-1] < 0.1
    assert np.abs(d - pred).max() < 0.05


# -- bad input ----------------------------------------------------------------------------


def test_bad_input_names_the_value():
    with pytest.raises(ParameterError, match=r"eta must be <= 6.28319, got eta=7"):
        VicsekParams(eta=7.0)
    with pytest.raises(ParameterError, match=r"eta must be >= 0, got eta=-0.1"):
        VicsekParams(eta=-0.1)
    with pytest.raises(ParameterError, match=r"eta must be in \[0, 2 pi\].*eta=7"):
        vicsek_step(
            np.zeros((2, 2)),
            np.zeros(2),
            box=1.0,
            radius=0.5,
            speed=0.1,
            eta=7.0,
            rng=np.random.default_rng(0),
        )
    with pytest.raises(ParameterError, match=r"d must be > 0, got d=0"):
        FlockingParams(d=0.0)
    with pytest.raises(ParameterError, match=r"h must be < 1, got h=1"):
        FlockingParams(h=1.0)
    with pytest.raises(ParameterError, match=r"h must be in \(0, 1\), got h=0"):
        Flocking(d=1, r=1.2, epsilon=0.1, a=5, b=5, h=0.0, gamma=False, c1=1, c2=1)
    mask = keep_out_mask(4, 4, "none")
    K = grid_proposal(4, 4, mask)
    with pytest.raises(ParameterError, match=r"pi must sum to 1, got sum\(pi\)=2"):
        metropolis_hastings(np.full(16, 2 / 16), K)
    with pytest.raises(ParameterError, match=r"non-negative"):
        metropolis_hastings(np.r_[-0.1, np.full(15, 1.1 / 15)], K)
    wall = keep_out_mask(4, 4, "wall")
    with pytest.raises(ParameterError, match=r"mass on keep-out bin"):
        metropolis_hastings(np.full(16, 1 / 16), grid_proposal(4, 4, wall), wall)
    # a column of keep-out bins from top to bottom splits the grid: π unreachable
    cut = np.zeros(16, dtype=bool)
    cut[[1, 5, 9, 13]] = True
    pi = np.where(cut, 0.0, 1.0)
    with pytest.raises(ParameterError, match=r"unreachable.*2 classes"):
        metropolis_hastings(pi / pi.sum(), grid_proposal(4, 4, cut))


# -- files and the command line -----------------------------------------------------------


def test_baseline_files_load_back_with_distswarm_and_xarray(tmp_path):
    for res in (
        run_vicsek(VicsekParams(n=50, steps=30), seed=1),
        run_flocking(FlockingParams(n=8, t_final=1.0), seed=1),
        run_guidance(GuidanceParams(agents=100, steps=20), seed=1),
    ):
        path = res.save(tmp_path / f"{res.system}.nc")
        back = ds.load(path)
        assert isinstance(back, BaselineRun) and back.params == res.params
        for k, v in res.series.items():
            np.testing.assert_array_equal(back.series[k], v)
        with xr.open_dataset(path) as dsx:
            assert dsx.attrs["system"] == res.system
            assert dsx.attrs["format"] == "distswarm-baseline/2"
            assert dsx.sizes["time"] == res.times.size


def test_cli_runs_each_baseline(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "distswarm", "run", *args],
            capture_output=True,
            text=True,
            cwd=tmp_path,
        )

    out = run("vicsek", "--n", "60", "--steps", "40", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["system"] == "vicsek" and 0 <= summary["metrics"]["order_final"] <= 1
    out = run("guidance", "--agents", "500", "--steps", "30", "--out", "g", "--no-figures")
    assert out.returncode == 0, out.stderr
    assert isinstance(ds.load(tmp_path / "g" / "run.nc"), BaselineRun)
    out = run("consensus", "--graph", "fixed", "--t-final", "5", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["system"] == "consensus"
    out = run("vicsek", "--eta", "9")
    assert out.returncode == 2 and "eta must be <= 6.28319, got eta=9" in out.stderr


# -- guidance without a position fix, and the comparison study ---------------------------


def test_track_guidance_filter_localizes_when_told_the_true_occupancy():
    from distswarm.params import TrackGuidanceParams
    from distswarm.sim.baselines import run_track_guidance

    # with the swarm's true occupancy and no slip, the filters find every agent's cell
    # (a shift of the prediction the wrong way, or a wrong emission, would not), and
    # the PMAP-driven swarm then reaches π as the true-cell one does
    res = run_track_guidance(TrackGuidanceParams(agents=200, slip=0.0, occupancy="swarm"), seed=1)
    s = res.series
    assert s["accuracy"][-100:].mean() > 0.95
    assert abs(s["distance"][-100:].mean() - s["distance_true_cell"][-100:].mean()) < 0.03
    # the true-cell run is at its 1/√N floor
    assert s["distance_true_cell"][-100:].mean() < 1.5 * s["floor"][0]


def test_comparison_run_measures_what_each_law_does():
    from distswarm.params import ComparisonParams
    from distswarm.sim.baselines import comparison_run

    rows = {
        m: comparison_run(ComparisonParams(n=12, method=m, t_final=40.0), seed=0)
        for m in ("aggregation", "consensus", "flocking-gamma")
    }
    agg, con = rows["aggregation"], rows["consensus"]
    assert agg["collisions"] == 0 and agg["connected_kept"] and agg["min_distance"] > 0.05
    assert con["collisions"] > 0 and con["min_distance"] < 0.05
    assert con["deviation"] > 10 * agg["deviation"]  # collapsed: far from the lattice
    assert rows["flocking-gamma"]["sensing"].startswith("relative positions and velocities")
    assert agg["sensing"] == "relative positions"


@pytest.mark.parametrize(
    "name, params",
    [
        ("consensus", {"n": 6, "t_final": 10.0}),
        ("vicsek", {"n": 30, "steps": 20}),
        ("flocking", {"n": 6, "t_final": 1.0}),
        ("guidance", {"agents": 200, "steps": 20}),
        ("track-guidance", {"agents": 20, "steps": 20}),
        ("comparison", {"n": 6, "t_final": 5.0, "method": "flocking-gamma"}),
    ],
)
def test_each_baseline_sweep_task_returns_its_schema_and_replays(name, params):
    from distswarm.experiments.tasks import TASKS

    kind = TASKS[name]
    row = kind.func({**kind.defaults, **params}, 7)
    assert list(row) == list(kind.schema)
    again = kind.func({**kind.defaults, **params}, 7)
    assert row == again  # a task is a function of its parameters and seed


# -- after review: the edges of each property ---------------------------------------------


def test_vicsek_counts_neighbours_at_exactly_r_inside_and_across_the_wrap():
    box = 10.0
    for a, b in (((2.0, 5.0), (3.0, 5.0)), ((0.25, 5.0), (9.25, 5.0)), ((5.0, 0.5), (5.0, 9.5))):
        x = np.array([a, b])
        th = np.array([0.0, np.pi / 2])
        for backend in ("numba", "reference"):
            _, t1 = vicsek_step(
                x,
                th,
                box=box,
                radius=1.0,
                speed=0.0,
                eta=0.0,
                rng=np.random.default_rng(0),
                backend=backend,
            )
            np.testing.assert_allclose(t1, [np.pi / 4, np.pi / 4], atol=1e-15)


def test_vicsek_refuses_positions_outside_the_box():
    with pytest.raises(ParameterError, match=r"positions must lie in the box \[0, 8\)"):
        vicsek_step(
            np.array([[12.0, 1.0], [4.0, 1.0]]),
            np.zeros(2),
            box=8.0,
            radius=1.0,
            speed=0.1,
            eta=0.0,
            rng=np.random.default_rng(0),
        )


def test_a_behaviour_overriding_edges_alike_still_switches_in_continuous_time():
    class SameGraph(Consensus):
        def edges(self, x):
            return super().edges(x)

    x0 = _start(12, seed=0)
    a = ds.simulate(Consensus(s=1.2), x0, t_final=3.0)
    b = ds.simulate(SameGraph(s=1.2), x0, t_final=3.0)
    assert len(b.events_of("edge_born")) == len(a.events_of("edge_born")) > 0
    np.testing.assert_array_equal(a.final_edges, b.final_edges)


def test_phi_with_a_below_b():
    f = _law(d=1.0, a=2.0, b=5.0, gamma=False)
    assert abs(float(f.phi(0.0))) < 1e-12  # c makes φ(0) = 0
    assert float(f.phi(1e8)) == pytest.approx(2.0, rel=1e-6)  # → a
    assert float(f.phi(-1e8)) == pytest.approx(-5.0, rel=1e-6)  # → −b
    rng = np.random.default_rng(3)
    q = rng.uniform(0, 2.0, size=(8, 2))
    p = rng.normal(size=(8, 2))
    np.testing.assert_allclose(f.control(q, p), f.control_reference(q, p), atol=1e-12)


def test_mh_refuses_zero_mass_bins_that_trap_agents_or_proposals_into_keep_out():
    K = np.eye(3)
    K[:, 0] = K[:, 1] = [0.5, 0.5, 0.0]
    with pytest.raises(ParameterError, match=r"unreachable from bin 2"):
        metropolis_hastings([0.5, 0.5, 0.0], K)
    K = np.zeros((4, 4))
    K[:, 0] = K[:, 1] = [0.5, 0.5, 0.0, 0.0]
    K[:, 2] = [0.5, 0.0, 0.0, 0.5]
    K[3, 3] = 1.0
    with pytest.raises(ParameterError, match=r"proposes keep-out bin 3 from bin 2"):
        metropolis_hastings([0.5, 0.5, 0.0, 0.0], K, [False, False, False, True])
    K = grid_proposal(3, 3)
    K[0, 0] = np.nan
    with pytest.raises(ParameterError, match=r"column-stochastic"):
        metropolis_hastings(np.full(9, 1 / 9), K)
    with pytest.raises(ParameterError, match=r"bins must be in \[0, 8\], got bins in \[-1"):
        GuidanceChain(metropolis_hastings(np.full(9, 1 / 9), grid_proposal(3, 3))).step(
            [-1], rng=np.random.default_rng(0)
        )


def test_consensus_collapse_claim_is_not_vacuous_for_lone_agents():
    from distswarm.scenarios.baselines import baseline_claims

    x0 = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [6.0, 0.0]])  # no edges at s = 1.2
    with pytest.warns(ds.sim.DisconnectedStartWarning):
        res = run_consensus(ConsensusParams(n=4, t_final=5.0), x0=x0)
    collapse = next(c for c in baseline_claims(res) if "collapse" in c.claim)
    assert not collapse.holds


def test_flocking_velocity_claim_from_rest():
    from distswarm.scenarios.baselines import baseline_claims

    # Algorithm 2 from rest: the mismatch starts at 0, grows, and falls back
    res = run_flocking(FlockingParams(n=10, d=1.0, start="connected", t_final=40.0), seed=1)
    k = res.series["velocity_mismatch"]
    assert k[0] == 0.0 and k.max() > 1e-3 and k[-1] < 1e-9 * k.max()
    match = next(c for c in baseline_claims(res) if c.claim == "the velocities match")
    assert match.holds
