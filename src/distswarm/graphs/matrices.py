"""Incidence and Laplacian matrices of an oriented graph (thesis §4.1.1, eq. 4.7).

Edge ``k = (i, j)`` has head ``i`` and tail ``j``: ``D[i, k] = +1``,
``D[j, k] = −1``. All matrices are :mod:`scipy.sparse` CSR arrays.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .._validate import check_edges, check_int

__all__ = ["edge_laplacian", "incidence_matrix", "laplacian", "weighted_laplacian"]


def _incidence(n: int, edges: np.ndarray) -> sp.csr_array:
    m = edges.shape[0]
    cols = np.repeat(np.arange(m), 2)
    rows = edges.ravel()
    vals = np.tile(np.array([1.0, -1.0]), m)
    return sp.csr_array((vals, (rows, cols)), shape=(n, m))


def incidence_matrix(n, edges) -> sp.csr_array:
    """Oriented incidence matrix ``D`` (thesis §4.1.1).

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list; row ``k = (i, j)`` makes ``i`` the head and ``j`` the tail.

    Returns
    -------
    scipy.sparse.csr_array, shape (n, m)
        ``D[i, k] = 1`` if ``i`` is the head of edge ``k``, ``−1`` if it is the
        tail, 0 otherwise; ``Dᵀx`` stacks the edge vectors ``z_k = x_i − x_j``.
    """
    n = check_int("n", n, minimum=1)
    return _incidence(n, check_edges(edges, n))


def laplacian(n, edges) -> sp.csr_array:
    """Graph Laplacian ``L = D Dᵀ``, shape (n, n) (thesis §4.1.1).

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list of integer node indices in ``[0, n)``, no self-loops
        (the orientation does not change ``L``).

    Returns
    -------
    scipy.sparse.csr_array, shape (n, n)
        ``L = D Dᵀ`` with ``D`` of :func:`incidence_matrix`: node degrees on the
        diagonal, −1 per edge off it.
    """
    D = incidence_matrix(n, edges)
    return (D @ D.T).tocsr()


def edge_laplacian(n, edges) -> sp.csr_array:
    """Edge Laplacian ``L_e = Dᵀ D``, shape (m, m) (thesis §4.1.1).

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Oriented edge list ``(head, tail)`` of integer node indices in
        ``[0, n)``, no self-loops.

    Returns
    -------
    scipy.sparse.csr_array, shape (m, m)
        ``L_e = Dᵀ D`` with ``D`` of :func:`incidence_matrix`.
    """
    D = incidence_matrix(n, edges)
    return (D.T @ D).tocsr()


def weighted_laplacian(n, edges, weights) -> sp.csr_array:
    """Weighted Laplacian ``L_w = D W Dᵀ`` with ``W = diag(weights)`` (thesis eq. 4.7).

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : array_like, shape (m, 2)
        Edge list.
    weights : array_like, shape (m,)
        Edge weights; may be negative (the aggregation weights
        ``w_ij = (‖z‖ − r)/‖z‖`` of eq. 4.6 are negative for edges shorter than r).

    Returns
    -------
    scipy.sparse.csr_array, shape (n, n)
        ``L_w = D W Dᵀ`` with ``D`` of :func:`incidence_matrix`: the sum of each
        node's edge weights on the diagonal, ``−w_k`` at both off-diagonal
        entries of edge k.

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid, or ``weights`` is not finite of shape (m,).
    """
    from ..errors import ParameterError

    D = incidence_matrix(n, edges)
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (D.shape[1],):
        raise ParameterError(f"weights must have shape ({D.shape[1]},), got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ParameterError("weights must be finite")
    return (D @ sp.diags_array(w) @ D.T).tocsr()
