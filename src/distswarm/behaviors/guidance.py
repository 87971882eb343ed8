"""Probabilistic guidance over bins, thesis eqs. (2.2)-(2.5): a baseline of Ch. 2.

A Markov chain ``x(t+1) = M x(t)`` (eq. 2.5) over m bins, ``M`` column-stochastic,
``M_ij = P(next in bin i | now in bin j)`` (eq. 2.4), built by Metropolis-Hastings
for a target ``π`` from a proposal ``K`` that moves between adjacent allowed bins
(Açıkmeşe and Bayard, "A Markov chain approach to probabilistic swarm guidance",
ACC 2012; the thesis' "Akmee and Bayard"):
``M_ij = K_ij min(1, π_i K_ji / (π_j K_ij))`` for i ≠ j, ``M_jj = 1 − Σ_{i≠j} M_ij``.
Each agent draws its next bin from column ``M[:, j]`` of its bin j, independently:
it must know its bin (§2.4.2).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components

from .._validate import check_rng
from ..errors import ParameterError

__all__ = [
    "GuidanceChain",
    "grid_proposal",
    "grid_target",
    "keep_out_mask",
    "metropolis_hastings",
]


def keep_out_mask(rows: int, cols: int, kind: str) -> np.ndarray:
    """Keep-out bins of a ``rows × cols`` grid, row-major.

    Parameters
    ----------
    rows, cols : int
        The grid.
    kind : {"none", "wall"}
        ``"wall"``: the middle column's middle half of the rows (an obstacle the
        agents go around).

    Returns
    -------
    ndarray of bool, shape (rows·cols,)
        True on the keep-out bins (none for ``"none"``).

    Raises
    ------
    ParameterError
        If ``kind`` is neither, or ``"wall"`` has ``cols < 3``.
    """
    mask = np.zeros((rows, cols), dtype=bool)
    if kind == "wall":
        if cols < 3:
            raise ParameterError(f"keep_out='wall' needs cols >= 3, got cols={cols}")
        mask[rows // 4 : rows - rows // 4, cols // 2] = True
    elif kind != "none":
        raise ParameterError(f"keep_out must be 'none' or 'wall', got keep_out={kind!r}")
    return mask.ravel()


def grid_target(rows: int, cols: int, kind: str, keep_out: np.ndarray) -> np.ndarray:
    """A target distribution over the allowed bins of a grid.

    Parameters
    ----------
    rows, cols : int
        The grid.
    kind : {"ring", "blob", "uniform"}
        The shape, below.
    keep_out : ndarray of bool, shape (rows·cols,)
        Bins given no mass.

    Returns
    -------
    ndarray, shape (rows·cols,)
        ``"uniform"``; ``"ring"``: weight ``exp(−(ρ − R)²/(2w²))`` of the distance ρ of a
        bin's centre from the grid's centre, ``R`` a third of the smaller side, ``w`` a
        tenth of it, plus 1 % uniform; ``"blob"``: a Gaussian around the top-right
        quarter's centre, plus 1 % uniform. Zero on keep-out bins; sums to 1.

    Raises
    ------
    ParameterError
        If ``kind`` is not one of the three.
    """
    yy, xx = np.mgrid[0:rows, 0:cols].astype(float) + 0.5
    side = min(rows, cols)
    if kind == "uniform":
        w = np.ones((rows, cols))
    elif kind == "ring":
        rho = np.hypot(xx - cols / 2, yy - rows / 2)
        w = np.exp(-((rho - side / 3) ** 2) / (2 * (side / 10) ** 2)) + 0.01
    elif kind == "blob":
        w = np.exp(-((xx - 0.75 * cols) ** 2 + (yy - 0.75 * rows) ** 2) / (2 * (side / 8) ** 2))
        w += 0.01
    else:
        raise ParameterError(f"target must be ring, blob or uniform, got target={kind!r}")
    w = w.ravel()
    w[keep_out] = 0.0
    return w / w.sum()


def grid_proposal(rows: int, cols: int, keep_out=None, laziness: float = 0.0) -> np.ndarray:
    """The proposal ``K``: from an allowed bin, uniform over itself and its allowed
    4-neighbours (column-stochastic, ``K_ij`` = P(propose i | at j)), mixed with the
    identity by ``laziness``; keep-out columns are the identity.

    Parameters
    ----------
    rows, cols : int
        The grid, row-major bins.
    keep_out : array_like of bool, shape (rows·cols,), optional
        Bins never proposed (default none).
    laziness : float
        ``K = (1 − l) K + l I``, 0 <= l < 1 (default 0).

    Returns
    -------
    ndarray, shape (m, m)
        The column-stochastic proposal ``K``, ``m = rows·cols``.
    """
    m = rows * cols
    bad = np.zeros(m, dtype=bool) if keep_out is None else np.asarray(keep_out, dtype=bool)
    K = np.zeros((m, m))
    for j in range(m):
        if bad[j]:
            K[j, j] = 1.0
            continue
        r, c = divmod(j, cols)
        moves = [j]
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            rr, cc = r + dr, c + dc
            if 0 <= rr < rows and 0 <= cc < cols and not bad[rr * cols + cc]:
                moves.append(rr * cols + cc)
        K[moves, j] = 1.0 / len(moves)
    return (1.0 - laziness) * K + laziness * np.eye(m)


def metropolis_hastings(pi, K, keep_out=None) -> np.ndarray:
    """The Metropolis-Hastings chain ``M`` with stationary ``π`` from proposal ``K``.

    Parameters
    ----------
    pi : array_like, shape (m,)
        Target distribution: non-negative, sums to 1.
    K : array_like, shape (m, m)
        Column-stochastic proposal, ``K_ij`` = P(propose i | at j), with
        ``K_ij > 0`` iff ``K_ji > 0`` between bins of positive mass.
    keep_out : array_like of bool, shape (m,), optional
        Bins no agent may end in: ``pi`` must put no mass there.

    Returns
    -------
    ndarray, shape (m, m)
        ``M_ij = K_ij min(1, π_i K_ji / (π_j K_ij))`` (i ≠ j), ``M_jj = 1 − Σ_{i≠j} M_ij``;
        columns of zero-mass bins keep ``K``'s moves (an agent there moves as ``K``
        proposes, and reaches the support). ``M π = π`` and ``M_ij π_j = M_ji π_i``
        (detailed balance).

    Raises
    ------
    ParameterError
        If ``pi`` is not a distribution or puts mass on a keep-out bin, ``K`` is not
        column-stochastic or proposes a keep-out bin from another bin, a zero-mass
        bin (not keep-out) cannot reach the support of ``pi`` under ``K``, or the
        support of ``pi`` is not one class of ``K`` (π unreachable from some bin of it).
    """
    pi = np.asarray(pi, dtype=float)
    K = np.asarray(K, dtype=float)
    m = pi.shape[0]
    if pi.ndim != 1 or K.shape != (m, m):
        raise ParameterError(f"K must be (m, m) for pi of shape (m,), got {K.shape}, {pi.shape}")
    if not np.all(np.isfinite(pi)) or pi.min() < 0:
        raise ParameterError(f"pi must be non-negative and finite, got min(pi)={float(pi.min())!r}")
    if abs(pi.sum() - 1.0) > 1e-9:
        raise ParameterError(f"pi must sum to 1, got sum(pi)={float(pi.sum())!r}")
    if keep_out is not None:
        bad = np.flatnonzero(np.asarray(keep_out, dtype=bool) & (pi > 0))
        if bad.size:
            raise ParameterError(
                f"pi puts mass on keep-out bin(s) {', '.join(map(str, bad[:5].tolist()))}"
                f" (pi[{bad[0]}]={float(pi[bad[0]])!r}): the target must be 0 there"
            )
    if not np.isfinite(K).all() or K.min() < 0 or np.abs(K.sum(axis=0) - 1.0).max() > 1e-9:
        raise ParameterError("K must be column-stochastic (non-negative, columns sum to 1)")
    sup = pi > 0
    Ks = K[np.ix_(sup, sup)]
    if np.any((Ks > 0) != (Ks.T > 0)):
        raise ParameterError(
            "K must propose j from i wherever it proposes i from j (K_ij > 0 iff K_ji > 0)"
        )
    k, labels = connected_components(csr_array(Ks > 0), directed=True, connection="strong")
    if k > 1:
        sizes = np.bincount(labels)
        raise ParameterError(
            f"the proposal leaves pi unreachable: its support splits into {k} classes of "
            f"{', '.join(map(str, sizes))} bins that K does not join"
        )
    if keep_out is not None:
        ko = np.asarray(keep_out, dtype=bool)
        into = K[np.ix_(ko, ~ko)] > 0
        if into.any():
            i, j = np.argwhere(into)[0]
            bi, bj = np.flatnonzero(ko)[i], np.flatnonzero(~ko)[j]
            raise ParameterError(
                f"K proposes keep-out bin {bi} from bin {bj} (K[{bi}, {bj}]={K[bi, bj]!r})"
            )
    else:
        ko = np.zeros(m, dtype=bool)
    stray = ~sup & ~ko  # zero-mass bins an agent may be in: each must lead to the support
    if stray.any():
        from scipy.sparse.csgraph import shortest_path

        hops = shortest_path(csr_array((K > 0).T), unweighted=True, indices=np.flatnonzero(stray))
        lost = ~np.isfinite(hops[:, sup]).any(axis=1)
        if lost.any():
            b = np.flatnonzero(stray)[lost][0]
            raise ParameterError(
                f"the proposal leaves pi unreachable from bin {b}: no path of K leads from it "
                "into the support of pi"
            )
    M = np.zeros((m, m))
    pj = pi[None, :]
    pi_i = pi[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(K > 0, (pi_i * K.T) / (pj * K), 0.0)
    acc = np.minimum(1.0, ratio)
    M = np.where(K > 0, K * acc, 0.0)
    # a zero-mass bin j: pj = 0, ratio inf -> accept every move (into the support or not)
    zero = ~sup
    M[:, zero] = K[:, zero]
    np.fill_diagonal(M, 0.0)
    M[np.diag_indices(m)] = 1.0 - M.sum(axis=0)
    return M


class GuidanceChain:
    """A column-stochastic chain ``M`` ready for agents to sample their next bins (eq. 2.5).

    Parameters
    ----------
    M : ndarray, shape (m, m)
        Column-stochastic.
    """

    def __init__(self, M):
        self.M = np.asarray(M, dtype=float)
        m = self.M.shape[0]
        nz = self.M > 0
        width = int(nz.sum(axis=0).max())
        self.targets = np.zeros((m, width), dtype=np.int64)
        self.cum = np.ones((m, width))
        for j in range(m):
            idx = np.flatnonzero(nz[:, j])
            self.targets[j, : idx.size] = idx
            self.targets[j, idx.size :] = idx[-1]
            c = np.cumsum(self.M[idx, j])
            c[-1] = 1.0
            self.cum[j, : idx.size] = c

    def step(self, bins, *, rng) -> np.ndarray:
        """Each agent's next bin, drawn from ``M[:, bins[a]]`` independently, shape (N,).

        Parameters
        ----------
        bins : array_like of int, shape (N,)
            Each agent's current bin, in ``[0, m)``.
        rng : numpy.random.Generator, int, numpy.random.SeedSequence or None, keyword-only
            Source of the draws (one uniform number per agent): a Generator is used
            as it is, an int seed or a SeedSequence seeds a fresh one, None is fresh
            entropy (not reproducible).

        Returns
        -------
        ndarray of int64, shape (N,)
            Each agent's next bin.

        Raises
        ------
        ParameterError
            If a bin is outside ``[0, m)`` or ``rng`` is invalid.
        """
        rng = check_rng(rng)
        bins = np.asarray(bins, dtype=np.int64)
        m = self.M.shape[0]
        if bins.size and (bins.min() < 0 or bins.max() >= m):
            raise ParameterError(
                f"bins must be in [0, {m - 1}], got bins in [{int(bins.min())}, {int(bins.max())}]"
            )
        u = rng.random(bins.shape[0])
        k = (u[:, None] >= self.cum[bins]).sum(axis=1)
        k = np.minimum(k, self.targets.shape[1] - 1)
        return self.targets[bins, k]

    def second_eigenvalue(self, support=None) -> float:
        """``|λ₂|``, the second largest eigenvalue modulus of ``M`` on ``support`` (bool
        (m,), default every bin): the distance of ``Mᵗx₀`` to π decays as ``|λ₂|ᵗ`` for a
        start on the support (keep-out bins, where ``M`` is the identity, each add an
        eigenvalue 1 of their own).

        Parameters
        ----------
        support : ndarray of bool, shape (m,), optional
            The bins to restrict ``M`` to (default every bin).

        Returns
        -------
        float
            ``|λ₂|`` of ``M`` restricted to ``support``, in [0, 1]; 0.0 for a single bin.
        """
        M = self.M if support is None else self.M[np.ix_(support, support)]
        ev = np.sort(np.abs(np.linalg.eigvals(M)))[::-1]
        return float(ev[1]) if ev.size > 1 else 0.0
