"""Rigidity matrices and tests (thesis §4.1.2, §4.2.3, Theorem 2, Corollary 1)."""

import itertools

import numpy as np
import pytest

import distswarm as ds
from tolerances import FINITE_DIFF

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
SQ_EDGES = np.array([[0, 1], [1, 2], [2, 3], [0, 3]])
TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2]])
TRI_EDGES = np.array([[0, 1], [0, 2], [1, 2]])
K4 = np.array(list(itertools.combinations(range(4), 2)))


def rank(x, e):
    return ds.graphs.rigidity_rank(x, e).rank


def test_closed_cases():
    assert rank(TRIANGLE, TRI_EDGES) == 3
    assert ds.graphs.is_minimally_rigid(TRIANGLE, TRI_EDGES)
    assert rank(SQUARE, SQ_EDGES) == 4
    assert not ds.is_infinitesimally_rigid(SQUARE, SQ_EDGES)
    diag = np.vstack([SQ_EDGES, [[0, 2]]])
    assert rank(SQUARE, diag) == 5
    assert ds.graphs.is_minimally_rigid(SQUARE, diag)
    assert rank(SQUARE, K4) == 5
    assert ds.is_infinitesimally_rigid(SQUARE, K4)
    assert not ds.graphs.is_minimally_rigid(SQUARE, K4)
    # the combinatorial answers agree
    assert ds.graphs.pebble_game(4, SQ_EDGES).rank == 4
    assert (
        ds.graphs.is_laman(4, diag)
        and not ds.graphs.is_laman(4, K4)
        and ds.graphs.is_generically_rigid(4, K4)
    )


def test_rank_gap_reported():
    r = ds.graphs.rigidity_rank(SQUARE, K4)
    assert r.rank == 5 and r.singular_values.shape == (6,)
    assert r.gap > 1e10  # the sixth singular value is round-off
    flat = ds.graphs.rigidity_rank(np.array([[0.0, 0], [1, 0], [2, 0]]), TRI_EDGES)
    assert flat.rank == 2  # collinear triangle: infinitesimally flexible


def rigid_motions(x):
    n = len(x)
    tx = np.tile([1.0, 0.0], n)
    ty = np.tile([0.0, 1.0], n)
    rot = np.column_stack([-x[:, 1], x[:, 0]]).ravel()
    return np.column_stack([tx, ty, rot])


@pytest.mark.parametrize("scaling", ["thesis", "jacobian"])
def test_rigid_motions_span_null_space(rng, scaling):
    x = rng.normal(size=(8, 2))
    e = np.array(list(itertools.combinations(range(8), 2)))
    R = ds.rigidity_matrix(x, e, scaling=scaling).toarray()
    M = rigid_motions(x)
    np.testing.assert_allclose(R @ M, 0.0, atol=1e-12)
    # null space is exactly 3-dimensional and equals span(M)
    _, sv, vt = np.linalg.svd(R)
    null = vt[np.sum(sv > 1e-10) :].T
    assert null.shape[1] == 3
    proj = null @ np.linalg.lstsq(null, M, rcond=None)[0]
    np.testing.assert_allclose(proj, M, atol=1e-10)


def test_rigidity_matrices_are_jacobians(rng):
    x = rng.normal(size=(6, 2))
    e = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [0, 5], [1, 4], [2, 5]])
    E = lambda y: np.sum((y[e[:, 0]] - y[e[:, 1]]) ** 2, axis=1)  # noqa: E731
    F = lambda y: np.sqrt(E(y))  # noqa: E731
    h = 1e-6
    JE = np.zeros((len(e), 12))
    JF = np.zeros((len(e), 12))
    for c in range(12):
        dx = np.zeros(12)
        dx[c] = h
        xp, xm = (x.ravel() + dx).reshape(6, 2), (x.ravel() - dx).reshape(6, 2)
        JE[:, c] = (E(xp) - E(xm)) / (2 * h)
        JF[:, c] = (F(xp) - F(xm)) / (2 * h)
    np.testing.assert_allclose(
        ds.rigidity_matrix(x, e, scaling="jacobian").toarray(), JE, atol=FINITE_DIFF
    )
    np.testing.assert_allclose(2 * ds.rigidity_matrix(x, e).toarray(), JE, atol=FINITE_DIFF)
    np.testing.assert_allclose(
        ds.graphs.normalized_rigidity_matrix(x, e).toarray(), JF, atol=FINITE_DIFF
    )


def test_fig_4_3_rows():
    # row k of R holds z_k^T at the head and -z_k^T at the tail (thesis §4.1.3)
    x = SQUARE * np.array([2.0, 1.0])
    e = np.array([[0, 1], [1, 2], [2, 3], [0, 3], [0, 2], [1, 3]])
    R = ds.rigidity_matrix(x, e).toarray()
    A = ds.graphs.normalized_rigidity_matrix(x, e).toarray()
    for k, (i, j) in enumerate(e):
        z = x[i] - x[j]
        np.testing.assert_array_equal(R[k, 2 * i : 2 * i + 2], z)
        np.testing.assert_array_equal(R[k, 2 * j : 2 * j + 2], -z)
        np.testing.assert_allclose(A[k, 2 * i : 2 * i + 2], z / np.linalg.norm(z))
        assert np.count_nonzero(R[k]) <= 4


def random_graph(rng, n, p):
    return np.array(
        [(i, j) for i, j in itertools.combinations(range(n), 2) if rng.random() < p], dtype=np.int64
    ).reshape(-1, 2)


@pytest.mark.parametrize("trial", range(40))
def test_laman_pebble_game_agrees_with_generic_rank(trial):
    rng = np.random.default_rng(trial)
    n = int(rng.integers(3, 14))
    e = random_graph(rng, n, rng.uniform(0.15, 0.7))
    x = rng.normal(size=(n, 2))  # generic with probability 1
    pg = ds.graphs.pebble_game(n, e)
    numeric = ds.graphs.rigidity_rank(x, e).rank if len(e) else 0
    assert pg.rank == numeric
    assert pg.rigid == ds.is_infinitesimally_rigid(x, e)
    assert pg.minimally_rigid == ds.graphs.is_minimally_rigid(x, e)


def test_laman_brute_force_count_condition():
    # Laman: m = 2n-3 and every k-subset spans <= 2k-3 edges, checked exhaustively
    rng = np.random.default_rng(5)
    for _ in range(60):
        n = int(rng.integers(3, 8))
        e = random_graph(rng, n, 0.6)
        ok = len(e) == 2 * n - 3
        for k in range(2, n + 1):
            for sub in itertools.combinations(range(n), k):
                s = set(sub)
                if sum(i in s and j in s for i, j in e) > 2 * k - 3:
                    ok = False
        assert ds.graphs.is_laman(n, e) == ok


@pytest.mark.parametrize("pattern", ["strip", "random"])
def test_triangle_composition_minimally_rigid(pattern):
    rng = np.random.default_rng(3)
    for t in [*range(1, 51), 80]:
        x, e = ds.graphs.triangle_composition(t, length=1.5, pattern=pattern, rng=rng)
        assert x.shape == (t + 2, 2) and e.shape == (2 * t + 1, 2)
        d = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1)
        np.testing.assert_allclose(d, 1.5, rtol=1e-12)  # equilateral triangles
        assert len(e) == 2 * len(x) - 3  # Corollary 1
        assert ds.graphs.is_minimally_rigid(x, e)
        assert ds.graphs.is_laman(len(x), e)
        # no two nodes coincide
        dist = np.linalg.norm(x[:, None] - x[None], axis=-1)
        assert dist[np.triu_indices(len(x), 1)].min() > 0.5


def test_rigidity_bad_input():
    with pytest.raises(ds.ParameterError, match="scaling must be one of"):
        ds.rigidity_matrix(SQUARE, SQ_EDGES, scaling="half")
    with pytest.raises(ds.errors.CoincidentAgentsError, match="agents 0 and 1 are coincident"):
        ds.graphs.normalized_rigidity_matrix([[0, 0], [0, 0], [1, 1]], [[0, 1], [1, 2]])
    with pytest.raises(ds.ParameterError, match="t must be >= 1"):
        ds.graphs.triangle_composition(0)
    with pytest.raises(ds.ParameterError, match=r"rng must be a numpy\.random\.Generator, an int"):
        ds.graphs.triangle_composition(3, pattern="random", rng="3")
