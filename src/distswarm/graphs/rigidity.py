"""Rigidity matrices and rigidity tests (thesis §4.1.2, §4.2.3, Theorem 2).

Positions are ``(n, 2)``; the stacked state is ``x.ravel()`` =
``[x_1, y_1, x_2, y_2, …]``, matching the column order of ``Dᵀ ⊗ I₂``.
Edge ``k = (i, j)`` has edge vector ``z_k = x_i − x_j`` (head ``i``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._validate import check_edges, check_int, check_positions
from ..errors import CoincidentAgentsError, ParameterError

__all__ = [
    "PebbleGameResult",
    "RankResult",
    "edge_lengths",
    "edge_vectors",
    "is_generically_rigid",
    "is_infinitesimally_rigid",
    "is_laman",
    "is_minimally_rigid",
    "normalized_rigidity_matrix",
    "numerical_rank",
    "pebble_game",
    "rigidity_matrix",
    "rigidity_rank",
    "triangle_composition",
]

_SCALINGS = ("thesis", "jacobian")


def edge_vectors(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Edge vectors ``z_k = x_i − x_j`` of trusted input, shape (m, 2) (``z = Dᵀx``).

    Parameters
    ----------
    x : ndarray, shape (n, 2)
        Positions (trusted: not validated).
    edges : ndarray, shape (m, 2)
        Integer edge list ``(i, j)``, head ``i`` and tail ``j`` (trusted).

    Returns
    -------
    ndarray, shape (m, 2)
        Row k is ``x_i − x_j`` for edge ``k = (i, j)``.
    """
    return x[edges[:, 0]] - x[edges[:, 1]]


def edge_lengths(x: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge vectors ``z_k = x_i − x_j`` (m, 2) and lengths ``‖z_k‖`` (m,) of trusted input.

    Parameters
    ----------
    x : ndarray, shape (n, 2)
        Positions (trusted: not validated).
    edges : ndarray, shape (m, 2)
        Integer edge list ``(i, j)``, head ``i`` and tail ``j`` (trusted).

    Returns
    -------
    z : ndarray, shape (m, 2)
        Edge vectors, as :func:`edge_vectors`.
    d : ndarray, shape (m,)
        Edge lengths ``‖z_k‖``, all > 0.

    Raises
    ------
    CoincidentAgentsError
        If an edge has zero length (its direction ``b_k`` is undefined).
    """
    z = edge_vectors(x, edges)
    d = np.sqrt(np.einsum("ij,ij->i", z, z))
    if d.size and not d.min() > 0.0:
        k = int(np.argmin(d))
        i, j = (int(v) for v in edges[k])
        raise CoincidentAgentsError(
            f"agents {i} and {j} are coincident (distance {float(d[k])!r}): the direction "
            "between them is undefined (thesis eq. 4.12)",
            i,
            j,
        )
    return z, d


def _edge_rows(n: int, edges: np.ndarray, rows: np.ndarray) -> sp.csr_array:
    """Sparse m × 2n matrix with ``rows[k]`` at node i's columns and ``−rows[k]`` at j's."""
    m = edges.shape[0]
    i, j = edges[:, 0], edges[:, 1]
    cols = np.stack([2 * i, 2 * i + 1, 2 * j, 2 * j + 1], axis=1).ravel()
    vals = np.concatenate([rows, -rows], axis=1).ravel()
    rix = np.repeat(np.arange(m), 4)
    return sp.csr_array((vals, (rix, cols)), shape=(m, 2 * n))


def rigidity_matrix(x, edges, *, scaling: str = "thesis") -> sp.csr_array:
    """Rigidity matrix ``R(x)`` (thesis eq. 4.2).

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Node positions.
    edges : array_like, shape (m, 2)
        Oriented edge list (head, tail).
    scaling : {"thesis", "jacobian"}, keyword-only
        ``"thesis"`` returns ``diag(z_kᵀ)(Dᵀ ⊗ I₂)`` as printed in eq. (4.2),
        which is *half* the Jacobian of the squared-length edge function
        ``E(x) = (‖z_1‖², …, ‖z_m‖²)``; ``"jacobian"`` returns ``∂E/∂x``
        (twice the former). The rank, and so every rigidity test, is the same.

    Returns
    -------
    scipy.sparse.csr_array, shape (m, 2n)
        Row k holds ``z_kᵀ`` in node i's columns and ``−z_kᵀ`` in node j's.

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> x = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]])
    >>> R = ds.rigidity_matrix(x, [[0, 1], [0, 2], [1, 2]])
    >>> R.shape
    (3, 6)
    >>> R.toarray()[0]
    array([-1.,  0.,  1.,  0.,  0.,  0.])
    """
    if scaling not in _SCALINGS:
        raise ParameterError(f"scaling must be one of {_SCALINGS}, got scaling={scaling!r}")
    x = check_positions(x)
    edges = check_edges(edges, x.shape[0])
    z = edge_vectors(x, edges)
    if scaling == "jacobian":
        z = 2.0 * z
    return _edge_rows(x.shape[0], edges, z)


def normalized_rigidity_matrix(x, edges) -> sp.csr_array:
    """Normalized rigidity matrix ``A(x) = diag(b_kᵀ)(Dᵀ ⊗ I₂)`` (thesis eq. 4.3).

    ``A(x) = ∂F/∂x`` for ``F(x) = (‖z_1‖, …, ‖z_m‖)``; row k holds the unit edge
    vector ``b_k = z_k/‖z_k‖`` at the head and ``−b_k`` at the tail (eq. 4.17).

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Node positions, finite.
    edges : array_like, shape (m, 2)
        Oriented edge list (head, tail) of integer node indices in ``[0, n)``.

    Returns
    -------
    scipy.sparse.csr_array, shape (m, 2n)
        Row k holds ``b_kᵀ`` in the head's columns and ``−b_kᵀ`` in the tail's.

    Raises
    ------
    CoincidentAgentsError
        If an edge has zero length (``b_k`` undefined).
    ParameterError
        If ``x`` or ``edges`` is malformed.
    """
    x = check_positions(x)
    edges = check_edges(edges, x.shape[0])
    z, d = edge_lengths(x, edges)
    b = z / d[:, None]
    return _edge_rows(x.shape[0], edges, b)


@dataclass(frozen=True)
class RankResult:
    """Numerical rank of a matrix with the evidence behind it.

    Made by :func:`numerical_rank` and :func:`rigidity_rank`.

    Parameters
    ----------
    rank : int
        Number of singular values above ``tol``.
    singular_values : ndarray
        All singular values, descending.
    tol : float
        The threshold used.
    gap : float
        ``σ_rank / σ_{rank+1}``, the ratio across the cut (``inf`` when nothing
        lies below the cut, ``nan`` for rank 0). A large gap (say > 1e6) means
        the rank is unambiguous; a gap near 1 means the configuration is close
        to a rank change and the answer depends on ``tol``.
    """

    rank: int
    singular_values: np.ndarray
    tol: float
    gap: float


def numerical_rank(M, *, tol: float | None = None) -> RankResult:
    """Numerical rank by SVD, reporting the singular-value gap.

    Parameters
    ----------
    M : array_like or sparse matrix, shape (p, q)
        Densified for the SVD: meant for frameworks up to a few thousand nodes.
    tol : float, optional, keyword-only
        Threshold; default ``σ_max · max(p, q) · eps`` (as :func:`numpy.linalg.matrix_rank`).

    Returns
    -------
    RankResult
        The number of singular values above the threshold, all of them, the
        threshold used and the gap across it (rank 0, gap ``nan`` for an empty
        matrix).

    Raises
    ------
    ParameterError
        If ``M`` is not two-dimensional or ``tol`` is not finite and >= 0.
    """
    A = M.toarray() if sp.issparse(M) else np.asarray(M, dtype=np.float64)
    if A.ndim != 2:
        raise ParameterError(f"M must be two-dimensional, got shape {A.shape}")
    if A.size == 0:
        return RankResult(0, np.zeros(0), 0.0, float("nan"))
    sv = np.linalg.svd(A, compute_uv=False)
    if tol is None:
        tol = float(sv.max(initial=0.0) * max(A.shape) * np.finfo(np.float64).eps)
    elif not (np.isfinite(tol) and tol >= 0):
        raise ParameterError(f"tol must be finite and >= 0, got tol={tol!r}")
    rank = int(np.sum(sv > tol))
    if rank == 0:
        gap = float("nan")
    elif rank == sv.size:
        gap = float("inf")
    else:
        gap = float(sv[rank - 1] / sv[rank]) if sv[rank] > 0 else float("inf")
    return RankResult(rank, sv, float(tol), gap)


def rigidity_rank(x, edges, *, tol: float | None = None) -> RankResult:
    """Numerical rank of ``R(x)`` (thesis eq. 4.2) with its singular-value gap.

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Node positions, finite.
    edges : array_like, shape (m, 2)
        Oriented edge list (head, tail) of integer node indices in ``[0, n)``.
    tol : float, optional, keyword-only
        Singular-value threshold of :func:`numerical_rank`; default
        ``σ_max · max(m, 2n) · eps``.

    Returns
    -------
    RankResult
        The rank of :func:`rigidity_matrix` (``scaling="thesis"``), its singular
        values, the threshold used and the gap across it.

    Raises
    ------
    ParameterError
        If ``x``, ``edges`` or ``tol`` is invalid.
    """
    return numerical_rank(rigidity_matrix(x, edges), tol=tol)


def _target_rank(n: int) -> int:
    # 2n - 3 for n >= 2; a single node is trivially rigid.
    return max(2 * n - 3, 0)


def is_infinitesimally_rigid(x, edges, *, tol: float | None = None) -> bool:
    """Infinitesimal rigidity: ``rank R(x) = 2n − 3`` (thesis Definition 7).

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Node positions, finite.
    edges : array_like, shape (m, 2)
        Oriented edge list (head, tail) of integer node indices in ``[0, n)``.
    tol : float, optional, keyword-only
        Singular-value threshold of :func:`numerical_rank`; default
        ``σ_max · max(m, 2n) · eps``.

    Returns
    -------
    bool
        Whether :func:`rigidity_rank` equals ``2n − 3`` (0 for a single node).

    Raises
    ------
    ParameterError
        If ``x``, ``edges`` or ``tol`` is invalid.

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> x = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]])
    >>> ds.is_infinitesimally_rigid(x, [[0, 1], [0, 2], [1, 2]])
    True
    >>> ds.is_infinitesimally_rigid(x, [[0, 1], [1, 2]])
    False
    """
    x = check_positions(x)
    return rigidity_rank(x, edges, tol=tol).rank == _target_rank(x.shape[0])


def is_minimally_rigid(x, edges, *, tol: float | None = None) -> bool:
    """Minimal infinitesimal rigidity (thesis §4.2.3).

    Rigid, and removing any edge makes it flexible. Equivalent to
    ``rank R(x) = m = 2n − 3`` (every row of R independent and rigid).

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Node positions, finite.
    edges : array_like, shape (m, 2)
        Oriented edge list (head, tail) of integer node indices in ``[0, n)``.
    tol : float, optional, keyword-only
        Singular-value threshold of :func:`numerical_rank`; default
        ``σ_max · max(m, 2n) · eps``.

    Returns
    -------
    bool
        Whether ``m = 2n − 3`` and :func:`rigidity_rank` equals it.

    Raises
    ------
    ParameterError
        If ``x``, ``edges`` or ``tol`` is invalid.
    """
    x = check_positions(x)
    edges = check_edges(edges, x.shape[0])
    target = _target_rank(x.shape[0])
    return edges.shape[0] == target and rigidity_rank(x, edges, tol=tol).rank == target


@dataclass(frozen=True)
class PebbleGameResult:
    """Outcome of the (2, 3) pebble game.

    Made by :func:`pebble_game`.

    Parameters
    ----------
    independent : ndarray of bool, shape (m,)
        Whether edge k was accepted as independent (in input order).
    rank : int
        Number of independent edges: the generic rank of the rigidity matrix.
    n : int
        Number of nodes.
    """

    independent: np.ndarray
    rank: int
    n: int

    @property
    def rigid(self) -> bool:
        """Generic rigidity in the plane (rank = 2n − 3)."""
        return self.rank == _target_rank(self.n)

    @property
    def minimally_rigid(self) -> bool:
        """Laman graph: rigid and every edge independent."""
        return self.rigid and bool(self.independent.all())


def pebble_game(n, edges) -> PebbleGameResult:
    """Jacobs-Hendrickson (2, 3) pebble game: Laman's condition in O(n·m).

    Each node holds two pebbles; an edge is independent when four pebbles can be
    gathered on its two ends. The accepted edges form a maximal set satisfying
    Laman's count (every subset of k >= 2 nodes spans at most 2k − 3 of them),
    so their number is the rank of ``R(x)`` for generic positions ``x``.
    Parallel edges are accepted at most once.

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : array_like, shape (m, 2)
        Undirected edge list.

    Returns
    -------
    PebbleGameResult
        Which edges were accepted as independent (in input order), their
        number (the generic rank of the rigidity matrix) and ``n``.

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid.
    """
    n = check_int("n", n, minimum=1)
    edges = check_edges(edges, n)
    pebbles = np.full(n, 2, dtype=np.int64)
    out: list[list[int]] = [[] for _ in range(n)]  # pebble directions: a -> b covers {a, b}

    def gather(root: int, other: int) -> bool:
        """Move one pebble to ``root`` along a directed path, not taking ``other``'s."""
        parent = {root: -1, other: -1}
        stack = [root]
        while stack:
            a = stack.pop()
            for b in out[a]:
                if b in parent:
                    continue
                parent[b] = a
                if pebbles[b] > 0:
                    # reverse the path root -> ... -> b
                    pebbles[b] -= 1
                    pebbles[root] += 1
                    while b != root:
                        a2 = parent[b]
                        out[a2].remove(b)
                        out[b].append(a2)
                        b = a2
                    return True
                stack.append(b)
        return False

    independent = np.zeros(edges.shape[0], dtype=bool)
    for k, (u, v) in enumerate(edges.tolist()):
        while pebbles[u] + pebbles[v] < 4:
            if not (gather(u, v) or gather(v, u)):
                break
        if pebbles[u] + pebbles[v] >= 4:
            if pebbles[u] > 0:
                pebbles[u] -= 1
                out[u].append(v)
            else:
                pebbles[v] -= 1
                out[v].append(u)
            independent[k] = True
    return PebbleGameResult(independent, int(independent.sum()), n)


def is_generically_rigid(n, edges) -> bool:
    """Generic rigidity of a graph in the plane by Laman's condition (pebble game).

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list of integer node indices in ``[0, n)``, no self-loops
        (undirected; parallel edges count once).

    Returns
    -------
    bool
        Whether :func:`pebble_game` finds ``2n − 3`` independent edges (a single
        node is rigid).

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid.
    """
    return pebble_game(n, edges).rigid


def is_laman(n, edges) -> bool:
    """Whether the graph is a Laman graph: m = 2n − 3 edges, all independent (minimally rigid).

    Parameters
    ----------
    n : int
        Number of nodes, >= 1.
    edges : array_like, shape (m, 2)
        Edge list of integer node indices in ``[0, n)``, no self-loops
        (undirected; parallel edges count once).

    Returns
    -------
    bool
        Whether the graph is generically rigid and every edge is independent
        in :func:`pebble_game`.

    Raises
    ------
    ParameterError
        If ``n`` or ``edges`` is invalid.
    """
    return pebble_game(n, edges).minimally_rigid


def triangle_composition(t, *, length: float = 1.0, pattern: str = "strip", rng=None):
    """The minimally rigid framework of thesis Theorem 2 (Fig. 4.5).

    Start from one equilateral triangle of side ``length``; each further
    triangle adds one node and two edges of that length onto an existing edge,
    on the side away from the triangle already there. ``t`` triangles give
    ``t + 2`` nodes and ``2t + 1`` edges (Corollary 1: ``m = 2n − 3``).

    Parameters
    ----------
    t : int
        Number of triangles, >= 1.
    length : float, keyword-only
        Side length ℓ, > 0.
    pattern : {"strip", "random"}, keyword-only
        ``"strip"`` glues each triangle to the last edge added (a straight
        triangular strip). ``"random"`` glues it to a random boundary edge whose
        new apex lands on a free lattice site (an α-lattice patch).
    rng : numpy.random.Generator, optional
        Required for ``pattern="random"``.

    Returns
    -------
    x : ndarray, shape (t + 2, 2)
        Node positions, the first triangle's base from the origin along +x.
    edges : ndarray, shape (2t + 1, 2)
        The edge list (int64), each with ``i < j``, sorted.
    """
    from .._validate import check_positive, check_rng

    t = check_int("t", t, minimum=1)
    ell = check_positive("length", length)
    if pattern not in ("strip", "random"):
        raise ParameterError(f"pattern must be 'strip' or 'random', got pattern={pattern!r}")
    h = np.sqrt(3.0) / 2.0
    pts = [np.array([0.0, 0.0]), np.array([ell, 0.0]), np.array([ell / 2, ell * h])]
    edges = [(0, 1), (0, 2), (1, 2)]
    # each edge remembers the apex of the triangle it bounds, to glue on the other side
    apex = {(0, 1): 2, (0, 2): 1, (1, 2): 0}
    if pattern == "random":
        rng = check_rng(rng)
    occupied = {_site_key(p, ell) for p in pts}
    for _ in range(t - 1):
        if pattern == "strip":
            candidates = [edges[-1]]
        else:
            candidates = [e for e in edges if e in apex]
            rng.shuffle(candidates)
        for a, b in candidates:
            c = apex.get((a, b))
            if c is None:
                continue
            new = pts[a] + pts[b] - pts[c]  # reflect the old apex across edge (a, b)
            key = _site_key(new, ell)
            if key in occupied:
                continue
            k = len(pts)
            pts.append(new)
            occupied.add(key)
            del apex[(a, b)]
            apex[(a, k)] = b
            apex[(b, k)] = a
            edges.extend([(a, k), (b, k)])
            break
        else:  # pragma: no cover - the lattice always has a free boundary site
            raise RuntimeError("no free edge to glue a triangle to")
    e = np.array(sorted(tuple(sorted(p)) for p in edges), dtype=np.int64)
    return np.array(pts), e


def _site_key(p: np.ndarray, ell: float) -> tuple[int, int]:
    # triangular-lattice sites are (i + j/2, j*sqrt(3)/2)*ell: round to integer coordinates
    j = round(p[1] / (ell * np.sqrt(3.0) / 2.0))
    i = round(p[0] / ell - j / 2.0)
    return int(i), int(j)
