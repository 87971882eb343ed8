"""Initial conditions."""

import numpy as np
import pytest

import distswarm as ds


@pytest.mark.parametrize("n", [2, 6, 12, 50, 200])
@pytest.mark.parametrize("q", [1.05, 1.2, 1.51])
def test_random_connected_is_connected_and_separated(n, q):
    x = ds.random_connected(n, r=1.0, s=q, rng=np.random.default_rng(n))
    assert x.shape == (n, 2)
    g = ds.proximity_graph(x, q)
    assert ds.is_connected(n, g.edges)
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)[np.triu_indices(n, 1)]
    assert d.min() >= 0.2
    np.testing.assert_allclose(x.mean(axis=0), 0.0, atol=1e-12)


def test_random_connected_reproducible():
    a = ds.random_connected(30, r=1.0, s=1.3, rng=np.random.default_rng(5))
    b = ds.random_connected(30, r=1.0, s=1.3, rng=np.random.default_rng(5))
    c = ds.random_connected(30, r=1.0, s=1.3, rng=np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("kind, deg", [("triangular", 6), ("square", 4)])
def test_lattice_spacing_and_interior_degree(kind, deg):
    x = ds.lattice(100, spacing=2.0, kind=kind)
    g = ds.proximity_graph(x, 2.0 * 1.01)
    d = np.linalg.norm(x[g.edges[:, 0]] - x[g.edges[:, 1]], axis=1)
    np.testing.assert_allclose(d, 2.0, rtol=1e-12)
    assert g.degrees().max() == deg


def test_initial_bad_input():
    with pytest.raises(ds.ParameterError, match="n must be >= 2, got n=1"):
        ds.random_connected(1, r=1.0, s=1.5, rng=np.random.default_rng(0))
    with pytest.raises(ds.ParameterError, match=r"rng must be a numpy\.random\.Generator, an int"):
        ds.random_connected(5, r=1.0, s=1.5, rng=0.5)
    with pytest.raises(ds.ParameterError, match=r"rng must be .* got RandomState"):
        ds.random_connected(5, r=1.0, s=1.5, rng=np.random.RandomState(0))
    # one convention: an int seed is default_rng(seed)
    np.testing.assert_array_equal(
        ds.random_connected(5, r=1.0, s=1.5, rng=7),
        ds.random_connected(5, r=1.0, s=1.5, rng=np.random.default_rng(7)),
    )
    with pytest.raises(ds.ParameterError, match="max_link must be <= s"):
        ds.random_connected(5, r=1.0, s=1.5, rng=np.random.default_rng(0), max_link=2.0)
    with pytest.raises(ds.ParameterError, match="kind must be"):
        ds.lattice(5, spacing=1.0, kind="hex")
    with pytest.raises(ds.errors.CoincidentAgentsError, match="coincident agents 1 and 2"):
        ds.initial.as_positions([[0, 0], [1, 1], [1, 1]])
