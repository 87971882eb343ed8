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


def _reference(monkeypatch, *args, **kwargs):
    """The same call on the solve_ivp path."""
    with monkeypatch.context() as m:
        m.setattr(R, "segments", lambda *a: None)
        return simulate(*args, **kwargs)


def _same_run(a, b, *, tol=1e-5, path=1e-8, times=1e-6):
    ea = [(e.kind, e.i, e.j) for e in a.events]
    eb = [(e.kind, e.i, e.j) for e in b.events]
    assert ea == eb
    assert a.status == b.status
    np.testing.assert_allclose([e.time for e in a.events], [e.time for e in b.events], atol=times)
    k = min(a.times.size, b.times.size)
    converged = a.status is Status.CONVERGED
    assert a.times.size == b.times.size or converged  # a converged run may stop a record apart
    last = k - 1 if converged else k
    np.testing.assert_allclose(a.times[:last], b.times[:last], atol=times)
    assert np.abs(a.positions[:last] - b.positions[:last]).max() <= path
    gap = abs(a.times[-1] - b.times[-1])
    assert np.abs(a.positions[-1] - b.positions[-1]).max() <= path + tol * gap
    np.testing.assert_array_equal(a.edge_count[:last], b.edge_count[:last])
    np.testing.assert_array_equal(a.connected[:last], b.connected[:last])


def _starts(count, seed, sizes):
    rng = np.random.default_rng(seed)
    for k in range(count):
        n = int(rng.choice(sizes))
        ratio = float(rng.choice([1.1, 1.2, 1.3, 1.4, 1.5, 1.6]))
        x0 = ds.random_connected(n, r=1.0, s=ratio, rng=np.random.default_rng(1000 + k))
        coll = float(rng.choice([0.05, 0.8]))  # 0.8 r: many collision events
        yield Aggregation(r=1.0, s=ratio), x0, coll


def test_the_compiled_path_is_taken():
    assert _ode.segments(Aggregation(r=1.0, s=1.5), "DOP853") is not None
    assert _ode.segments(Aggregation(r=1.0, s=1.5), "RK45") is None  # another solver: SciPy
    with kernels.use_backend("reference"):
        assert _ode.segments(Aggregation(r=1.0, s=1.5), "DOP853") is None


def test_switch_sequence_equals_solve_ivp_on_random_starts(monkeypatch):
    """40 random connected starts (n in 6…25, s/r in 1.1…1.6, two collision distances);
    the slow suite runs 200 with n up to 50."""
    for b, x0, coll in _starts(40, 11, [6, 12, 25]):
        kw = dict(t_final=30.0, dt=0.25, tol=1e-5, collision_distance=coll)
        _same_run(simulate(b, x0, **kw), _reference(monkeypatch, b, x0, **kw))


@pytest.mark.slow
def test_switch_sequence_equals_solve_ivp_on_200_starts(monkeypatch):
    switches = 0
    for b, x0, coll in _starts(200, 12, [6, 12, 25, 50]):
        kw = dict(t_final=60.0, dt=0.25, tol=1e-5, collision_distance=coll)
        a = simulate(b, x0, **kw)
        _same_run(a, _reference(monkeypatch, b, x0, **kw))
        switches += sum(e.kind.value in ("edge_born", "edge_lost") for e in a.events)
    assert switches > 2000  # the comparison saw many switches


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


class SpringPotential(ds.DistancePotential):
    """k(d) = 1.5(d − r)/d + 0.05: a user's compiled gain (aggregation with a pull)."""

    @staticmethod
    def compiled_gain(d, p):
        return 1.5 * (d - p[0]) / d + 0.05

    def energy(self, d):
        return 0.75 * (d - self.r) ** 2 + 0.025 * d * d

    def derivative(self, d):
        return 1.5 * (d - self.r) + 0.05 * d


def test_a_user_compiled_potential(monkeypatch):
    b = ds.Behavior(SpringPotential(1.0, 1.4))
    assert _ode.segments(b, "DOP853") is not None  # its own kernel, with the user's gain
    x0 = ds.random_connected(30, r=1.0, s=1.4, rng=np.random.default_rng(4))
    kw = dict(t_final=20.0, dt=0.25, tol=1e-6)
    a = simulate(b, x0, **kw)
    assert a.events
    _same_run(a, _reference(monkeypatch, b, x0, **kw), tol=1e-6)


def test_a_collapse_fails_on_both_paths(monkeypatch):
    """Two agents pulled together by k = 1/d² meet at t = d₀²/4: both runners stop with
    status failed (a zero-length edge or a step too small), not with a wrong state."""
    b = ds.Behavior(AttractingPotential(1.0, 2.0))
    x0 = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 5.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ds.sim.DisconnectedStartWarning)
        a = simulate(b, x0, t_final=1.0)
        c = _reference(monkeypatch, b, x0, t_final=1.0)
    assert a.status is Status.FAILED and c.status is Status.FAILED
    assert a.events[-1].kind.value == "failure"
    assert a.times[-1] <= 0.25 + 1e-6  # the pair meets at t = 0.25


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
