"""The compiled continuous runner against the solve_ivp runner (issue 15, item 4).

``simulate(method="continuous")`` runs a behaviour whose field is its potential's compiled
field in one Numba kernel per many segments (distswarm.sim._ode); everything else, and
the reference here, is ``scipy.integrate.solve_ivp`` restarted at each located switch.
The reference is reached by making the dispatch find no compiled path
(``runner.segments`` returning None): the same runner, the same compiled field, SciPy's
integrator and event location.

What is compared: the sequence of events (kind and pair, in order), the status, the
record times and every recorded position. A converged run's last state is compared
with the time it stops at: convergence is located where the largest speed crosses
``tol``, which it does very slowly (the speed decays exponentially), so two integrators
agreeing to 1e-11 on the path stop 1e-2 apart in time; their last states then differ
by about ``tol · Δt`` (measured: 2.8e-7 for a 50-agent run whose paths agree to 2e-9).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import distswarm as ds
from distswarm import Aggregation, simulate
from distswarm import _kernels as kernels
from distswarm.potentials import CompiledPathWarning
from distswarm.sim import _ode
from distswarm.sim import runner as R
from distswarm.sim.result import Status
from user_potentials import SpringPotential


def _reference(monkeypatch, *args, **kwargs):
    """The same call on the solve_ivp path."""
    with monkeypatch.context() as m:
        m.setattr(R, "segments", lambda *a: None)
        return simulate(*args, **kwargs)


def _same_run(a, b, *, tol=1e-5, path=1e-6, times=1e-7, potentials=1e-6):
    """The same run (positions to 1e-6 each and to 1e-8 in most runs: see the 200-start
    test for why): events (kind, pair, message, and time to ``times``; a switch of an
    ill-conditioned crossing, where two pairs' distances change slowly, can move by
    more than the location tolerance between two integrators), status, message (but
    a convergence time), records along the path (times, positions to ``path``, edge
    counts, connectivity, potentials to relative ``potentials`` (None: not compared),
    closest distances), final edges. Returns the largest gap along the path."""
    ea = [(e.kind, e.i, e.j, e.message) for e in a.events]
    eb = [(e.kind, e.i, e.j, e.message) for e in b.events]
    assert ea == eb
    assert a.status == b.status
    converged = a.status is Status.CONVERGED
    if not converged:
        assert a.message == b.message
    np.testing.assert_allclose([e.time for e in a.events], [e.time for e in b.events], atol=times)
    k = min(a.times.size, b.times.size)
    assert a.times.size == b.times.size or converged  # a converged run may stop a record apart
    last = k - 1 if converged else k
    np.testing.assert_allclose(a.times[:last], b.times[:last], atol=times)
    along = float(np.abs(a.positions[:last] - b.positions[:last]).max(initial=0.0))
    assert along <= path
    gap = abs(a.times[-1] - b.times[-1])
    assert np.abs(a.positions[-1] - b.positions[-1]).max() <= path + tol * gap
    np.testing.assert_array_equal(a.edge_count[:last], b.edge_count[:last])
    np.testing.assert_array_equal(a.connected[:last], b.connected[:last])
    if potentials is not None:
        np.testing.assert_allclose(
            a.potential[:last], b.potential[:last], rtol=potentials, atol=1e-9
        )
    np.testing.assert_allclose(a.min_distance[:last], b.min_distance[:last], atol=10 * path)
    np.testing.assert_array_equal(a.final_edges, b.final_edges)
    return along


def _starts(count, seed, sizes):
    rng = np.random.default_rng(seed)
    for k in range(count):
        n = int(rng.choice(sizes))
        ratio = float(rng.choice([1.1, 1.2, 1.3, 1.4, 1.5, 1.6]))
        x0 = ds.random_connected(n, r=1.0, s=ratio, rng=np.random.default_rng(1000 + k))
        coll = float(rng.choice([0.05, 0.8]))  # 0.8 r: many collision events
        yield Aggregation(r=1.0, s=ratio), x0, coll


def test_the_compiled_path_is_taken(monkeypatch):
    assert _ode.segments(Aggregation(r=1.0, s=1.5), "DOP853") is not None
    x0 = ds.random_connected(6, r=1.0, s=1.5, rng=np.random.default_rng(0))
    assert simulate(Aggregation(r=1.0, s=1.5), x0, t_final=1.0).parameters["integrator"] == (
        "compiled"
    )
    res = _reference(monkeypatch, Aggregation(r=1.0, s=1.5), x0, t_final=1.0)
    assert res.parameters["integrator"] == "solve_ivp"
    assert "integrator" not in simulate(Aggregation(r=1.0, s=1.5), x0, method="discrete").parameters
    assert _ode.segments(Aggregation(r=1.0, s=1.5), "RK45") is None  # another solver: SciPy
    with kernels.use_backend("reference"):
        assert _ode.segments(Aggregation(r=1.0, s=1.5), "DOP853") is None


def test_switch_sequence_equals_solve_ivp_on_random_starts(monkeypatch):
    """40 random connected starts (n in 6…25, s/r in 1.1…1.6, two collision distances);
    the slow suite runs 200 with n up to 50."""
    gaps = []
    for b, x0, coll in _starts(40, 11, [6, 12, 25]):
        kw = dict(t_final=30.0, dt=0.25, tol=1e-5, collision_distance=coll)
        gaps.append(_same_run(simulate(b, x0, **kw), _reference(monkeypatch, b, x0, **kw)))
    assert np.mean(np.array(gaps) <= 1e-8) >= 0.9


@pytest.mark.slow
def test_switch_sequence_equals_solve_ivp_on_200_starts(monkeypatch):
    """The same events in every run; along the path to 1e-6 each and to 1e-8 in at
    least 90 % of the runs. Both integrate to rtol = 1e-9 and sum in different orders;
    a difference of that size grows at a switch crossed nearly tangentially (its time
    moves by the state's error over a tiny crossing speed, and the field jumps there).
    Measured on these 200: median 1.4e-10, 90th percentile 6.9e-9, 95th 1.5e-8, max
    2.1e-7; the potentials then agree to a relative 2e-7."""
    switches, gaps = 0, []
    for b, x0, coll in _starts(200, 12, [6, 12, 25, 50]):
        kw = dict(t_final=60.0, dt=0.25, tol=1e-5, collision_distance=coll)
        a = simulate(b, x0, **kw)
        gaps.append(_same_run(a, _reference(monkeypatch, b, x0, **kw)))
        switches += sum(e.kind.value in ("edge_born", "edge_lost") for e in a.events)
    assert switches > 2000  # the comparison saw many switches
    assert np.mean(np.array(gaps) <= 1e-8) >= 0.9


def test_dense_collapse_and_the_stopping_rules(monkeypatch):
    """n = 100 at s/r = 1.6 (hundreds of switches while the swarm collapses), cut at
    t = 1.5; stop_on_disconnect and max_events stop both runners at the same event."""
    x0 = ds.random_connected(100, r=1.0, s=1.6, rng=np.random.default_rng(1))
    b = Aggregation(r=1.0, s=1.6)
    kw = dict(t_final=1.5, dt=0.25, tol=1e-5)
    a = simulate(b, x0, **kw)
    assert sum(e.kind.value == "edge_born" for e in a.events) > 300
    _same_run(a, _reference(monkeypatch, b, x0, **kw))
    for extra in (dict(max_events=50), dict(stop_on_disconnect=True)):
        a = simulate(b, x0, **kw, **extra)
        _same_run(a, _reference(monkeypatch, b, x0, **kw, **extra))
    assert a.status is Status.DISCONNECTED or a.connected.all()


def test_above_the_all_pairs_size(monkeypatch):
    """More agents than kernels.PAIRS_MAX: new candidates come from the runner's cell list
    after each switch (the kernel returns), with the same result."""
    n = kernels.PAIRS_MAX + 44
    x0 = ds.random_connected(n, r=1.0, s=1.2, rng=np.random.default_rng(3))
    b = Aggregation(r=1.0, s=1.2)
    kw = dict(t_final=0.6, dt=0.2, tol=1e-5)
    a = simulate(b, x0, **kw)
    assert any(e.kind.value == "edge_born" for e in a.events)
    _same_run(a, _reference(monkeypatch, b, x0, **kw))


class AttractingPotential(ds.DistancePotential):
    """k(d) = 1/d²: neighbours fall together in finite time (a coincidence, then failure)."""

    @staticmethod
    def compiled_gain(d, p):
        return 1.0 / (d * d)

    def energy(self, d):
        return np.log(d)

    def derivative(self, d):
        return 1.0 / d


def test_a_user_compiled_potential(monkeypatch):
    b = ds.Behavior(SpringPotential(1.0, 1.4))
    assert _ode.segments(b, "DOP853") is not None  # its own kernel, with the user's gain
    x0 = ds.random_connected(30, r=1.0, s=1.4, rng=np.random.default_rng(4))
    kw = dict(t_final=20.0, dt=0.25, tol=1e-6)
    a = simulate(b, x0, **kw)
    assert a.events
    _same_run(a, _reference(monkeypatch, b, x0, **kw), tol=1e-6)


class NanBelow(ds.DistancePotential):
    """k(d) = 1/d² above d = 0.5 and NaN below: a non-finite velocity part way in."""

    @staticmethod
    def compiled_gain(d, p):
        return 1.0 / (d * d) if d > 0.5 else math.nan

    def energy(self, d):
        return np.log(d)

    def derivative(self, d):
        d = np.asarray(d, dtype=float)
        with np.errstate(all="ignore"):
            return np.where(d > 0.5, 1.0 / d, np.nan)


@pytest.mark.parametrize(
    "case",
    [
        # k = 1/d² pulls a pair together: they meet at t = 0.25 (a step too small first)
        (AttractingPotential(1.0, 2.0), [[0.0, 0.0], [1.0, 0.0], [5.0, 5.0]], 0.05, 0.05),
        # an edge lost at t = 0.077 and a connectivity loss, then the NaN law below 0.5
        (NanBelow(1.0, 2.0), [[10.0, 0.0], [11.995, 0.0], [12.995, 0.0]], 0.01, 0.0),
    ],
)
def test_a_failure_keeps_what_came_before_it(monkeypatch, case):
    """Both runners stop with status failed, the same records and events up to it, the
    same failure event (time: where its segment started) and message."""
    pot, x0, dt, coll = case
    b = ds.Behavior(pot)
    kw = dict(t_final=1.0, dt=dt, collision_distance=coll)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ds.sim.DisconnectedStartWarning)
        a = simulate(b, np.array(x0), **kw)
        c = _reference(monkeypatch, b, np.array(x0), **kw)
    assert a.status is Status.FAILED
    assert a.events[-1].kind.value == "failure"
    assert a.times.size > 3  # the records before the failure are kept
    # (log d of a pair 4e-6 apart: 1e-10 in d is 3e-5 in the potential, so not compared)
    _same_run(a, c, potentials=None if isinstance(pot, AttractingPotential) else 1e-6)


def test_a_long_horizon_allocates_as_it_goes(monkeypatch):
    """t_final = 10⁶ with a record every 0.05 (2·10⁷ grid points): the run converges at
    t ≈ 6 without buffers sized by the grid (they would need 32 GB here)."""
    x0 = np.zeros((100, 2))
    x0[0::2, 0] = x0[1::2, 0] = np.arange(50) * 5.0
    x0[1::2, 1] = 1.2  # 50 isolated pairs at 1.2, r = 1, s = 1.5
    b = Aggregation(r=1.0, s=1.5)
    kw = dict(t_final=1e6, dt=0.05, tol=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ds.sim.DisconnectedStartWarning)
        a = simulate(b, x0, **kw)
    assert a.status is Status.CONVERGED and a.times[-1] < 10.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ds.sim.DisconnectedStartWarning)
        _same_run(a, _reference(monkeypatch, b, x0, **kw), tol=1e-6)


def test_the_last_record_is_at_t_final():
    """3 × 0.1 rounds past 0.3: t_final still ends the record grid."""
    x0 = ds.random_connected(6, r=1.0, s=1.4, rng=np.random.default_rng(8))
    for t_final in (0.3, 0.7, 2.3):
        res = simulate(Aggregation(r=1.0, s=1.4), x0, t_final=t_final, dt=0.1, tol=1e-12)
        assert res.status is Status.FINAL_TIME and res.times[-1] == t_final


def test_a_gain_that_does_not_compile_runs_on_solve_ivp_with_a_warning(monkeypatch):
    class Opaque(SpringPotential):
        @staticmethod
        def compiled_gain(d, p):
            return d / object()  # Numba cannot type object()

    b = ds.Behavior(Opaque(1.0, 1.4))
    with pytest.warns(CompiledPathWarning, match="does not compile"):
        assert _ode.segments(b, "DOP853") is None
    x0 = ds.random_connected(8, r=1.0, s=1.4, rng=np.random.default_rng(5))
    res = simulate(b, x0, t_final=5.0)
    assert res.status in (Status.CONVERGED, Status.FINAL_TIME)
