"""Connected components, connectivity and algebraic connectivity (thesis Def. 3)."""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components as _cc

from .._validate import check_edges, check_int
from .matrices import laplacian

__all__ = ["algebraic_connectivity", "connected_components", "is_connected"]


def _adjacency(n: int, edges: np.ndarray) -> sp.csr_array:
    m = edges.shape[0]
    return sp.csr_array((np.ones(m), (edges[:, 0], edges[:, 1])), shape=(n, n))


def _component_count(n: int, edges: np.ndarray) -> int:
    """Number of connected components of trusted input (compiled union-find, or SciPy's
    csgraph on the reference backend)."""
    from .. import _kernels as kernels

    if kernels._compiled():
        return int(kernels._component_total(n, np.ascontiguousarray(edges, dtype=np.int64)))
    return int(_cc(_adjacency(n, edges), directed=False, return_labels=False))


def connected_components(n, edges) -> tuple[int, np.ndarray]:
    """Connected components of an undirected graph.

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list of integer node indices in ``[0, n)``, no self-loops;
        orientation is ignored.

    Returns
    -------
    count : int
        Number of components.
    labels : ndarray, shape (n,), int
        Component label of each node, in ``[0, count)``.

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid.
    """
    n = check_int("n", n, minimum=1)
    edges = check_edges(edges, n)
    count, labels = _cc(_adjacency(n, edges), directed=False)
    return int(count), labels


def is_connected(n, edges) -> bool:
    """Whether the graph is connected (thesis Definition 3); a single node is.

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list of integer node indices in ``[0, n)``, no self-loops;
        orientation is ignored.

    Returns
    -------
    bool
        True if the graph has exactly one connected component.

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid.

    Examples
    --------
    >>> import distswarm as ds
    >>> ds.is_connected(3, [[0, 1], [1, 2]])
    True
    >>> ds.is_connected(3, [[0, 1]])
    False
    """
    n = check_int("n", n, minimum=1)
    return _component_count(n, check_edges(edges, n)) == 1


def algebraic_connectivity(n, edges) -> float:
    """Algebraic connectivity λ₂, the second-smallest eigenvalue of ``L = D Dᵀ``.

    Positive iff the graph is connected (Fiedler). Computed with a dense
    symmetric eigensolver, so meant for graphs up to a few thousand nodes;
    ``n = 1`` returns 0.

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list of integer node indices in ``[0, n)``, no self-loops.

    Returns
    -------
    float
        The λ₂ of :func:`distswarm.graphs.matrices.laplacian`, clipped below at 0
        (round-off); 0.0 for ``n = 1``.

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid.
    """
    n = check_int("n", n, minimum=1)
    if n == 1:
        return 0.0
    L = laplacian(n, edges).toarray()
    ev = scipy.linalg.eigh(L, eigvals_only=True, subset_by_index=[1, 1])
    return float(max(ev[0], 0.0))
