"""The simulation runner, its events and the recorded result (thesis eqs. 4.4, 1.2)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import distswarm as ds
from distswarm.sim import EventKind, Status
from tolerances import MONOTONE, ODE


@pytest.fixture
def agg():
    return ds.Aggregation(r=1.0, s=1.5)


def test_two_agents_follow_closed_form(agg):
    # d' = -2 (d - r)  =>  d(t) = r + (d0 - r) exp(-2t), midpoint fixed
    x0 = np.array([[0.0, 0.0], [1.4, 0.0]])
    res = ds.simulate(agg, x0, t_final=5.0, record_dt=0.25, tol=1e-12)
    d = np.linalg.norm(res.positions[:, 0] - res.positions[:, 1], axis=1)
    np.testing.assert_allclose(d, 1.0 + 0.4 * np.exp(-2 * res.times), atol=ODE)
    np.testing.assert_allclose(res.centroid, [[0.7, 0.0]] * len(res.times), atol=1e-14)
    assert res.status is Status.FINAL_TIME


def test_edge_birth_located_at_closed_form_time(agg):
    # agents 0 and 1 repel from d=0.5 towards r=1: x1(t) = d(t)/2 with d(t) = 1 - 0.5 e^{-2t}.
    # Agent 2 sits still at x = 0.25 + s + 0.05 until agent 1 comes within s, when d(t*) = 0.6.
    s = agg.s
    x0 = np.array([[-0.25, 0.0], [0.25, 0.0], [0.25 + s + 0.05, 0.0]])
    with pytest.warns(ds.sim.DisconnectedStartWarning):
        res = ds.simulate(agg, x0, t_final=3.0)
    born = res.events_of(EventKind.EDGE_BORN)
    assert [(e.i, e.j) for e in born][:1] == [(1, 2)]
    t_star = -np.log(0.8) / 2
    assert born[0].time == pytest.approx(t_star, abs=1e-8)
    # and the graph was disconnected before it: recorded as a warning and an event
    assert res.events[0].kind is EventKind.DISCONNECTED_START
    assert not res.connected[0] and res.connected[-1]
    assert res.events_of(EventKind.CONNECTIVITY_REGAINED)[0].time == pytest.approx(t_star, abs=1e-8)


def test_switch_events_sit_on_the_sensing_circle(agg):
    x0 = ds.random_connected(20, r=1.0, s=1.5, rng=np.random.default_rng(4))
    res = ds.simulate(agg, x0, t_final=100.0)
    switches = res.events_of("edge_born") + res.events_of("edge_lost")
    assert switches
    for ev in switches:
        k = int(np.flatnonzero(res.times == ev.time)[0])
        d = np.linalg.norm(res.positions[k, ev.i] - res.positions[k, ev.j])
        assert d == pytest.approx(1.5, abs=1e-7)
    # the recorded edge count follows the events
    m = res.edge_count[0] + len(res.events_of("edge_born")) - len(res.events_of("edge_lost"))
    assert m == res.edge_count[-1] == len(res.final_edges)


@pytest.mark.parametrize("seed", range(6))
def test_continuous_run_invariants(agg, seed):
    x0 = ds.random_connected(15, r=1.0, s=1.5, rng=np.random.default_rng(seed))
    res = ds.simulate(agg, x0, t_final=300.0, tol=1e-7)
    assert res.status is Status.CONVERGED
    assert np.diff(res.continuous_potential).max() <= MONOTONE * max(1, res.continuous_potential[0])
    np.testing.assert_allclose(res.centroid, res.centroid[:1].repeat(len(res.times), 0), atol=1e-12)
    # the run stops where the max speed reaches tol (an event root)
    assert res.max_speed[-1] == pytest.approx(1e-7, rel=1e-6)
    assert np.linalg.norm(agg.control(res.final_positions), axis=1).max() <= 1.000001e-7
    # the final graph in force is the s-disk graph of the final positions
    np.testing.assert_array_equal(
        res.final_edges, ds.proximity_graph(res.final_positions, 1.5).edges
    )


def test_edge_potential_jumps_by_phi_s_at_switches(agg):
    """The printed Lemma 2 fails across switches; between them the potential decreases."""
    x0 = ds.random_connected(20, r=1.0, s=1.5, rng=np.random.default_rng(4))
    res = ds.simulate(agg, x0, t_final=100.0)
    jump = 0.5 * (1.5 - 1.0) ** 2
    diff_gap = res.potential - res.continuous_potential
    n_pairs = 20 * 19 // 2
    np.testing.assert_allclose(diff_gap, -(n_pairs - res.edge_count) * jump, atol=1e-9)


def test_discrete_time_matches_euler_by_hand(agg):
    x0 = ds.random_connected(10, r=1.0, s=1.5, rng=np.random.default_rng(1))
    res = ds.simulate(agg, x0, method="discrete", dt=0.02, t_final=1.0, tol=1e-12)
    x = x0.copy()
    for _ in range(50):
        x = x + 0.02 * agg.control(x)  # eq. (1.2) with g = dt u
    np.testing.assert_allclose(res.final_positions, x, atol=1e-13)
    assert len(res.times) == 51 and res.times[-1] == pytest.approx(1.0)
    assert res.status is Status.FINAL_TIME


def test_discrete_small_step_approaches_continuous(agg):
    x0 = ds.random_connected(8, r=1.0, s=1.5, rng=np.random.default_rng(2))
    cont = ds.simulate(agg, x0, t_final=2.0, record_dt=0.5, tol=1e-12)
    errs = []
    for dt in (0.01, 0.005):
        disc = ds.simulate(agg, x0, method="discrete", dt=dt, t_final=2.0, tol=1e-12)
        errs.append(np.abs(disc.final_positions - cont.final_positions).max())
    assert errs[1] < errs[0] < 0.05  # first-order convergence of Euler
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.3)


def test_convergence_and_record_thinning(agg):
    x0 = ds.random_connected(12, r=1.0, s=1.5, rng=np.random.default_rng(3))
    res = ds.simulate(agg, x0, method="discrete", dt=0.05, t_final=500.0, tol=1e-5, record_every=10)
    assert res.status is Status.CONVERGED and res.max_speed[-1] < 1e-5
    assert res.max_speed[-2] >= 1e-5
    steps = round(res.times[-1] / 0.05)
    assert len(res.times) <= steps // 10 + 2


def test_save_load_roundtrip(tmp_path, agg):
    x0 = ds.random_connected(9, r=1.0, s=1.5, rng=np.random.default_rng(7))
    res = ds.simulate(agg, x0, t_final=50.0, seed=7, parameters={"note": "roundtrip"})
    path = res.save(tmp_path / "sub" / "run.nc")
    back = ds.load(path)
    for name in (
        "times",
        "positions",
        "potential",
        "continuous_potential",
        "edge_count",
        "connected",
        "min_distance",
        "max_speed",
        "centroid",
        "final_edges",
    ):
        a, b = getattr(res, name), getattr(back, name)
        assert a.dtype.kind == b.dtype.kind, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert back.events == res.events
    assert (back.status, back.message, back.method, back.seed, back.version) == (
        res.status,
        res.message,
        res.method,
        7,
        ds.__version__,
    )
    assert back.parameters == json.loads(json.dumps(res.parameters))
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["run.nc"]  # no temporary left


def test_saved_file_is_plain_netcdf(tmp_path, agg):
    import xarray as xr

    res = ds.simulate(agg, [[0, 0], [1.2, 0]], t_final=1.0)
    res.save(tmp_path / "r.nc")
    with xr.open_dataset(tmp_path / "r.nc", engine="h5netcdf") as d:
        assert d["positions"].dims == ("time", "agent", "coord")
        assert d.attrs["status"] == "final_time"


def test_load_rejects_foreign_file(tmp_path):
    import xarray as xr

    xr.Dataset({"a": ("t", [1.0])}).to_netcdf(tmp_path / "other.nc", engine="h5netcdf")
    with pytest.raises(ds.ParameterError, match="not a distswarm run file"):
        ds.load(tmp_path / "other.nc")


class NaNBehavior(ds.Aggregation):
    """Produces a non-finite velocity once an agent passes x = 0.5."""

    def field(self, x, edges, t=0.0):
        u = super().field(x, edges, t)
        if x[:, 0].max() > 0.5:
            u[0, 0] = np.nan
        return u


@pytest.mark.parametrize("method", ["continuous", "discrete"])
def test_non_finite_state_stops_with_status(method):
    b = NaNBehavior(r=1.0, s=1.5)
    x0 = [[0.0, 0.0], [0.2, 0.0]]  # repel: agent 1 moves right past 0.5
    res = ds.simulate(b, x0, method=method, t_final=10.0)
    assert res.status is Status.FAILED
    assert "non-finite" in res.message
    assert ("step" in res.message) if method == "discrete" else ("t=" in res.message)
    assert np.all(np.isfinite(res.positions))
    assert res.events[-1].kind is EventKind.FAILURE


@pytest.mark.parametrize("method", ["continuous", "discrete"])
def test_collision_event_at_closed_form_time(method):
    # with r = 0.001 two agents attract: d(t) = r + (d0 - r) e^{-2t} crosses 0.05 at t_c
    agg = ds.Aggregation(r=0.001, s=1.5)
    res = ds.simulate(
        agg, [[0.0, 0.0], [1.0, 0.0]], method=method, dt=1e-3, t_final=3.0, collision_distance=0.05
    )
    t_c = -0.5 * np.log((0.05 - 0.001) / (1.0 - 0.001))
    hits = res.events_of("collision")
    assert len(hits) == 1 and (hits[0].i, hits[0].j) == (0, 1)
    assert hits[0].time == pytest.approx(t_c, abs=1e-8 if method == "continuous" else 2e-3)
    # default footprint 0.05 r: the aggregation itself keeps far from it here
    res2 = ds.simulate(ds.Aggregation(r=1.0, s=1.5), [[0.0, 0.0], [0.2, 0.0]], t_final=2.0)
    assert not res2.events_of("collision") and res2.min_distance.min() == pytest.approx(0.2)


@pytest.mark.parametrize(
    "x0, kw, exc, match",
    [
        (
            [[0, 0], [1, 0]],
            dict(t_final=0.0),
            ds.ParameterError,
            r"t_final must be > 0, got t_final=0.0",
        ),
        ([[0, 0], [1, 0]], dict(dt=-0.1), ds.ParameterError, r"dt must be > 0, got dt=-0.1"),
        ([[0, 0], [1, 0]], dict(tol=0), ds.ParameterError, r"tol must be > 0, got tol=0.0"),
        ([[0, 0], [1, 0]], dict(method="rk4"), ds.ParameterError, r"method must be one of"),
        ([[0, 0], [1, 0]], dict(solver="euler"), ds.ParameterError, r"solver must be one of"),
        ([[0, 0, 1], [1, 0, 1]], {}, ds.ParameterError, r"shape \(n, 2\).*x\.T"),
        ([[0, 0]], {}, ds.ParameterError, r"at least 2 agents, got n=1"),
        ([[0, 0], [np.inf, 0]], {}, ds.ParameterError, r"x0\[1, 0\]=inf"),
        (
            [[0, 0], [1, 0], [0, 0]],
            {},
            ds.errors.CoincidentAgentsError,
            r"coincident agents 0 and 2",
        ),
    ],
)
def test_simulate_bad_input(agg, x0, kw, exc, match):
    with pytest.raises(exc, match=match):
        ds.simulate(agg, np.array(x0, dtype=float), **kw)


def test_disconnected_start_warns(agg):
    with pytest.warns(ds.sim.DisconnectedStartWarning, match="disconnected"):
        res = ds.simulate(agg, [[0, 0], [5, 0]], t_final=1.0)
    assert res.events[0].kind is EventKind.DISCONNECTED_START


def test_import_does_not_load_matplotlib():
    code = "import sys, distswarm; distswarm.simulate; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_max_events_guard(agg):
    x0 = ds.random_connected(20, r=1.0, s=1.5, rng=np.random.default_rng(4))
    for method in ("continuous", "discrete"):
        res = ds.simulate(agg, x0, method=method, t_final=100.0, max_events=3)
        assert res.status is Status.MAX_EVENTS
        assert "more than 3 topology switches" in res.message
        assert 3 < len(res.events_of("edge_born")) + len(res.events_of("edge_lost")) < 20


def test_discrete_step_size_warning():
    """Euler with dt >= 1/max degree: warned once, and recorded (found in the study)."""
    agg = ds.Aggregation(r=1.0, s=1.6)
    x0 = ds.random_connected(50, r=1.0, s=1.6, rng=np.random.default_rng(0))
    with pytest.warns(ds.sim.StepSizeWarning, match=r"dt=0.05 >= 1/max degree"):
        res = ds.simulate(agg, x0, method="discrete", dt=0.05, t_final=2.0)
    assert len(res.events_of("step_size")) == 1
    deg = np.bincount(ds.proximity_graph(x0, 1.6).edges.ravel()).max()
    small = 0.5 / deg
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", ds.sim.StepSizeWarning)
        res = ds.simulate(agg, x0, method="discrete", dt=small, t_final=small * 3)
    assert not res.events_of("step_size")
