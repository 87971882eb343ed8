"""Counted events in discrete time (issue 15, item 3): ``simulate(method="discrete",
events="counted")`` runs the large-swarm engine and keeps, per record, the numbers of edges
born and lost and of collisions begun. Checked against the full runner on the reference
backend (k-d tree edges, NumPy field) and against brute force on the counted run's own
positions (every pair's squared distance, the s-disk graph's test ``d² <= s²``)."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
import xarray as xr
from scipy.spatial import cKDTree

import distswarm as ds
from distswarm import Aggregation
from distswarm import _kernels as kernels
from distswarm.behaviors.leader import LeaderFollower, Ramp, Step
from distswarm.errors import ParameterError
from distswarm.initial import lattice
from distswarm.potentials import DistancePotential
from distswarm.sim import EventKind, _engine, runner
from distswarm.sim.large import uniform_start
from distswarm.sim.metrics import run_metrics

R, S, DT = 1.0, 1.5, 0.05


def _starts():
    rng = np.random.default_rng(3)
    centres = rng.uniform(-15, 15, size=(3, 2))
    return {
        "uniform": uniform_start(2500, s=S, mean_degree=5.0, rng=rng),
        # second neighbours at 0.88·√3 ≈ 1.52, some within s after the noise
        "triangular-lattice": lattice(1500, spacing=0.88, kind="triangular")
        + rng.normal(scale=0.03, size=(1500, 2)),
        "square-lattice-ties": lattice(900, spacing=1.5, kind="square"),  # pairs at exactly s
        # second neighbours at about 1.48, pushed apart as the line relaxes to spacing r
        "line": np.column_stack(
            [np.arange(800) * 0.74 + rng.normal(scale=0.02, size=800), np.zeros(800)]
        ),
        "clustered": centres[rng.integers(3, size=1200)] + rng.normal(scale=5.0, size=(1200, 2)),
        "clusters-far-apart": np.concatenate(  # a hashed grid: the counts from edge lists
            [rng.normal(c, 4.0, (250, 2)) for c in ([0, 0], [1e5, -3e4], [-7e6, 2e6])]
        ),
    }


STARTS = _starts()


def _run(b, x0, events, backend="numba", **kw):
    opts = dict(method="discrete", t_final=30 * DT, dt=DT, record_every=1, max_events=10**9)
    opts["collision_distance"] = 0.35
    with kernels.use_backend(backend), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ds.simulate(b, x0, events=events, **{**opts, **kw})


def _pairs(x, d):
    """Pairs (i < j) with ``dx*dx + dy*dy <= d*d`` exactly (a k-d tree a little wider, then
    the kernels' own test)."""
    p = cKDTree(x).query_pairs(d * (1 + 1e-9), output_type="ndarray")
    z = x[p[:, 0]] - x[p[:, 1]]
    keep = z[:, 0] * z[:, 0] + z[:, 1] * z[:, 1] <= d * d
    return set(map(tuple, p[keep].tolist()))


def _brute_counts(positions, s, c):
    """Per record of a run recorded at every step: edges born, lost, collisions begun (a
    collision counts at step 1 if the pair is within ``c`` then: the runner starts from no
    colliding pair)."""
    out = [(0, 0, 0)]
    e_old, c_old = _pairs(positions[0], s), set()
    for x in positions[1:]:
        e_new, c_new = _pairs(x, s), _pairs(x, c)
        out.append((len(e_new - e_old), len(e_old - e_new), len(c_new - c_old)))
        e_old, c_old = e_new, c_new
    return np.array(out)


def _assert_same_run(a, b, *, exact_counts=True):
    """Two runs of the same discrete steps (``a`` full, ``b`` counted)."""
    scale = max(1.0, float(np.abs(a.positions).max()))
    assert a.status == b.status and a.times.shape == b.times.shape
    np.testing.assert_allclose(a.times, b.times, rtol=0, atol=0)
    assert np.abs(a.positions - b.positions).max() <= 1e-10 * scale
    np.testing.assert_allclose(b.potential, a.potential, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.continuous_potential, a.continuous_potential, rtol=1e-9)
    np.testing.assert_allclose(b.min_distance, a.min_distance, rtol=1e-8)
    np.testing.assert_allclose(b.max_speed, a.max_speed, rtol=1e-8, atol=1e-12)
    if exact_counts:
        np.testing.assert_array_equal(b.edge_count, a.edge_count)
        np.testing.assert_array_equal(b.connected, a.connected)
        for f in ("edges_born", "edges_lost", "collisions"):
            np.testing.assert_array_equal(getattr(b, f), getattr(a, f), err_msg=f)
        np.testing.assert_array_equal(b.final_edges, a.final_edges)


@pytest.mark.parametrize("shape", list(STARTS))
def test_counted_run_equals_the_full_run_on_the_reference_backend(shape, monkeypatch):
    x0 = STARTS[shape]
    b = Aggregation(r=R, s=S)
    full = _run(b, x0, "full", backend="reference")
    by_edges = []  # the hashed grid's fallback, spied on
    real = _engine.begun_by_edges
    monkeypatch.setattr(
        _engine, "begun_by_edges", lambda *a, **k: by_edges.append(1) or real(*a, **k)
    )
    counted = _run(b, x0, "counted")
    assert bool(by_edges) == (shape == "clusters-far-apart")
    assert full.parameters["events"] == "full" and counted.parameters["events"] == "counted"
    # ties at exactly s may round either way once the two fields' sums differ in the last bit
    ties = shape == "square-lattice-ties"
    _assert_same_run(full, counted, exact_counts=not ties)
    assert full.edge_count[0] == counted.edge_count[0]  # every pair at exactly s an edge
    if not ties:  # (the lattice contracts at its border only: no edge born or lost)
        assert (counted.edges_born + counted.edges_lost)[1:].sum() > 0  # the graph changed
    # brute force on the counted run's own positions: the counts are exact, ties included
    np.testing.assert_array_equal(
        np.column_stack([counted.edges_born, counted.edges_lost, counted.collisions]),
        _brute_counts(counted.positions, S, 0.35),
    )
    if not ties:  # what summaries report: the switches from the counts, not the events
        assert (
            counted.edge_switches
            == full.edge_switches
            == len(full.events_of("edge_born") + full.events_of("edge_lost"))
        )
        assert run_metrics(counted, rigidity=False)["edge_switches"] == counted.edge_switches
    # the counted run lists no edge or collision event, the full one lists each it counted
    kinds = {e.kind for e in counted.events}
    assert not kinds & {EventKind.EDGE_BORN, EventKind.EDGE_LOST, EventKind.COLLISION}


def test_a_crowded_block_counts_in_place():
    """More candidates than a block buffers (the kernel reads the runs in place): two steps
    (no Euler step is stable at this degree), counts against brute force."""
    x0 = np.random.default_rng(8).uniform(0, 2.5, (1300, 2))
    b = Aggregation(r=R, s=S)
    kw = dict(t_final=2 * DT / 100, dt=DT / 100)
    full, counted = _run(b, x0, "full", "reference", **kw), _run(b, x0, "counted", **kw)
    _assert_same_run(full, counted)
    np.testing.assert_array_equal(
        np.column_stack([counted.edges_born, counted.edges_lost, counted.collisions]),
        _brute_counts(counted.positions, S, 0.35),
    )
    assert counted.collisions[1] > 0


def test_a_leader_run_converges_at_the_full_runs_step():
    """The equilibrium speed is relative to the leader's row wherever the sort put it (a
    reviewer's case: agent 0 sorted into row 3, the leader's index)."""
    x = np.array(
        [
            [5.884806406615654, 4.3476252727428015],
            [3.2652729540563015, 1.413722053602102],
            [3.639787023585596, 2.155629032517134],
            [3.534001425826343, 1.5661534915238657],
        ]
    )
    ref = Ramp([0.05, 0.02], t0=0.1, t1=0.8)
    b = LeaderFollower(r=1, s=2, leader=3, mode="mixed", reference=ref, isolated="reference")
    kw = dict(dt=0.1, t_final=3.0, tol=0.05)
    full, counted = _run(b, x, "full", "reference", **kw), _run(b, x, "counted", **kw)
    _assert_same_run(full, counted)
    assert counted.status == "converged" and full.message == counted.message


def test_agents_spread_beyond_any_grid_run_over_edges():
    rng = np.random.default_rng(4)
    far = rng.normal(0, 0.5, (5, 2)) + np.array([3e8, 0.0])
    x = np.concatenate([rng.normal(0, 0.5, (5, 2)), far])  # more than 1e8 cells across
    b = Aggregation(r=R, s=S)
    full, counted = _run(b, x, "full", "reference"), _run(b, x, "counted")
    _assert_same_run(full, counted)
    lead = LeaderFollower(r=R, s=S, leader=2, mode="feedback", reference=Step.polar(0.05))
    _assert_same_run(_run(lead, x, "full", "reference"), _run(lead, x, "counted"))


def test_leader_follower_counted_equals_the_full_run():
    x0 = STARTS["uniform"][:1500]
    refs = {"step": Step.polar(0.05, 0.3), "ramp": Ramp([0.01, 0.0], t0=0.3, t1=1.0)}
    for mode in ("mixed", "stubborn", "feedback"):
        for ref in refs.values():
            b = LeaderFollower(r=R, s=S, leader=700, mode=mode, reference=ref)
            full, counted = _run(b, x0, "full", "reference"), _run(b, x0, "counted")
            _assert_same_run(full, counted)
            lead_path = counted.positions[:, 700]
            assert np.abs(lead_path[-1] - lead_path[0]).max() > 0  # the leader moved


def test_records_between_steps_bin_the_counts_and_connectivity_is_kept_at_records():
    """record_every=7: the counts of the steps between records are summed into the next
    record (as the full run's events binned by record); connectivity at the records as the
    full run's; its events carry the record's time."""
    rng = np.random.default_rng(5)
    x0 = lattice(400, spacing=1.45, kind="square") + rng.normal(scale=0.02, size=(400, 2))
    b = Aggregation(r=R, s=S)
    kw = dict(record_every=7, t_final=40 * DT)
    full, counted = _run(b, x0, "full", "reference", **kw), _run(b, x0, "counted", **kw)
    _assert_same_run(full, counted)
    every = _run(b, x0, "counted", t_final=40 * DT)  # the same run recorded at every step
    idx = np.searchsorted(every.times, counted.times)
    for f in ("edges_born", "edges_lost", "collisions"):
        per_step = getattr(every, f)
        summed = [per_step[: idx[0] + 1].sum()] + [
            per_step[a + 1 : b + 1].sum() for a, b in itertools.pairwise(idx)
        ]
        np.testing.assert_array_equal(getattr(counted, f), summed, err_msg=f)
    for e in counted.events_of("connectivity_lost") + counted.events_of("connectivity_regained"):
        assert e.time in set(counted.times.tolist())


def test_counted_stops_as_the_full_run():
    """Convergence, max_events and stop_on_disconnect (record_every=1: found at the same
    step), a coincidence the step makes and a step that diverges."""
    b = Aggregation(r=R, s=S)
    rng = np.random.default_rng(1)
    near_lattice = lattice(100, spacing=1.05, kind="triangular") + rng.normal(
        scale=0.05, size=(100, 2)
    )
    splits = np.random.default_rng(2).uniform(0, 9, (120, 2))  # connected, splits at t = 10.7
    for x0, kw, status in (
        (near_lattice, dict(t_final=100.0, tol=1e-4), "converged"),
        (splits, dict(max_events=50), "max_events"),
        (splits, dict(stop_on_disconnect=True, t_final=20.0), "disconnected"),
    ):
        full, counted = _run(b, x0, "full", "reference", **kw), _run(b, x0, "counted", **kw)
        _assert_same_run(full, counted)
        assert full.status == counted.status == status
        if status != "disconnected":  # (the counted message says it was found at a record)
            assert full.message == counted.message
    # two agents that one step puts on top of each other: u = (d - r)/d·(x_j - x_i); the
    # failing step's counts and connectivity recorded as the full runner records them
    for x in ([[0.0, 0.0], [1.5, 0.0]], [[0, 0], [1.5, 0], [0.75, 2.3], [0.75, 2.9]]):
        kw = dict(dt=1.5, t_final=6.0)
        full = _run(Aggregation(r=1.0, s=2.0), np.array(x, float), "full", "reference", **kw)
        counted = _run(Aggregation(r=1.0, s=2.0), np.array(x, float), "counted", **kw)
        assert full.status == counted.status == "failed"
        assert full.message == counted.message and "coincident" in counted.message
        _assert_same_run(full, counted)
        kinds = [e.kind for e in full.events if e.kind.startswith("connectivity")]
        assert kinds == [e.kind for e in counted.events if e.kind.startswith("connectivity")]
    # a step to infinity: x + dt·u overflows at step 1 (agents 0.3 apart repel at ‖u‖ > 1)
    blow = lattice(50, spacing=0.3, kind="square")
    kw = dict(dt=1.7e308, t_final=1.75e308)
    full = _run(b, blow, "full", "reference", **kw)
    counted = _run(b, blow, "counted", **kw)
    assert full.status == counted.status == "failed"
    assert full.message == counted.message and "non-finite state at step 1" in counted.message
    np.testing.assert_array_equal(full.final_edges, counted.final_edges)  # the last finite graph
    assert full.final_edges.shape[0] > 0
    assert [e.kind for e in full.events] == [e.kind for e in counted.events]


def test_auto_picks_counted_from_the_threshold(monkeypatch):
    b = Aggregation(r=R, s=S)
    x0 = STARTS["line"]
    assert _run(b, x0, "auto").parameters["events"] == "full"  # 800 < COUNTED_MIN
    monkeypatch.setattr(runner, "COUNTED_MIN", 500)
    assert _run(b, x0, "auto").parameters["events"] == "counted"
    assert _run(b, x0, "auto", backend="reference").parameters["events"] == "full"
    assert _run(b, x0, "auto", collision_distance=2.0).parameters["events"] == "full"
    other = ds.Behavior(DistancePotential(r=R, s=S))  # not the engine's class
    assert _run(other, x0, "auto").parameters["events"] == "full"
    cont = ds.simulate(b, x0[:50], t_final=0.1, events="auto")
    assert cont.parameters["events"] == "full"


def test_counted_bad_input():
    b = Aggregation(r=R, s=S)
    x0 = STARTS["line"]
    with pytest.raises(ParameterError, match="events must be one of"):
        _run(b, x0, "some")
    with pytest.raises(ParameterError, match="method='discrete' only"):
        ds.simulate(b, x0, events="counted", t_final=0.1)
    with pytest.raises(ParameterError, match=r"collision_distance=2 > s"):
        _run(b, x0, "counted", collision_distance=2.0)
    with pytest.raises(ParameterError, match="numba backend"):
        _run(b, x0, "counted", backend="reference")
    with pytest.raises(ParameterError, match="not Behavior"):
        _run(ds.Behavior(DistancePotential(r=R, s=S)), x0, "counted")


def test_counts_round_trip_through_the_file(tmp_path):
    b = Aggregation(r=R, s=S)
    res = _run(b, STARTS["line"], "counted", record_every=5)
    path = res.save(tmp_path / "run.nc")
    with xr.open_dataset(path) as f:
        np.testing.assert_array_equal(f["edges_born"].values, res.edges_born)
        np.testing.assert_array_equal(f["collisions"].values, res.collisions)
        assert f.attrs["format"] == "distswarm-run/2"
        # a file of before the counts: the variables absent
        old = f.drop_vars(["edges_born", "edges_lost", "collisions"]).load()
    back = ds.load(path)
    np.testing.assert_array_equal(back.edges_lost, res.edges_lost)
    assert back.parameters["events"] == "counted"
    old.to_netcdf(tmp_path / "old.nc")
    legacy = ds.load(tmp_path / "old.nc")
    assert legacy.edges_born is None and legacy.collisions is None
    np.testing.assert_array_equal(legacy.positions, res.positions)


def test_full_runs_bin_their_events_by_record():
    """Continuous time: the counts are the events binned into (t_{i-1}, t_i]."""
    rng = np.random.default_rng(0)
    x0 = rng.uniform(0, 6, (30, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ds.simulate(Aggregation(r=1.0, s=1.6), x0, t_final=20.0, record_dt=1.0)
    for f, kind in (("edges_born", "edge_born"), ("edges_lost", "edge_lost")):
        times = np.array([e.time for e in res.events_of(kind)])
        assert getattr(res, f).sum() == times.size
        assert times.size > 0 or kind == "edge_lost"  # (the swarm contracts: few or no losses)
        for i in range(1, res.times.size):
            inside = (times > res.times[i - 1]) & (times <= res.times[i])
            assert getattr(res, f)[i] == inside.sum()
