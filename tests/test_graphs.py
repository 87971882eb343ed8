"""Proximity graphs, incidence and Laplacian matrices, connectivity (thesis §4.1.1)."""

import itertools

import networkx as nx
import numpy as np
import pytest

import distswarm as ds
from conftest import clustered_swarm, random_swarm
from tolerances import EXACT


def brute_force_edges(x, s):
    n = len(x)
    return np.array(
        [
            (i, j)
            for i, j in itertools.combinations(range(n), 2)
            if np.linalg.norm(x[i] - x[j]) <= s
        ],
        dtype=np.int64,
    ).reshape(-1, 2)


@pytest.mark.parametrize("n", [2, 5, 40, 300])
@pytest.mark.parametrize("kind", ["random", "clustered"])
def test_proximity_graph_equals_brute_force(rng, n, kind):
    x = random_swarm(rng, n) if kind == "random" else clustered_swarm(rng, n)
    g = ds.proximity_graph(x, 1.5)
    assert g.n == n
    np.testing.assert_array_equal(g.edges, brute_force_edges(x, 1.5))
    assert np.all(g.edges[:, 0] < g.edges[:, 1])


def test_proximity_graph_includes_distance_exactly_s():
    x = np.array([[0.0, 0.0], [1.5, 0.0], [3.0000001, 0.0]])
    np.testing.assert_array_equal(ds.proximity_graph(x, 1.5).edges, [[0, 1]])


def test_proximity_graph_degrees_and_neighbors(rng):
    x = random_swarm(rng, 50)
    g = ds.proximity_graph(x, 1.5)
    G = nx.Graph()
    G.add_nodes_from(range(50))
    G.add_edges_from(g.edges.tolist())
    np.testing.assert_array_equal(g.degrees(), [G.degree(i) for i in range(50)])
    np.testing.assert_array_equal(g.neighbors(7), sorted(G.neighbors(7)))


def test_incidence_matrix_fig_4_3_orientation():
    """The thesis' printed E of Fig. 4.3 (§4.1.3), typed in, against the matrix built from
    its edges read off E's columns (head +1, tail −1); z = Dᵀx = x_head − x_tail."""
    printed = np.array(
        [
            [1, 0, 0, -1, 1, 0],
            [-1, 1, 0, 0, 0, 1],
            [0, -1, 1, 0, -1, 0],
            [0, 0, -1, 1, 0, -1],
        ]
    )
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]])  # (head, tail)
    D = ds.graphs.incidence_matrix(4, edges).toarray()
    np.testing.assert_array_equal(D, printed)
    x = np.arange(8.0).reshape(4, 2) ** 2
    z = D.T @ x
    np.testing.assert_array_equal(z, x[edges[:, 0]] - x[edges[:, 1]])


@pytest.mark.parametrize("n", [3, 6, 11])
def test_laplacian_closed_forms(n):
    # complete graph: eigenvalues 0 (once) and n (n-1 times)
    K = np.array(list(itertools.combinations(range(n), 2)))
    ev = np.linalg.eigvalsh(ds.graphs.laplacian(n, K).toarray())
    np.testing.assert_allclose(ev, [0] + [n] * (n - 1), atol=EXACT * n)
    # cycle: 2 - 2 cos(2 pi k / n)
    C = np.array([(k, (k + 1) % n) for k in range(n)])
    ev = np.linalg.eigvalsh(ds.graphs.laplacian(n, C).toarray())
    np.testing.assert_allclose(
        ev, np.sort(2 - 2 * np.cos(2 * np.pi * np.arange(n) / n)), atol=1e-12
    )
    assert ds.graphs.algebraic_connectivity(n, C) == pytest.approx(
        2 - 2 * np.cos(2 * np.pi / n), abs=1e-12
    )
    # path graph: 2 - 2 cos(pi k / n)
    P = np.array([(k, k + 1) for k in range(n - 1)])
    assert ds.graphs.algebraic_connectivity(n, P) == pytest.approx(
        2 - 2 * np.cos(np.pi / n), abs=1e-12
    )


def test_laplacian_edge_laplacian_weighted_against_networkx(rng):
    x = random_swarm(rng, 30)
    e = ds.proximity_graph(x, 1.5).edges
    G = nx.Graph()
    G.add_nodes_from(range(30))
    G.add_edges_from(e.tolist())
    L = ds.graphs.laplacian(30, e).toarray()
    np.testing.assert_array_equal(L, nx.laplacian_matrix(G, nodelist=range(30)).toarray())
    D = ds.graphs.incidence_matrix(30, e).toarray()
    np.testing.assert_array_equal(ds.graphs.edge_laplacian(30, e).toarray(), D.T @ D)
    w = rng.normal(size=len(e))
    for (i, j), wk in zip(e, w, strict=True):
        G[i][j]["weight"] = wk
    Lw = ds.graphs.weighted_laplacian(30, e, w).toarray()
    np.testing.assert_allclose(
        Lw, nx.laplacian_matrix(G, nodelist=range(30), weight="weight").toarray(), atol=EXACT
    )


def test_connected_components_against_networkx(rng):
    x = clustered_swarm(rng, 200, clusters=6)
    e = ds.proximity_graph(x, 1.0).edges
    G = nx.Graph()
    G.add_nodes_from(range(200))
    G.add_edges_from(e.tolist())
    count, labels = ds.graphs.connected_components(200, e)
    assert count == nx.number_connected_components(G)
    for comp in nx.connected_components(G):
        assert len({labels[i] for i in comp}) == 1
    assert ds.is_connected(200, e) == nx.is_connected(G)
    lam = ds.graphs.algebraic_connectivity(200, e)
    assert (lam > 1e-9) == nx.is_connected(G)


def test_algebraic_connectivity_against_networkx(rng):
    x = random_swarm(rng, 40, spread=5.0)
    e = ds.proximity_graph(x, 1.5).edges
    G = nx.Graph(e.tolist())
    assert nx.is_connected(G)
    assert ds.graphs.algebraic_connectivity(40, e) == pytest.approx(
        nx.algebraic_connectivity(G, method="tracemin_lu", tol=1e-12), rel=1e-8
    )


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: ds.proximity_graph(np.zeros((2, 5)), 1.0), r"shape \(n, 2\).*agents must be rows"),
        (lambda: ds.proximity_graph([[0, 0], [np.nan, 1]], 1.0), r"x\[1, 0\]=nan"),
        (lambda: ds.proximity_graph([[0, 0], [1, 1]], 0.0), r"s must be > 0, got s=0.0"),
        (lambda: ds.graphs.incidence_matrix(3, [[0, 3]]), r"\[0, 3\), got node 3"),
        (lambda: ds.graphs.incidence_matrix(3, [[1, 1]]), r"self-loops"),
        (
            lambda: ds.graphs.weighted_laplacian(3, [[0, 1]], [1.0, 2.0]),
            r"weights must have shape \(1,\)",
        ),
    ],
)
def test_graph_bad_input(call, match):
    with pytest.raises(ds.ParameterError, match=match):
        call()
