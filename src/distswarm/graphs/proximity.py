"""The s-disk proximity graph (thesis §4.1.1, §4.2.1).

Agents i and j are neighbours when ``‖x_i − x_j‖ <= s`` (the neighbourhood
``N_i`` of §4.2.1 uses ``<=``). Edges are stored once, as ``(i, j)`` with
``i < j``, sorted lexicographically. This fixes the orientation used by every
matrix in :mod:`distswarm.graphs`: node ``i`` is the *head* (+1 in the
incidence matrix) and ``j`` the *tail* (−1), so the edge vector is
``z_k = x_i − x_j`` (thesis §4.1.1, ``z = Dᵀx``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .._validate import check_positions, check_positive

__all__ = ["ProximityGraph", "proximity_edges", "proximity_graph"]


def proximity_edges(x: np.ndarray, s: float) -> np.ndarray:
    """Edges of the s-disk graph of trusted positions.

    By the compiled cell list (:func:`distswarm._kernels.cell_edges`) unless the
    ``reference`` backend is selected (:func:`distswarm.kernels.use_backend`), then
    by the k-d tree (:func:`_kdtree_edges`); both give the same edges.

    Parameters
    ----------
    x : ndarray, shape (n, 2)
        Positions, already validated.
    s : float
        Sensing radius, already validated.

    Returns
    -------
    ndarray, shape (m, 2), int64
        Pairs ``i < j`` with ``‖x_i − x_j‖ <= s``, sorted lexicographically.
        Cost O(n + m) (cell list) or O(n log n + m) (k-d tree), memory O(n + m).
    """
    from .. import _kernels as kernels

    if kernels._compiled():
        try:
            return kernels.cell_edges(x, s)
        except kernels.GridSpanError:  # too spread for cells: the k-d tree has no such limit
            pass
    return _kdtree_edges(x, s)


def _kdtree_edges(x: np.ndarray, s: float) -> np.ndarray:
    """The reference: :meth:`scipy.spatial.cKDTree.query_pairs`, sorted."""
    if x.shape[0] < 2:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = cKDTree(x).query_pairs(s, output_type="ndarray").astype(np.int64, copy=False)
    if pairs.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return np.ascontiguousarray(pairs[order])


@dataclass(frozen=True)
class ProximityGraph:
    """An s-disk proximity graph over ``n`` agents.

    Made by :func:`proximity_graph`, which validates the positions; the
    constructor checks nothing.

    Parameters
    ----------
    n : int
        Number of nodes (agents).
    edges : ndarray, shape (m, 2), int64
        Edge list with ``i < j``, lexicographically sorted (fixed orientation,
        head ``i``, tail ``j``).
    s : float
        The sensing radius that built it.
    """

    n: int
    edges: np.ndarray
    s: float

    @property
    def m(self) -> int:
        """Number of edges."""
        return int(self.edges.shape[0])

    def degrees(self) -> np.ndarray:
        """Node degrees, shape (n,).

        Returns
        -------
        ndarray of int, shape (n,)
            The number of neighbours of each node.
        """
        return np.bincount(self.edges.ravel(), minlength=self.n)

    def neighbors(self, i: int) -> np.ndarray:
        """Sorted neighbour indices of node ``i``.

        Parameters
        ----------
        i : int
            A node, in ``[0, n)``.

        Returns
        -------
        ndarray of int, shape (k,)
            The nodes sharing an edge with ``i``, ascending (empty for an
            isolated node).
        """
        e = self.edges
        return np.sort(np.concatenate([e[e[:, 0] == i, 1], e[e[:, 1] == i, 0]]))


def proximity_graph(x, s) -> ProximityGraph:
    """Build the s-disk proximity graph of positions ``x``.

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Agent positions, one row per agent.
    s : float
        Sensing radius, > 0. Agents at distance ``<= s`` are neighbours.

    Returns
    -------
    ProximityGraph
        With ``edges`` (m × 2, ``i < j``) and ``n``.

    Notes
    -----
    Uses a cell list (or, with the reference backend, :class:`scipy.spatial.cKDTree`),
    never all pairs, so the cost is O(n + m) (O(n log n + m)).

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> g = ds.proximity_graph(np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]), 1.5)
    >>> g.n, g.m, g.edges.tolist()
    (3, 1, [[0, 1]])
    >>> g.degrees()
    array([1, 1, 0])
    """
    x = check_positions(x)
    s = check_positive("s", s)
    return ProximityGraph(n=x.shape[0], edges=proximity_edges(x, s), s=s)
