"""The compiled cell-list kernels against the NumPy/SciPy reference (issue 7)."""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components

import distswarm as ds
from distswarm import Aggregation, simulate
from distswarm import _kernels as kernels
from distswarm.errors import CoincidentAgentsError, ParameterError
from distswarm.graphs.proximity import _kdtree_edges, proximity_edges
from distswarm.initial import lattice
from distswarm.potentials import DistancePotential, edge_energy, swarm_control
from distswarm.sim.large import load_large, simulate_large, uniform_start
from distswarm.sim.runner import DisconnectedStartWarning


def _swarms():
    rng = np.random.default_rng(7)
    out = {
        "uniform-1e3": (rng.uniform(0, 20, (1000, 2)), 1.0),
        "uniform-1e5": (uniform_start(100_000, s=1.0, rng=1), 1.0),
        "clusters-far-apart": (
            np.concatenate(
                [rng.normal(c, 0.5, (400, 2)) for c in ([0, 0], [1e5, -3e4], [-7e6, 2e6])]
            ),
            0.3,
        ),
        "one-tight-cluster": (rng.normal(0, 1e-3, (300, 2)), 1.0),
        "triangular-lattice": (lattice(5000, spacing=0.7, kind="triangular"), 0.7 * 1.5),
        "square-lattice-ties": (lattice(5000, spacing=1.0, kind="square"), 1.0),
        "line": (np.column_stack([np.arange(3000) * 0.9, np.zeros(3000)]), 1.0),
        "negative-large-coordinates": (rng.uniform(-1e9, -1e9 + 50, (2000, 2)), 1.0),
    }
    return out


SWARMS = _swarms()


@pytest.mark.parametrize("name", list(SWARMS))
def test_cell_edges_equal_the_kdtree(name):
    x, s = SWARMS[name]
    a = kernels.cell_edges(x, s)
    b = _kdtree_edges(x, s)
    assert a.dtype == np.int64 and a.shape == b.shape
    np.testing.assert_array_equal(a, b)


def test_sparse_spread_uses_the_hash_table_and_little_memory():
    x, s = SWARMS["clusters-far-apart"]
    g = kernels.build_grid(x, s)
    assert not g.dense  # the box is ~10^15 cells: hashed, 2^k >= 2n buckets
    assert g.buckets < 4 * x.shape[0] + 64


def test_too_spread_falls_back_to_the_kdtree():
    # small swarms test all pairs (no grid, so no span limit); larger ones need the grid
    x = np.array([[0.0, 0.0], [0.5, 0.0], [1e12, 0.0], [1e12 + 0.5, 0.0]])
    assert kernels.build_grid(x, 1.0) is None
    np.testing.assert_array_equal(kernels.cell_edges(x, 1.0), [[0, 1], [2, 3]])
    k = kernels.PAIRS_MAX + 1  # pairs (2i, 2i + 1), 0.5 apart, the pairs 1e12 apart
    x = np.zeros((2 * k, 2))
    x[0::2, 0] = x[1::2, 0] = np.arange(k) * 1e12
    x[1::2, 0] += 0.5
    assert kernels.build_grid(x, 1.0) is None
    with pytest.raises(kernels.GridSpanError, match="too spread for cells"):
        kernels.cell_edges(x, 1.0)
    pairs = np.column_stack([np.arange(0, 2 * k, 2), np.arange(1, 2 * k, 2)])
    np.testing.assert_array_equal(proximity_edges(x, 1.0), pairs)


@pytest.mark.parametrize("n", [kernels.PAIRS_MAX, kernels.PAIRS_MAX + 1])
def test_both_sides_of_the_all_pairs_threshold(n):
    """All pairs up to PAIRS_MAX agents, cells above: the same edges as the k-d tree on a
    lattice with pairs at exactly s (ties), a tight cluster and a uniform swarm."""
    rng = np.random.default_rng(n)
    cases = [
        (lattice(n, spacing=1.0, kind="square"), 1.0),
        (lattice(n, spacing=0.7, kind="triangular"), 0.7),
        (rng.normal(0, 1e-3, (n, 2)), 1.0),
        (rng.uniform(0, 10, (n, 2)), 1.3),
    ]
    for x, s in cases:
        assert x.shape[0] == n
        np.testing.assert_array_equal(kernels.cell_edges(x, s), _kdtree_edges(x, s))


@pytest.mark.parametrize("name", list(SWARMS))
def test_compiled_field_equals_the_reference(name):
    x, s = SWARMS[name]
    if name == "one-tight-cluster":
        x = x[:60]
    r = 0.7 * s
    pot = DistancePotential(r, s)
    with kernels.use_backend("reference"):
        e = proximity_edges(x, s)
        u_ref = swarm_control(pot, x, e)
    u = swarm_control(pot, x, e)
    scale = max(1.0, float(np.abs(u_ref).max()))
    assert np.abs(u - u_ref).max() <= 1e-12 * scale
    uf, deg, energy, dmin = kernels.fused_field(x, s, r)
    assert np.abs(uf - u_ref).max() <= 1e-12 * scale
    np.testing.assert_array_equal(deg, np.bincount(e.ravel(), minlength=x.shape[0]))
    assert energy.sum() == pytest.approx(edge_energy(pot, x, e), rel=1e-12, abs=1e-12)
    if e.shape[0]:
        d = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1)
        assert dmin.min() == pytest.approx(d.min(), rel=1e-12)


def _reference_step(x, s, r, dt):
    with kernels.use_backend("reference"):
        return x + dt * swarm_control(DistancePotential(r, s), x, proximity_edges(x, s))


@pytest.mark.parametrize("name", ["uniform-1e3", "uniform-1e5", "triangular-lattice", "line"])
def test_cell_ordered_fast_path_equals_the_reference(name):
    x, s = SWARMS[name]
    r = 0.7 * s
    n = x.shape[0]
    sw = kernels.CellSwarm(x, s, r)
    g = sw.sort()
    assert g.dense
    # the state moved into cell order: a stable sort by bucket (against NumPy's), the order
    # build_grid gives
    c = np.floor((x - x.min(axis=0)) / g.cell).astype(np.int64)
    keys = c[:, 0] * g.ny + c[:, 1]
    np.testing.assert_array_equal(sw.ids, np.argsort(keys, kind="stable"))
    np.testing.assert_array_equal(g.start, np.searchsorted(np.sort(keys), np.arange(g.buckets + 1)))
    np.testing.assert_array_equal(sw.ids, kernels.build_grid(x, s).order)
    np.testing.assert_array_equal(sw.x, x[sw.ids])
    np.testing.assert_array_equal(sw.positions(), x)
    xs = sw.x
    np.testing.assert_array_equal(kernels.build_grid(xs, s).order, np.arange(n))  # sorted
    pot = DistancePotential(r, s)
    with kernels.use_backend("reference"):
        e = proximity_edges(xs, s)
        u_ref = swarm_control(pot, xs, e)
    u, deg, energy, dmin = kernels.fused_field(xs, s, r, g, in_cell_order=True)
    assert np.abs(u - u_ref).max() <= 1e-12 * max(1.0, float(np.abs(u_ref).max()))
    np.testing.assert_array_equal(deg, np.bincount(e.ravel(), minlength=n))
    assert energy.sum() == pytest.approx(edge_energy(pot, xs, e), rel=1e-12)
    d = np.linalg.norm(xs[e[:, 0]] - xs[e[:, 1]], axis=1)
    assert dmin.min() == pytest.approx(d.min(), rel=1e-12)
    # the Euler kernel, three steps (each re-sorts), against the reference in the original order
    ref = x
    for _ in range(3):
        sw.step(0.05)
        ref = _reference_step(ref, s, r, 0.05)
        assert sw.finite and not sw.sorted
        assert np.abs(sw.positions() - ref).max() <= 1e-12 * max(1.0, float(np.abs(ref).max()))
    # the bounds the kernel returned are the new box
    np.testing.assert_array_equal(sw.lo, sw.positions().min(axis=0))
    np.testing.assert_array_equal(sw.hi, sw.positions().max(axis=0))
    bad = np.array([[0.0, 0.0], [0.0, 0.0], [0.5, 0.0]])
    gb = kernels.build_grid(bad, 1.0)
    with pytest.raises(CoincidentAgentsError):
        kernels.fused_field(
            bad[gb.order], 1.0, 0.5, kernels.build_grid(bad[gb.order], 1.0), in_cell_order=True
        )
    with pytest.raises(CoincidentAgentsError):
        kernels.CellSwarm(bad, 1.0, 0.5).field()


@pytest.mark.parametrize("name", ["crowded-cell", "clusters-far-apart", "far-negative"])
def test_cell_swarm_steps_crowded_and_hashed_grids(name):
    # 1,500 agents in one cell: more candidates than the kernel's buffer holds, read in
    # place; clusters 10^7 apart: the hashed grid and the general kernel
    x, s = {
        "crowded-cell": (np.random.default_rng(4).normal(0, 1e-2, (1500, 2)), 1.0),
        "clusters-far-apart": SWARMS["clusters-far-apart"],
        "far-negative": SWARMS["negative-large-coordinates"],
    }[name]
    assert name != "crowded-cell" or x.shape[0] > kernels._CAP
    r = 0.7 * s
    sw = kernels.CellSwarm(x, s, r)
    ref = x
    for _ in range(2):
        sw.step(1e-4)
        ref = _reference_step(ref, s, r, 1e-4)
    scale = max(1.0, float(np.abs(ref).max()))
    assert np.abs(sw.positions() - ref).max() <= 1e-12 * scale
    assert sw.grid.dense == (name != "clusters-far-apart")
    # the statistics kernel on the same grid
    pot = DistancePotential(r, s)
    u, deg, energy, dmin = sw.field()
    xs = sw.x
    with kernels.use_backend("reference"):
        e = proximity_edges(xs, s)
        u_ref = swarm_control(pot, xs, e)
    assert np.abs(u - u_ref).max() <= 1e-12 * max(1.0, float(np.abs(u_ref).max()))
    np.testing.assert_array_equal(deg, np.bincount(e.ravel(), minlength=x.shape[0]))
    assert energy.sum() == pytest.approx(edge_energy(pot, xs, e), rel=1e-12)
    d = np.linalg.norm(xs[e[:, 0]] - xs[e[:, 1]], axis=1)
    nearest = np.full(x.shape[0], np.inf)
    np.minimum.at(nearest, e.ravel(), np.repeat(d, 2))
    near = np.isfinite(nearest)  # none within s: inf (dense) or a candidate beyond s (hashed)
    np.testing.assert_allclose(dmin[near], nearest[near], rtol=1e-12)
    assert (dmin[~near] > s).all()


def test_cell_swarm_flags_a_non_finite_step_and_a_spread_swarm():
    x = uniform_start(2000, s=1.0, rng=3)
    sw = kernels.CellSwarm(x, 1.0, 50.0)  # |u| > 1 for every agent with a neighbour
    sw.step(1e308)  # overflows
    assert not sw.finite
    far = np.array([[0.0, 0.0], [0.5, 0.0], [1e12, 0.0], [1e12 + 0.5, 0.0]])
    sw = kernels.CellSwarm(far, 1.0, 0.7)
    assert sw.sort() is None
    with pytest.raises(ParameterError, match="span more than"):
        sw.step(0.1)


def test_small_and_degenerate_swarms():
    for n in (0, 1):
        x = np.zeros((n, 2))
        assert kernels.cell_edges(x, 1.0).shape == (0, 2)
    np.testing.assert_array_equal(kernels.cell_edges(np.array([[0.0, 0], [1, 0]]), 1.0), [[0, 1]])
    assert kernels.cell_edges(np.array([[0.0, 0], [1, 0]]), 0.999).shape == (0, 2)
    # coincident agents: an edge (distance 0 <= s), and the field refuses like the reference
    x = np.array([[0.0, 0.0], [0.0, 0.0], [0.5, 0.0]])
    e = kernels.cell_edges(x, 1.0)
    np.testing.assert_array_equal(e, [[0, 1], [0, 2], [1, 2]])
    with pytest.raises(CoincidentAgentsError, match="agents 0 and 1"):
        swarm_control(DistancePotential(0.5, 1.0), x, e)
    with pytest.raises(CoincidentAgentsError):
        kernels.fused_field(x, 1.0, 0.5)


def test_dense_graph_is_refused_with_its_memory():
    x = np.random.default_rng(0).normal(0, 0.01, (3000, 2))  # ~4.5e6 edges, all within s
    with pytest.raises(kernels.DenseGraphError, match=r"at least m=\d+ edges.*GiB.*max_edges"):
        kernels.cell_edges(x, 1.0, max_edges=10_000)
    # near the limit: counted exactly, then refused with the exact count
    y = uniform_start(5000, s=1.0, mean_degree=6.0, rng=2)
    m = _kdtree_edges(y, 1.0).shape[0]
    with pytest.raises(kernels.DenseGraphError, match=f"has m={m} edges"):
        kernels.cell_edges(y, 1.0, max_edges=m - 1)
    assert kernels.cell_edges(y, 1.0, max_edges=m).shape == (m, 2)


def test_backend_switch_and_bad_name():
    x, s = SWARMS["uniform-1e3"]
    assert kernels.backend() == "numba"
    with kernels.use_backend("reference"):
        assert kernels.backend() == "reference"
        b = proximity_edges(x, s)
    np.testing.assert_array_equal(proximity_edges(x, s), b)
    with pytest.raises(ParameterError, match="backend"):
        with kernels.use_backend("cuda"):
            pass


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(0, 400),  # both sides of kernels.PAIRS_MAX
    spread=st.sampled_from([0.5, 3.0, 50.0, 1e7]),
    s=st.floats(0.05, 5.0),
    seed=st.integers(0, 2**31),
)
def test_property_edges_equal(n, spread, s, seed):
    x = np.random.default_rng(seed).uniform(-spread, spread, (n, 2))
    ref = _kdtree_edges(x, s)
    try:
        np.testing.assert_array_equal(kernels.cell_edges(x, s), ref)
    except kernels.GridSpanError:  # only where no grid fits, and then graphs falls back
        assert kernels.build_grid(x, s) is None
    np.testing.assert_array_equal(proximity_edges(x, s), ref)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 400),
    spread=st.sampled_from([0.3, 3.0, 30.0, 1e7]),
    s=st.floats(0.2, 3.0),
    seed=st.integers(0, 2**31),
)
def test_property_cell_swarm_step_equals_the_reference(n, spread, s, seed):
    # dense and hashed grids, crowded and empty cells; the statistics on the sorted state
    x = np.random.default_rng(seed).uniform(-spread, spread, (n, 2))
    r, dt = 0.7 * s, 1e-3
    sw = kernels.CellSwarm(x, s, r)
    u, deg, energy, _ = sw.field()
    xs = sw.x
    pot = DistancePotential(r, s)
    with kernels.use_backend("reference"):
        e = proximity_edges(xs, s)
        u_ref = swarm_control(pot, xs, e)
    assert np.abs(u - u_ref).max() <= 1e-12 * max(1.0, float(np.abs(u_ref).max()))
    np.testing.assert_array_equal(deg, np.bincount(e.ravel(), minlength=n))
    assert energy.sum() == pytest.approx(edge_energy(pot, xs, e), rel=1e-12, abs=1e-12)
    sw = kernels.CellSwarm(x, s, r)
    sw.step(dt)
    ref = _reference_step(x, s, r, dt)
    assert sw.finite
    assert np.abs(sw.positions() - ref).max() <= 1e-12 * max(1.0, float(np.abs(ref).max()))


# -- the large-swarm runner -------------------------------------------------------------------
def test_simulate_large_equals_the_reference_runner():
    b = Aggregation(r=1.0, s=1.3)
    x0 = uniform_start(400, s=1.3, mean_degree=7.0, rng=3)
    steps, dt = 60, 0.02
    with kernels.use_backend("reference"), pytest.warns(DisconnectedStartWarning):
        ref = simulate(b, x0, method="discrete", dt=dt, t_final=steps * dt, tol=1e-300)
    res = simulate_large(b, x0, dt=dt, steps=steps, record_every=10, components_every=1)
    assert ref.times.size == steps + 1
    assert np.abs(res.final_positions - ref.positions[-1]).max() <= 1e-10
    k = res.steps
    np.testing.assert_array_equal(res.metrics["edge_count"], ref.edge_count[k])
    np.testing.assert_allclose(res.metrics["potential"], ref.potential[k], rtol=1e-10)
    np.testing.assert_allclose(res.metrics["max_speed"], ref.max_speed[k], rtol=1e-10)
    np.testing.assert_allclose(res.metrics["min_distance"], ref.min_distance[k], rtol=1e-10)
    np.testing.assert_allclose(res.centroid, ref.centroid[k], atol=1e-12)
    for rec, kk in enumerate(k):
        x = ref.positions[kk]
        e = _kdtree_edges(x, 1.3)
        a = csr_array((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(400, 400))
        assert res.components[rec] == connected_components(a, directed=False)[0]


def test_simulate_large_records_resume_and_round_trip(tmp_path):
    b = Aggregation(r=1.0, s=1.2)
    x0 = uniform_start(2000, s=1.2, rng=4)
    kw = dict(dt=0.05, steps=40, record_every=5, positions_every=2)
    full = simulate_large(b, x0, **kw)
    assert list(full.steps) == list(range(0, 41, 5))
    assert list(full.position_steps) == [0, 10, 20, 30, 40]
    assert full.positions.shape == (5, 2000, 2)
    np.testing.assert_array_equal(full.positions[-1], full.final_positions)
    assert full.components[0] >= 1 and full.components[-1] >= 1
    assert np.all(full.components[1:-1] == -1)
    # a checkpoint written by a run with other parameters is refused
    ck = tmp_path / "run.ckpt.npz"
    part = simulate_large(b, x0, **{**kw, "steps": 25}, checkpoint=ck, checkpoint_every=5)
    assert part.steps[-1] == 25
    with pytest.raises(ParameterError, match="other parameters"):
        simulate_large(b, x0, **kw, checkpoint=ck)
    ck2 = tmp_path / "b.npz"
    simulate_large(b, x0, **kw, checkpoint=ck2, checkpoint_every=5)  # complete run
    with np.load(ck2) as z:
        assert int(z["step"]) == 40
    again = simulate_large(b, x0, **kw, checkpoint=ck2)  # resumed from the final checkpoint
    np.testing.assert_array_equal(again.steps, full.steps)
    np.testing.assert_array_equal(again.final_positions, full.final_positions)
    back = load_large(full.save(tmp_path / "run.nc"))
    np.testing.assert_array_equal(back.final_positions, full.final_positions)
    np.testing.assert_array_equal(back.metrics["edge_count"], full.metrics["edge_count"])
    assert back.parameters == full.parameters and back.status == full.status


def test_simulate_large_resumes_mid_run(tmp_path):
    b = Aggregation(r=1.0, s=1.2)
    x0 = uniform_start(1500, s=1.2, rng=5)
    kw = dict(dt=0.05, steps=30, record_every=4)
    full = simulate_large(b, x0, **kw)
    ck = tmp_path / "ck.npz"

    class Stop(Exception):
        pass

    import distswarm.sim.large as large

    real = large._save_checkpoint
    calls = []

    def save_then_stop(*a, **k):
        real(*a, **k)
        calls.append(a[3])
        if a[3] == 16:
            raise Stop

    large._save_checkpoint = save_then_stop
    try:
        with pytest.raises(Stop):
            simulate_large(b, x0, **kw, checkpoint=ck, checkpoint_every=8)
    finally:
        large._save_checkpoint = real
    assert calls == [8, 16]
    res = simulate_large(b, x0, **kw, checkpoint=ck, checkpoint_every=8)
    np.testing.assert_array_equal(res.steps, full.steps)
    np.testing.assert_allclose(res.final_positions, full.final_positions, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(res.metrics["edge_count"], full.metrics["edge_count"])


def test_simulate_large_bad_input():
    b = Aggregation(r=1.0, s=1.2)
    x0 = uniform_start(50, s=1.2, rng=0)
    with pytest.raises(ParameterError, match="at least 2 agents"):
        simulate_large(b, x0[:1], dt=0.1, steps=5)
    bad = x0.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ParameterError, match=r"x0\[3, 1\]"):
        simulate_large(b, bad, dt=0.1, steps=5)
    with pytest.raises(ParameterError, match="steps"):
        simulate_large(b, x0, dt=0.1, steps=0)
    with pytest.raises(ParameterError, match="dt"):
        simulate_large(b, x0, dt=0.0, steps=5)
    from distswarm.behaviors import LeaderFollower, Step

    class Other(LeaderFollower):  # another field: simulate's job
        def field(self, x, edges, t=0.0):
            return 2.0 * super().field(x, edges, t)

    other = Other(r=1.0, s=1.2, leader=0, mode="mixed", reference=Step([0.1, 0.0]))
    with pytest.raises(ParameterError, match="leader-follower control only"):
        simulate_large(other, x0, dt=0.1, steps=5)
    far = LeaderFollower(r=1.0, s=1.2, leader=50, mode="mixed", reference=Step([0.1, 0.0]))
    with pytest.raises(ParameterError, match="leader must be in"):
        simulate_large(far, x0, dt=0.1, steps=5)
    dense = np.random.default_rng(0).normal(0, 0.01, (3000, 2))
    with pytest.raises(kernels.DenseGraphError, match="GiB"):
        simulate_large(b, dense, dt=0.01, steps=5, max_pairs=1000)
    res = simulate_large(b, np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 0.0]]), dt=0.1, steps=5)
    assert res.status.value == "failed" and "coincident" in res.message


def test_cli_run_large(tmp_path, capsys):
    import json

    from distswarm.cli import main

    argv = ["run", "large", "--n", "3000", "--steps", "30", "--record-every", "10"]
    argv += ["--checkpoint-every", "10", "--out", str(tmp_path), "--json", "--no-progress"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"]["n"] == 3000 and out["status"] == "final_time"
    assert out["peak_rss_mib"] > 0 and out["agent_steps_per_second"] > 0
    res = load_large(tmp_path / "run.nc")
    assert list(res.steps) == [0, 10, 20, 30]
    assert out["last"]["edge_count"] == res.metrics["edge_count"][-1]
    assert out["last"]["potential"] < out["first"]["potential"]  # the potential falls (eq. 4.8)
    # run again: resumed from the final checkpoint, the same records
    assert main(argv) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["last"] == out["last"] and again["resumed_from_step"] == 30
    assert main(["run", "large", "--n", "1", "--steps", "5", "--no-progress"]) == 2
    assert "at least 2 agents" in capsys.readouterr().err


def test_peak_rss_covers_the_current_resident_memory():
    import os
    import resource

    from distswarm.cli.run import _peak_rss_mib

    held = np.ones(64 * 2**20 // 8)  # 64 MiB, touched
    page = resource.getpagesize()
    try:
        with open("/proc/self/statm") as fh:
            rss_now = int(fh.read().split()[1]) * page / 2**20
    except OSError:  # not Linux: the held array at least
        rss_now = held.nbytes / 2**20
    peak = _peak_rss_mib()
    assert rss_now >= 64 and peak >= rss_now  # MiB, not KiB or bytes
    if hasattr(os, "sysconf") and "SC_PHYS_PAGES" in os.sysconf_names:
        ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
        assert peak <= ram  # in KiB (1024× too big) it would exceed the RAM
    del held


@pytest.mark.parametrize("build", ["serial", "parallel"])
def test_parallel_bounds_equal_numpy(build):
    rng = np.random.default_rng(1)
    for _ in range(50):
        n = int(rng.integers(1, 200_000))
        x = rng.normal(rng.normal(0, 100), rng.uniform(0.1, 1e3), (n, 2))
        with kernels.use_parallel(build):
            lo, hi, bad = kernels._bounds(x[:, 0], x[:, 1])
        np.testing.assert_array_equal(lo, x.min(axis=0))
        np.testing.assert_array_equal(hi, x.max(axis=0))
        assert bad == 0
        k = int(rng.integers(0, n))
        x[k, int(rng.integers(0, 2))] = rng.choice([np.nan, np.inf, -np.inf])
        with kernels.use_parallel(build):
            lo, hi, bad = kernels._bounds(x[:, 0], x[:, 1])
        ok = np.isfinite(x).all(axis=1)
        assert bad == 1
        if ok.any():
            np.testing.assert_array_equal(lo, x[ok].min(axis=0))
            np.testing.assert_array_equal(hi, x[ok].max(axis=0))


def test_simulate_large_stops_at_tol_with_a_full_last_record():
    b = Aggregation(r=1.0, s=1.2)
    x0 = uniform_start(500, s=1.2, rng=6)
    res = simulate_large(b, x0, dt=0.05, steps=10_000, record_every=50, tol=0.05)
    assert res.status.value == "converged" and res.steps[-1] < 10_000
    assert res.metrics["max_speed"][-1] < 0.05 <= res.metrics["max_speed"][-2]
    assert res.components[-1] >= 1 and res.position_steps[-1] == res.steps[-1]
    np.testing.assert_array_equal(res.positions[-1], res.final_positions)


# -- serial and parallel builds (issue 21) ------------------------------------------------


def _run(fn, args):
    args = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
    out = fn(*args)
    return out, args  # the return value and every array it wrote into


@pytest.mark.parametrize("n", [3000, 60_000, "crowded"])
def test_serial_and_parallel_builds_agree(n):
    # each kernel's two builds on the same arguments: equal returns and equal outputs,
    # bit for bit, except `_cells`, whose fastmath lets LLVM reassociate its sums
    # differently in each build (last bits); "crowded": 1,500 agents in one cell too,
    # so `_cells` reads a block's candidates in place
    if n == "crowded":
        rng = np.random.default_rng(3)
        x = np.concatenate([uniform_start(3000, s=1.5, rng=3), rng.uniform(20, 21, (1500, 2))])
    else:
        x = uniform_start(n, s=1.5, rng=n)
    calls = kernels._every_kernel_call(x, 1.5, 1.0)
    assert {k.name for k, _ in calls} == set(kernels.PARALLEL_MIN)  # every kernel was called
    for k, args in calls:
        (ra, wa), (rb, wb) = _run(k.serial, args), _run(k.parallel, args)
        ra, rb = (v if isinstance(v, tuple) else (v,) for v in (ra, rb))
        for a, b in zip([*ra, *wa], [*rb, *wb], strict=True):
            if k.name == "_cells" and isinstance(a, np.ndarray) and a.dtype.kind == "f":
                np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13, err_msg=k.name)
            elif isinstance(a, np.ndarray) or np.isscalar(a):
                np.testing.assert_array_equal(a, b, err_msg=k.name)


def test_the_build_follows_the_size_the_mode_and_the_threads():
    import numba

    k = kernels._edge_field
    big = np.zeros((kernels.PARALLEL_MIN["_edge_field"], 2), np.int64)
    small = big[:-1]
    x = np.zeros((2, 2))
    assert k.build(x, small) is k.serial
    assert k.build(x, big) is (k.parallel if numba.get_num_threads() > 1 else k.serial)
    with kernels.kernel_threads(1):
        assert numba.get_num_threads() == 1 and k.build(x, big) is k.serial
        c = kernels._cells  # by size only: the same bits on any number of threads
        assert c.runs_parallel(kernels.PARALLEL_MIN["_cells"])
        assert not c.runs_parallel(kernels.PARALLEL_MIN["_cells"] - 1)
    with kernels.use_parallel("parallel"):
        assert k.build(x, small) is k.parallel
    with kernels.use_parallel("serial"):
        assert k.build(x, big) is k.serial
    with pytest.raises(ParameterError, match="mode must be one of auto, serial, parallel"):
        with kernels.use_parallel("threads"):
            pass


def test_kernel_threads_limits_numba_never_raises_it_and_restores_it():
    import numba

    before = numba.get_num_threads()
    with kernels.kernel_threads(1):
        assert numba.get_num_threads() == 1
        with kernels.kernel_threads(2):  # never raises a limit set outside
            assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == before
    with pytest.raises(RuntimeError, match="inside"):  # restored on the way out of an error
        with kernels.kernel_threads(1):
            raise RuntimeError("inside")
    assert numba.get_num_threads() == before
    with kernels.kernel_threads(10_000):
        assert numba.get_num_threads() == before
    with kernels.kernel_threads(None):
        assert numba.get_num_threads() == before
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ParameterError, match="threads must be"):
            with kernels.kernel_threads(bad):
                pass


def test_limit_blas_limits_every_blas_of_the_process():
    import subprocess
    import sys

    code = (
        "import numpy, scipy.linalg; from threadpoolctl import threadpool_info as i; "
        "from distswarm.kernels import limit_blas; "
        "b = [p['num_threads'] for p in i() if p['user_api'] == 'blas']; limit_blas(1); "
        "print(max(b), len(b), sorted({p['num_threads'] for p in i() if p['user_api'] == 'blas'}))"
    )
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    before, libs, after = out.stdout.split(maxsplit=2)
    assert int(libs) >= 1 and int(before) == 2, out.stderr  # there was a BLAS with 2 threads
    assert after.strip() == "[1]"


def test_omp_wait_policy_is_passive_unless_the_user_set_one():
    # what the process (and libgomp, which reads it when it loads) is given; whether the
    # threads then sleep is measured in benchmarks/threads_bench.py, not asserted here
    import subprocess
    import sys

    # the kernels set it when they load (every simulation loads them before a parallel call)
    code = "import os, distswarm.kernels; print(os.environ['OMP_WAIT_POLICY'])"
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "PASSIVE", out.stderr
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "ACTIVE", out.stderr


def test_large_swarm_bits_do_not_depend_on_the_thread_count():
    x = uniform_start(5000, s=1.2, rng=4)

    def run(threads):
        sw = kernels.CellSwarm(x, 1.2, 1.0)
        with kernels.kernel_threads(threads):
            for _ in range(20):
                sw.step(0.05)
            u = sw.field()[0]
        return sw.positions(), u

    (p1, u1), (p2, u2) = run(1), run(None)
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(u1, u2)


# -- one force law: the compiled field takes the potential's gain (issue 13, item 4) ------


def _pairs_field_reference(pot, x, e):
    from distswarm.potentials import _reference_field

    return _reference_field(pot, x, e)


def _swarm():
    x = ds.random_connected(40, r=1.0, s=1.4, rng=np.random.default_rng(5))
    return x, proximity_edges(x, 1.4)


class _Tanh(ds.DistancePotential):
    """A DistancePotential subclass with its own law and a compiled gain for it."""

    @staticmethod
    def compiled_gain(d, p):
        return math.tanh(d - p[0]) / d

    def energy(self, d):
        return np.log(np.cosh(d - self.r))

    def derivative(self, d):
        return np.tanh(d - self.r)


class _Inherits(ds.DistancePotential):
    """Overrides the law but keeps the aggregation law's compiled gain: must not run it."""

    def derivative(self, d):
        return np.tanh(d - self.r)


class _Uncompilable(ds.DistancePotential):
    @staticmethod
    def compiled_gain(d, p):
        return d / object()  # Numba cannot type object()

    def derivative(self, d):
        return d - self.r


class _NoGain(ds.PairPotential):
    compiled_gain = None

    def __init__(self, cutoff):
        self.cutoff = cutoff

    def energy(self, d):
        return 0.5 * (d - 1.0) ** 2

    def derivative(self, d):
        return d - 1.0


def test_a_compiling_gain_runs_compiled_and_equals_the_reference(recwarn):
    from distswarm.potentials import _compiled_path, swarm_control

    x, e = _swarm()
    pot = _Tanh(1.0, 1.4)
    assert _compiled_path(pot) is not None  # the compiled path, not the fallback
    np.testing.assert_allclose(
        swarm_control(pot, x, e), _pairs_field_reference(pot, x, e), rtol=1e-12, atol=1e-14
    )
    assert not [w for w in recwarn if "reference path" in str(w.message)]
    # and the aggregation potential still takes the kernels' own (disk-cached) gain
    agg = ds.DistancePotential(1.0, 1.4)
    assert _compiled_path(agg) is not None
    np.testing.assert_allclose(
        swarm_control(agg, x, e), _pairs_field_reference(agg, x, e), rtol=1e-12, atol=1e-14
    )


@pytest.mark.parametrize(
    "pot, why",
    [
        (_Inherits(1.0, 1.4), "its compiled gain disagrees with gain()"),
        (_Uncompilable(1.0, 1.4), "its compiled_gain does not compile or run (TypingError"),
        (_NoGain(1.4), "it has no compiled_gain"),
    ],
    ids=["inherits-the-wrong-gain", "does-not-compile", "no-compiled-gain"],
)
def test_a_gain_that_cannot_run_compiled_falls_back_with_a_warning(pot, why):
    from distswarm.potentials import _WARNED, CompiledPathWarning, swarm_control

    _WARNED.clear()
    x, e = _swarm()
    pattern = rf"{type(pot).__qualname__}: .*{re.escape(why)}"
    with pytest.warns(CompiledPathWarning, match=pattern):
        u = swarm_control(pot, x, e)
    np.testing.assert_array_equal(u, _pairs_field_reference(pot, x, e))  # the reference
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # decided once: no second warning
        swarm_control(pot, x, e)


def test_simulate_with_a_compiled_user_gain_equals_the_reference_backend():
    x0 = ds.random_connected(12, r=1.0, s=1.4, rng=np.random.default_rng(2))
    beh = ds.Behavior(_Tanh(1.0, 1.4))
    fast = simulate(beh, x0, t_final=5.0, method="discrete", dt=0.05)
    with kernels.use_backend("reference"):
        ref = simulate(beh, x0, t_final=5.0, method="discrete", dt=0.05)
    np.testing.assert_allclose(fast.positions, ref.positions, rtol=1e-10, atol=1e-12)


class _Scaled(ds.DistancePotential):
    """A gain that reads instance state it does not declare in gain_parameters()."""

    def __init__(self, r, s, k):
        super().__init__(r, s)
        self.k = k

    @staticmethod
    def compiled_gain(d, p):
        return (d - p[0]) / d  # k = 1 only: the compiled law ignores self.k

    def derivative(self, d):
        return self.k * (d - self.r)


class _Tiny(ds.DistancePotential):
    """Forces of 1e-13: a wrong sign must not hide under an absolute tolerance."""

    @staticmethod
    def compiled_gain(d, p):
        return -1e-13 * (d - p[0]) / d

    def derivative(self, d):
        return 1e-13 * (d - self.r)


class _ShortRange(ds.DistancePotential):
    """Wrong only below cutoff/64, where repulsion lives."""

    @staticmethod
    def compiled_gain(d, p):
        return 0.0 if d < 0.01 else (d - p[0]) / d


class _BadParams(ds.DistancePotential):
    def gain_parameters(self):
        return None


@pytest.mark.parametrize(
    "pot, why",
    [
        (_Scaled(1.0, 1.4, 3.0), "disagrees with gain()"),
        (_Tiny(1.0, 1.4), "disagrees with gain()"),
        (_ShortRange(1.0, 1.4), "disagrees with gain()"),
        (_BadParams(1.0, 1.4), "gain_parameters() is not a tuple of floats"),
    ],
    ids=["state-not-in-params", "tiny-wrong-sign", "wrong-at-short-range", "bad-params"],
)
def test_the_gain_check_catches_what_a_loose_one_would_not(pot, why):
    from distswarm.potentials import _WARNED, CompiledPathWarning, swarm_control

    _WARNED.clear()
    x, e = _swarm()
    with pytest.warns(CompiledPathWarning, match=re.escape(why)):
        u = swarm_control(pot, x, e)
    if not isinstance(pot, _BadParams):
        np.testing.assert_array_equal(u, _pairs_field_reference(pot, x, e))


def test_each_potential_is_checked_not_only_its_class():
    """The first instance passes; a second with other state or cutoff is checked again."""
    from distswarm.potentials import _WARNED, CompiledPathWarning, _compiled_path

    _WARNED.clear()
    assert _compiled_path(_Scaled(1.0, 1.4, 1.0)) is not None  # k = 1: the law agrees
    with pytest.warns(CompiledPathWarning, match="disagrees"):
        assert _compiled_path(_Scaled(1.0, 1.4, 3.0)) is None
    pot = _Tanh(1.0, 1.4)
    assert _compiled_path(pot) is not None
    pot.s = pot.cutoff = 3.0  # changed after first use: checked again (and agrees)
    assert _compiled_path(pot) is not None


def test_an_already_jitted_gain_runs_compiled_and_a_compile_error_says_why():
    import numba

    from distswarm.potentials import _WARNED, CompiledPathWarning, _compiled_path

    class Jitted(_Tanh):
        compiled_gain = staticmethod(numba.njit(lambda d, p: math.tanh(d - p[0]) / d))

    assert _compiled_path(Jitted(1.0, 1.4)) is not None
    _WARNED.clear()
    with pytest.warns(CompiledPathWarning) as rec:
        _compiled_path(_Uncompilable(1.0, 1.4))
    text = str(rec[0].message)
    assert "Failed in nopython mode pipeline" not in text and "object" in text, text
