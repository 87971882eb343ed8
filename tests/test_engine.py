"""One compiled engine behind the public API (issue 15): each path against the reference
backend (the s-disk graph from SciPy's k-d tree, the field in NumPy), on the swarm shapes
where a cell list is most easily wrong."""

from __future__ import annotations

import re

import numpy as np
import pytest

from distswarm import Aggregation, Behavior
from distswarm import _kernels as kernels
from distswarm.behaviors.leader import LeaderFollower, Ramp, Step, Waypoints
from distswarm.errors import CoincidentAgentsError, ParameterError
from distswarm.initial import lattice
from distswarm.potentials import DistancePotential, swarm_control
from user_potentials import SpringPotential

R, S, DT, STEPS = 1.0, 1.5, 0.05, 60


def _shapes():
    rng = np.random.default_rng(15)
    side = np.sqrt(10_000 * np.pi * S * S / 6.0)
    centres = rng.uniform(-20, 20, size=(4, 2))
    return {
        "uniform": rng.uniform(0.0, side, (10_000, 2)),
        "triangular-lattice": lattice(3000, spacing=1.1, kind="triangular"),
        "square-lattice-ties": lattice(2500, spacing=1.5, kind="square"),  # pairs at exactly s
        "line": np.column_stack([np.arange(2000) * 1.2, np.zeros(2000)]),
        # clusters sparse enough for a stable Euler step (dt · degree < 1 at their centres:
        # an unstable step amplifies rounding and no two backends agree after 60 steps)
        "clustered": centres[rng.integers(4, size=1600)] + rng.normal(scale=6.0, size=(1600, 2)),
        "clusters-far-apart": np.concatenate(  # a hashed grid
            [rng.normal(c, 5.0, (300, 2)) for c in ([0, 0], [1e5, -3e4], [-7e6, 2e6])]
        ),
    }


SHAPES = _shapes()


def _run(behavior, x, backend):
    with kernels.use_backend(backend):
        for k in range(STEPS):
            x = x + DT * behavior.control(x, k * DT)
    return x


def _behaviours(n):
    out = {"aggregation": Aggregation(r=R, s=S)}
    refs = {"step": Step.polar(0.05, 0.3), "ramp": Ramp([0.01, 0.0], t0=0.5, t1=2.0)}
    for mode in ("mixed", "stubborn", "feedback"):
        for ref_name, ref in refs.items():
            out[f"{mode}-{ref_name}"] = LeaderFollower(
                r=R, s=S, leader=n // 2, mode=mode, reference=ref
            )
    out["feedback-waypoints-isolated"] = LeaderFollower(
        r=R, s=S, leader=0, mode="feedback", isolated="reference",
        reference=Waypoints([[5.0, 5.0], [0.0, 9.0]], speed=0.05),
    )  # fmt: skip
    return out


@pytest.mark.parametrize("shape", list(SHAPES))
def test_control_equals_the_reference_backend_after_60_steps(shape):
    x0 = SHAPES[shape]
    n = x0.shape[0]
    for name, b in _behaviours(n).items():
        if shape == "uniform" and name not in ("aggregation", "feedback-step", "mixed-ramp"):
            continue  # the largest shape: three behaviours, to keep the test short
        fast, ref = _run(b, x0, "numba"), _run(b, x0, "reference")
        scale = max(1.0, float(np.abs(ref).max()))
        assert np.abs(fast - ref).max() <= 1e-10 * scale, (shape, name)
        assert not np.array_equal(ref, x0)  # something moved


def test_control_in_a_crowded_cell_equals_the_reference():
    """More candidates than a block buffers (the kernel reads the runs in place); one call,
    since no Euler step is stable at a degree of ~1,500."""
    x = np.random.default_rng(3).normal(0.0, 0.4, (1500, 2))
    for b in (Aggregation(r=R, s=S), LeaderFollower(r=R, s=S, leader=7, mode="feedback",
                                                   reference=Step.polar(0.1))):  # fmt: skip
        fast = b.control(x, 1.0)
        with kernels.use_backend("reference"):
            ref = b.control(x, 1.0)
        assert np.abs(fast - ref).max() <= 1e-12 * float(np.abs(ref).max())


def test_control_takes_the_grid_path_and_returns_the_callers_order(monkeypatch):
    """The grid path runs (not the edge list), and the rows are the caller's: a permuted
    swarm gives the permuted field."""
    x = SHAPES["uniform"][:3000]
    agg = Aggregation(r=R, s=S)
    calls = []
    real = kernels.ordered_field

    def spy(*args, **kw):
        calls.append(args[0].shape[0])
        return real(*args, **kw)

    monkeypatch.setattr(kernels, "ordered_field", spy)
    import distswarm.behaviors.aggregation as module

    monkeypatch.setattr(module, "proximity_edges", lambda *a: pytest.fail("edge list built"))
    u = agg.control(x)
    assert calls == [3000]
    perm = np.random.default_rng(1).permutation(3000)
    np.testing.assert_allclose(agg.control(x[perm]), u[perm], rtol=0, atol=1e-13)
    monkeypatch.undo()
    with kernels.use_backend("reference"):
        e = agg.edges(x)
        np.testing.assert_allclose(u, swarm_control(DistancePotential(R, S), x, e), atol=1e-12)


def test_a_user_compiled_potential_runs_on_the_cells_as_the_reference(monkeypatch):
    """From CUSTOM_CELLS_MIN agents (lowered here) a user's compiled gain runs on the cell
    kernel rebuilt with it: equal to the reference backend after 60 steps (the shapes
    under the parallel threshold: the serial build compiles once for all); below the
    threshold, and on a hashed grid, over an edge list."""
    from distswarm import potentials

    # a weaker law than test_continuous's (a < 1): the shapes' Euler steps stay stable
    b = Behavior(SpringPotential(R, S, a=0.8, b=0.02))
    monkeypatch.setattr(potentials, "CUSTOM_CELLS_MIN", 0)
    calls = []
    real = kernels.ordered_field
    monkeypatch.setattr(
        kernels, "ordered_field", lambda *a, **k: calls.append(k.get("gain")) or real(*a, **k)
    )
    for shape in ("square-lattice-ties", "line", "clustered"):
        x0 = SHAPES[shape]
        fast, ref = _run(b, x0, "numba"), _run(b, x0, "reference")
        assert calls and calls[-1] is not None  # the cells, with the user's kernel
        scale = max(1.0, float(np.abs(ref).max()))
        assert np.abs(fast - ref).max() <= 1e-10 * scale, shape
        assert not np.array_equal(ref, x0)
    far = SHAPES["clusters-far-apart"]  # a hashed grid: the edge list
    assert b.grid_field(far) is None
    with kernels.use_backend("reference"):
        ref = b.control(far)
    np.testing.assert_allclose(b.control(far), ref, rtol=0, atol=1e-12)
    monkeypatch.setattr(potentials, "CUSTOM_CELLS_MIN", 10**9)
    assert b.grid_field(SHAPES["line"]) is None  # below the threshold: over edges


def test_a_subclass_with_its_own_field_is_not_bypassed():
    class Halved(Aggregation):
        def field(self, x, edges, t=0.0):
            return 0.5 * super().field(x, edges, t)

    x = SHAPES["line"][:50]
    np.testing.assert_allclose(
        Halved(r=R, s=S).control(x), 0.5 * Aggregation(r=R, s=S).control(x), atol=1e-12
    )


def test_control_bad_input():
    agg = Aggregation(r=R, s=S)
    x = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.0], [3.5, 0.0]])
    with pytest.raises(CoincidentAgentsError) as err:
        agg.control(x)
    assert re.search(r"agents? [12]\b", str(err.value)), str(err.value)  # the caller's index
    with pytest.raises(ParameterError, match="leader"):
        LeaderFollower(r=R, s=S, leader=5, mode="mixed", reference=Step.polar(0.1)).control(x[:2])
    with pytest.raises(ParameterError):
        agg.control(np.array([[0.0, np.nan], [1.0, 0.0]]))
    # spread beyond a grid: the k-d tree path, the same field
    far = np.array([[0.0, 0.0], [1.2, 0.0], [1e12, 0.0], [1e12 + 1.2, 0.0]])
    assert kernels.ordered_field(far, S, R) is None
    np.testing.assert_allclose(agg.control(far)[:2], [[0.2, 0.0], [-0.2, 0.0]], atol=1e-12)


def _discrete_reference(b, x0):
    import warnings

    from distswarm import simulate
    from distswarm.sim.runner import DisconnectedStartWarning, StepSizeWarning

    with kernels.use_backend("reference"), warnings.catch_warnings():
        warnings.simplefilter("ignore", DisconnectedStartWarning)
        warnings.simplefilter("ignore", StepSizeWarning)  # the densest clusters: both runners
        return simulate(b, x0, method="discrete", dt=DT, t_final=STEPS * DT, tol=1e-300)


@pytest.mark.parametrize("shape", ["uniform-small", "square-lattice-ties", "line", "clustered"])
def test_simulate_large_runs_the_leader_as_the_reference_runner(shape):
    """``simulate_large`` with a leader (the protocol's fused kernel, then the leader's row)
    against ``simulate(method="discrete")`` on the reference backend: positions after 60
    steps, and the recorded metrics."""
    from distswarm.sim.large import simulate_large

    x0 = SHAPES["uniform"][:2000] if shape == "uniform-small" else SHAPES[shape]
    n = x0.shape[0]
    every = shape in ("uniform-small", "square-lattice-ties")
    for name, b in _behaviours(n).items():
        if name == "aggregation" or (not every and name not in ("feedback-step", "mixed-ramp")):
            continue
        ref = _discrete_reference(b, x0)
        res = simulate_large(b, x0, dt=DT, steps=STEPS, record_every=7)
        assert ref.times.size == STEPS + 1 and res.status.value == "final_time", name
        scale = max(1.0, float(np.abs(ref.positions[-1]).max()))
        assert np.abs(res.final_positions - ref.positions[-1]).max() <= 1e-10 * scale, name
        k = res.steps
        np.testing.assert_array_equal(res.metrics["edge_count"], ref.edge_count[k])
        np.testing.assert_allclose(res.metrics["potential"], ref.potential[k], rtol=1e-9)
        np.testing.assert_allclose(res.metrics["max_speed"], ref.max_speed[k], rtol=1e-9)
        np.testing.assert_allclose(res.centroid, ref.centroid[k], atol=1e-10 * scale)


def test_simulate_large_stops_a_leader_run_at_the_rigid_translation():
    """``tol`` on ``max_i ‖u_i − u_ℓ‖`` (the swarm translating with its feedback leader), as
    ``simulate``: both stop at the same step, with every agent still moving at ~0.05."""
    from distswarm import simulate
    from distswarm.sim.large import simulate_large

    x0 = lattice(12, spacing=1.1, kind="triangular")
    b = LeaderFollower(r=R, s=S, leader=11, mode="feedback", reference=Step.polar(0.05))
    with kernels.use_backend("reference"):
        ref = simulate(b, x0, method="discrete", dt=DT, t_final=400, tol=2e-3, record_every=999)
    res = simulate_large(b, x0, dt=DT, steps=8000, tol=2e-3)
    assert ref.status.value == res.status.value == "converged"
    assert res.steps[-1] == round(ref.times[-1] / DT) > 100
    assert res.metrics["max_speed"][-1] > 10 * 2e-3  # not at rest: translating
    np.testing.assert_allclose(res.final_positions, ref.positions[-1], atol=1e-12)


def test_ties_at_s_and_near_coincident_agents_as_the_reference():
    """A pair at exactly s off the axes (d² = s² in plain arithmetic: a fused multiply-add
    would round it the other way) and agents 1e-170 apart (d² underflows to 0)."""
    agg = Aggregation(r=R, s=S)
    tie = np.array(
        [[-12.359391262211858, -4.360791650958085], [-11.13289221867745, -3.4972523662644575]]
    )
    d = tie[1] - tie[0]
    assert d @ d == S * S
    for x in (tie, np.concatenate([tie, tie + np.array([1e5, 0.0])])):  # dense and hashed grids
        with kernels.use_backend("reference"):
            ref = agg.control(x)
        assert np.abs(ref).max() > 0.1  # the tie is an edge
        np.testing.assert_allclose(agg.control(x), ref, atol=1e-14)
    for x in ([[0.0, 0.0], [1e-170, 0.0], [1.0, 0.0]], [[0, 0], [1e-170, 0], [1e7, 0], [1e7, 1]]):
        with pytest.raises(CoincidentAgentsError, match="agents 0 and 1 are coincident"):
            agg.control(np.asarray(x, dtype=float))


def test_a_subclass_with_its_own_graph_is_not_bypassed():
    class Wider(Aggregation):  # the graph at 2 s
        def edges(self, x):
            from distswarm.graphs.proximity import proximity_edges

            return proximity_edges(x, 2 * self.s)

    x = np.array([[0.0, 0.0], [2.0, 0.0]])  # beyond s, within 2 s
    np.testing.assert_allclose(Wider(r=R, s=S).control(x), [[1.0, 0.0], [-1.0, 0.0]])


def test_large_finite_positions_pass_without_a_warning():
    import warnings

    agg = Aggregation(r=R, s=S)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="raise"):
            agg.control(np.array([[1.7e308, 0.0], [1.7e308, 1.0]]))


def test_simulate_large_leader_waits_for_the_reference_and_leaves_the_box():
    """``tol`` only after the reference's last jump (as ``simulate``); a stubborn leader at the
    swarm's edge leaving its box at 2 per unit time between records."""
    from distswarm.sim.large import simulate_large

    x0 = lattice(30, spacing=R, kind="triangular")  # at rest: every pair at r or beyond s
    late = LeaderFollower(r=R, s=S, leader=0, mode="feedback", reference=Step.polar(0.05, t0=2.0))
    res = simulate_large(late, x0, dt=DT, steps=STEPS, tol=1e-9, record_every=7)
    with kernels.use_backend("reference"):
        from distswarm import simulate

        ref = simulate(late, x0, method="discrete", dt=DT, t_final=STEPS * DT, tol=1e-9)
    assert res.status.value == ref.status.value
    np.testing.assert_allclose(res.final_positions, ref.positions[-1], atol=1e-12)
    edge = int(np.argmax(x0[:, 0]))
    out = LeaderFollower(r=R, s=S, leader=edge, mode="stubborn", reference=Step.polar(2.0))
    ref = _discrete_reference(out, x0)
    res = simulate_large(out, x0, dt=DT, steps=STEPS, record_every=25)
    assert res.final_positions[edge, 0] > x0[:, 0].max() + 5.0
    np.testing.assert_allclose(res.final_positions, ref.positions[-1], atol=1e-12)


def test_the_discrete_runners_event_sets_against_numpy_and_the_kd_tree():
    """Born and lost edges by binary search against NumPy's set differences, and collisions
    from the s-disk edges against SciPy's k-d tree, on swarms with many of each."""
    from scipy.spatial import cKDTree

    from distswarm.graphs.proximity import proximity_edges
    from distswarm.sim.runner import _collisions, _is_connected, _keys, _topology_events

    class Rec:
        def __init__(self):
            self.got = []

        def event(self, t, kind, i=-1, j=-1, message=""):
            self.got.append((kind, i, j))

    rng = np.random.default_rng(5)
    for n in (2, 50, 3000, 400):
        x = rng.uniform(0, np.sqrt(n) * 1.5, (n, 2))
        if n == 400:  # a connected graph (the lattice), for the shortcuts
            x = lattice(400, spacing=1.1, kind="triangular")
        y = x + rng.normal(scale=0.3, size=x.shape)
        a, b = proximity_edges(x, S), proximity_edges(y, S)
        # the connectivity shortcuts (only added / only removed) against a graph search
        half = a[: len(a) // 2]
        cases = [(a, b), (a, half), (half, a), (b, b[1:]), (b[1:], b), (half, half[1:])]
        for old, new in cases:
            conn, _ = _topology_events(Rec(), 0.0, old, new, _is_connected(n, old), n)
            assert conn == _is_connected(n, new)
        rec = Rec()
        _, switched = _topology_events(rec, 0.0, a, b, True, n)
        ka, kb = _keys(a, n), _keys(b, n)
        born = [tuple(divmod(int(k), n)) for k in np.setdiff1d(kb, ka)]
        lost = [tuple(divmod(int(k), n)) for k in np.setdiff1d(ka, kb)]
        assert [(i, j) for kind, i, j in rec.got if kind == "edge_born"] == born
        assert [(i, j) for kind, i, j in rec.got if kind == "edge_lost"] == lost
        assert switched == len(born) + len(lost) == np.setxor1d(ka, kb).size
        for dist in (0.2, 1.0, S):
            r1, r2 = Rec(), Rec()
            by_edges = _collisions(r1, 0.0, y, dist, set(), b, S)
            by_tree = _collisions(r2, 0.0, y, dist, set())
            assert by_edges == by_tree == set(map(tuple, cKDTree(y).query_pairs(dist)))
            assert [g[1:] for g in r1.got] == [g[1:] for g in r2.got]
        if n == 3000:
            assert len(born) > 100 and len(lost) > 100 and len(by_edges) > 100
