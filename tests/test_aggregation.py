"""The aggregation protocol (thesis eqs. 4.5-4.16): three lifts of one potential."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import distswarm as ds
from conftest import clustered_swarm, random_swarm
from tolerances import EXACT, FINITE_DIFF

R, S = 1.0, 1.5


def naive_control(x, r, s):
    """Eq. (4.6) written as the O(n^2) double loop, independent of the library."""
    n = len(x)
    u = np.zeros_like(x)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            diff = x[i] - x[j]
            d = np.hypot(*diff)
            if d <= s:
                u[i] -= (d - r) / d * diff
    return u


def naive_continuous_potential(x, r, s):
    n = len(x)
    total = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            d = np.hypot(*(x[i] - x[j]))
            total += 0.5 * (min(d, s) - r) ** 2
    return total


@pytest.mark.parametrize("n", [2, 7, 60, 250])
@pytest.mark.parametrize("kind", ["random", "clustered"])
def test_control_equals_naive(rng, n, kind):
    x = random_swarm(rng, n) if kind == "random" else clustered_swarm(rng, n)
    agg = ds.Aggregation(r=R, s=S)
    u = agg.control(x)
    ref = naive_control(x, R, S)
    np.testing.assert_allclose(u, ref, rtol=0, atol=EXACT * max(1.0, np.abs(ref).max()))


def test_control_equals_minus_A_transpose_delta_and_weighted_laplacian(rng):
    x = random_swarm(rng, 80)
    agg = ds.Aggregation(r=R, s=S)
    e = ds.proximity_graph(x, S).edges
    delta = agg.residuals(x)
    A = ds.graphs.normalized_rigidity_matrix(x, e)
    u = agg.control(x)
    np.testing.assert_allclose(u.ravel(), -(A.T @ delta), atol=EXACT)  # eq. (4.15)
    d = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1)
    Lw = ds.graphs.weighted_laplacian(80, e, (d - R) / d)
    np.testing.assert_allclose(u, -(Lw @ x), atol=1e-11)  # eq. (4.7)


def test_stacked_agent_controls_equal_swarm_control(rng):
    x = random_swarm(rng, 70)
    agg = ds.Aggregation(r=R, s=S)
    u = agg.control(x)
    for i in range(len(x)):
        # the sensor returns everything; the agent itself keeps only what lies within s
        rel = np.delete(x, i, axis=0) - x[i]
        rng.shuffle(rel)  # no identities: order carries no information
        np.testing.assert_allclose(agg.agent_control(rel), u[i], atol=EXACT)


def test_control_is_minus_gradient_of_continuous_potential(rng):
    x = random_swarm(rng, 25, spread=4.0)
    agg = ds.Aggregation(r=R, s=S)
    h = 1e-6
    grad = np.zeros(x.size)
    for c in range(x.size):
        dx = np.zeros(x.size)
        dx[c] = h
        fp = agg.continuous_potential(x + dx.reshape(x.shape))
        fm = agg.continuous_potential(x - dx.reshape(x.shape))
        grad[c] = (fp - fm) / (2 * h)
    np.testing.assert_allclose(agg.control(x).ravel(), -grad, atol=FINITE_DIFF)
    assert agg.continuous_potential(x) == pytest.approx(
        naive_continuous_potential(x, R, S), rel=1e-12
    )


def test_potentials_differ_by_far_pairs(rng):
    x = random_swarm(rng, 30)
    agg = ds.Aggregation(r=R, s=S)
    m = ds.proximity_graph(x, S).m
    far = 30 * 29 // 2 - m
    assert agg.continuous_potential(x) - agg.potential(x) == pytest.approx(far * 0.5 * (S - R) ** 2)


def test_pair_force_is_bounded_repulsion_near_contact():
    # eq. (4.12): as two agents meet the relative speed tends to r in magnitude
    agg = ds.Aggregation(r=2.0, s=3.0)
    for d in [1e-3, 1e-6, 1e-9]:
        u = agg.control(np.array([[0.0, 0.0], [d, 0.0]]))
        assert np.linalg.norm(u[0] - u[1]) == pytest.approx(2 * (2.0 - d), rel=1e-12)


def test_coincident_agents_raise():
    agg = ds.Aggregation(r=R, s=S)
    with pytest.raises(ds.errors.CoincidentAgentsError, match="agents 0 and 2 are coincident"):
        agg.control(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]))
    with pytest.raises(ds.errors.CoincidentAgentsError, match="distance 0"):
        agg.agent_control(np.zeros((1, 2)))


def test_hexagon_is_a_zero_potential_equilibrium_with_too_many_edges():
    """A measured counterexample to the reading of Corollary 1 that φ* = 0 needs m <= 2n − 3."""
    th = np.arange(6) * np.pi / 3
    x = np.vstack([[0.0, 0.0], np.c_[np.cos(th), np.sin(th)]])
    agg = ds.Aggregation(r=1.0, s=1.2)
    e = ds.proximity_graph(x, 1.2).edges
    assert len(e) == 12 > 2 * 7 - 3
    assert agg.potential(x) < 1e-28
    assert np.abs(agg.control(x)).max() < 1e-14
    assert ds.graphs.rigidity_rank(x, e).rank == 11  # rigid, but over-braced


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(r=0.0, s=1.0), r"r must be > 0, got r=0.0"),
        (dict(r=-1.0, s=1.0), r"r must be > 0, got r=-1.0"),
        (dict(r=1.0, s=1.0), r"s must be > r, got s=1.0, r=1.0"),
        (dict(r=1.0, s=0.5), r"s must be > r, got s=0.5, r=1.0"),
        (dict(r=1.0, s=float("inf")), r"s must be finite"),
    ],
)
def test_aggregation_bad_parameters(kw, match):
    with pytest.raises(ds.ParameterError, match=match):
        ds.Aggregation(**kw)


def test_aggregation_is_keyword_only():
    with pytest.raises(TypeError):
        ds.Aggregation(1.0, 1.5)


swarms = (
    st.integers(2, 25)
    .flatmap(lambda n: arrays(np.float64, (n, 2), elements=st.floats(-4, 4, allow_nan=False)))
    .filter(
        lambda x: np.min(np.linalg.norm(x[:, None] - x[None], axis=-1) + np.eye(len(x)) * 9) > 1e-3
    )
)
angles = st.floats(-np.pi, np.pi)
shifts = arrays(np.float64, (2,), elements=st.floats(-50, 50))


def _rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _stable(x, s):
    """No pair within 1e-6 of the cutoff, so round-off cannot flip an edge."""
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    return np.all(np.abs(d - s) > 1e-6)


@given(swarms, angles, shifts)
def test_translation_and_rotation_equivariance(x, a, b):
    agg = ds.Aggregation(r=R, s=S)
    if not _stable(x, S):
        return
    Q = _rot(a)
    u = agg.control(x)
    u2 = agg.control(x @ Q.T + b)
    np.testing.assert_allclose(u2, u @ Q.T, atol=1e-9)
    assert agg.potential(x @ Q.T + b) == pytest.approx(agg.potential(x), rel=1e-9, abs=1e-9)


@given(swarms)
def test_centroid_is_stationary(x):
    """Lemma 3: the velocities sum to zero (edge forces cancel pairwise)."""
    u = ds.Aggregation(r=R, s=S).control(x)
    assert np.abs(u.sum(axis=0)).max() <= 1e-12 * max(1.0, np.abs(u).sum())


@given(swarms, st.permutations(range(25)))
def test_permutation_equivariance(x, perm):
    perm = np.array([p for p in perm if p < len(x)])
    agg = ds.Aggregation(r=R, s=S)
    np.testing.assert_allclose(agg.control(x[perm]), agg.control(x)[perm], atol=1e-12)
