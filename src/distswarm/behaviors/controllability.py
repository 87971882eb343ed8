"""Controllability of the leader-follower swarm linearised at a configuration (thesis §5.2).

The Jacobian of the field (:func:`linearize`), the controllable subspace, the
Kalman and Hautus ranks, and their report (:func:`controllability`).
"""

from __future__ import annotations

import numpy as np

from ..potentials import swarm_control
from .leader import LeaderFollower

__all__ = [
    "controllability",
    "controllable_subspace",
    "kalman_rank",
    "linearize",
    "symmetric_controllable_rank",
]


def linearize(behavior: LeaderFollower, x, *, edges=None) -> tuple[np.ndarray, np.ndarray]:
    """Linearise a leader-follower swarm about ``x`` with the reference as input.

    ``δẋ = F δx + G δu`` with state ``(x_0, y_0, …, x_{n−1}, y_{n−1})`` (2n) and
    input ``u_ref`` (2), at ``u_ref = 0`` and fixed edges (thesis §5.2, refs
    [52], [53]):

    * mixed (eq. 5.2): ``F = −H``, ``G = B``;
    * stubborn (eq. 5.6): ``F = −H`` with the leader's two rows zeroed, ``G = B``;
    * feedback (eq. 5.12): as stubborn with ``G = (1 − ψ(x)) B``.

    ``H`` is :func:`distswarm.potentials.swarm_hessian` and ``B`` the leader's
    selector (eq. 5.2). ``x`` should be an equilibrium of the protocol
    (``A(x)ᵀδ = 0``), e.g. the end of an aggregation run.

    Parameters
    ----------
    behavior : LeaderFollower
        The swarm: its ``mode`` (mixed, stubborn or feedback), ``leader`` index
        and pair potential.
    x : array_like, shape (n, 2)
        Positions to linearise about, one row per agent, n >= 2, finite; the
        leader index must be < n.
    edges : array_like, shape (m, 2), optional, keyword-only
        The fixed edges; default ``behavior.edges(x)``, the s-disk graph at ``x``.

    Returns
    -------
    F : ndarray (2n, 2n)
        State matrix (``−H``, the leader's rows zeroed unless mixed).
    G : ndarray (2n, 2)
        Input matrix: the leader's selector ``B`` (times ``1 − ψ(x)`` in
        feedback mode).

    Raises
    ------
    ParameterError
        If ``x`` or ``edges`` is malformed, or the leader index is >= n.
    CoincidentAgentsError
        If an edge has zero length.
    """
    from .._validate import check_edges, check_positions
    from ..potentials import swarm_hessian

    x = check_positions(x, min_agents=2)
    behavior.check_state(x)
    edges = behavior.edges(x) if edges is None else check_edges(edges, x.shape[0])
    n, ell = x.shape[0], behavior.leader
    F = -swarm_hessian(behavior.pair_potential, x, edges)
    G = np.zeros((2 * n, 2))
    G[2 * ell : 2 * ell + 2] = np.eye(2)
    if behavior.mode != "mixed":
        F[2 * ell : 2 * ell + 2] = 0.0
    if behavior.mode == "feedback":
        G *= 1.0 - behavior._psi(x, edges)
    return F, G


def controllable_subspace(F, G, *, rtol: float = 1e-9) -> np.ndarray:
    """Orthonormal basis of the controllable subspace ``span[G, FG, F²G, …]``.

    Built by block Krylov steps with re-orthogonalisation (the staircase idea):
    at each step the new directions ``F W`` are orthogonalised against the basis
    so far and kept where their singular values exceed ``rtol · max(‖F‖, ‖G‖)``.
    Better conditioned than the rank of the Kalman matrix, whose columns
    ``FᵏG`` grow or shrink like the k-th power of F's spectrum.

    Parameters
    ----------
    F : array_like, shape (N, N)
        State matrix.
    G : array_like, shape (N, p)
        Input matrix.
    rtol : float, keyword-only
        Relative threshold on the singular values of each new block, scaled
        by ``max(‖F‖₂, ‖G‖₂)``; default 1e-9.

    Returns
    -------
    ndarray, shape (N, rank)
        Orthonormal columns; ``rank`` is the dimension of the controllable
        subspace (0 columns if ``G`` is numerically zero).
    """
    F = np.asarray(F, dtype=np.float64)
    G = np.asarray(G, dtype=np.float64)
    N = F.shape[0]
    scale = max(np.linalg.norm(F, 2), np.linalg.norm(G, 2), 1e-300)
    tol = rtol * scale

    def _orth(W, basis):
        for _ in range(2):  # twice is enough (Kahan/Parlett)
            if basis.shape[1]:
                W = W - basis @ (basis.T @ W)
        U, S, _ = np.linalg.svd(W, full_matrices=False)
        return U[:, S > tol]

    basis = _orth(G, np.zeros((N, 0)))
    W = basis
    while W.shape[1] and basis.shape[1] < N:
        W = _orth(F @ W, basis)
        basis = np.hstack([basis, W])
    return basis


def kalman_rank(F, G) -> int:
    """Numerical rank of the Kalman matrix ``[G, FG, …, F^{N−1}G]`` (columns normalised).

    The textbook test, kept as a cross-check of :func:`controllable_subspace`;
    it loses accuracy as N grows.

    Parameters
    ----------
    F : array_like, shape (N, N)
        State matrix.
    G : array_like, shape (N, p)
        Input matrix.

    Returns
    -------
    int
        Rank by :func:`distswarm.graphs.rigidity.numerical_rank` (default
        tolerance) after dropping zero columns and scaling each to unit norm;
        0 if every column is zero.
    """
    from ..graphs.rigidity import numerical_rank

    F = np.asarray(F, dtype=np.float64)
    blocks = [np.asarray(G, dtype=np.float64)]
    for _ in range(F.shape[0] - 1):
        blocks.append(F @ blocks[-1])
    K = np.hstack(blocks)
    norms = np.linalg.norm(K, axis=0)
    K = K[:, norms > 0] / norms[norms > 0]
    return numerical_rank(K).rank if K.size else 0


def symmetric_controllable_rank(K, B, *, rtol: float = 1e-8) -> int:
    """Controllable dimension of ``(−K, B)`` for symmetric K, by the Hautus (PBH) test.

    For symmetric K with orthonormal eigenvectors, ``(−K, B)`` has a
    controllable subspace of dimension ``Σ_λ rank(V_λᵀ B)`` over the distinct
    eigenvalues λ and their eigenspaces V_λ. Eigenvalues closer than
    ``rtol · ‖K‖`` are merged into one eigenspace and ``rank`` counts singular
    values above ``rtol · max(‖B‖, 1)``: robust where Krylov bases are not
    (a nearly uncontrollable soft mode stays uncontrollable).

    Parameters
    ----------
    K : array_like, shape (N, N)
        Symmetric matrix (e.g. the Hessian ``H``); only its symmetric part
        ``(K + Kᵀ)/2`` is used.
    B : array_like, shape (N, p)
        Input matrix.
    rtol : float, keyword-only
        Relative tolerance for merging eigenvalues and for the ranks; default 1e-8.

    Returns
    -------
    int
        Dimension of the controllable subspace of ``(−K, B)``, in ``[0, N]``.
    """
    K = np.asarray(K, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    w, V = np.linalg.eigh(0.5 * (K + K.T))
    scale = max(float(np.abs(w).max(initial=0.0)), 1e-300)
    btol = rtol * max(float(np.linalg.norm(B, 2)), 1.0)
    total, k = 0, 0
    while k < w.size:
        j = k
        while j + 1 < w.size and w[j + 1] - w[j] <= rtol * scale:
            j += 1
        sv = np.linalg.svd(V[:, k : j + 1].T @ B, compute_uv=False)
        total += int(np.sum(sv > btol))
        k = j + 1
    return total


def controllability(behavior: LeaderFollower, x, *, edges=None, rtol: float = 1e-8) -> dict:
    """Controllability of the linearised leader-follower network (thesis §5.2).

    The rank comes from the structure of :func:`linearize`: in mixed mode
    ``F = −H`` is symmetric; with a stubborn (or feedback) leader the leader is
    an integrator driving the followers, ``ẋ_f = −H_ff x_f − H_fℓ x_ℓ``,
    ``ẋ_ℓ = u``, so the rank is ``2 + rank(−H_ff, −H_fℓ)`` (0 if a feedback
    leader's gain ``1 − ψ`` is 0). Both use
    :func:`symmetric_controllable_rank`.

    Returns a dict: ``dimension`` (2n), ``rank``, ``krylov_rank``
    (:func:`controllable_subspace`) and ``kalman_rank`` (the textbook test)
    for comparison (these two can over-count nearly uncontrollable soft
    modes), ``controllable`` (rank == 2n), ``uncontrollable`` (2n − rank),
    ``equilibrium_residual`` (``max_i ‖(A(x)ᵀδ)_i‖`` at x) and
    ``rotation_uncontrollable``. At an equilibrium the rigid rotation of the
    swarm about the leader is uncontrollable in every mode: it leaves every
    distance and the leader in place, so ``wᵀF = 0`` and ``wᵀG = 0``; hence
    rank <= 2n − 1.

    Parameters
    ----------
    behavior : LeaderFollower
        The swarm: its ``mode``, ``leader`` index and pair potential.
    x : array_like, shape (n, 2)
        Configuration to linearise about (should be an equilibrium, see
        :func:`linearize`), n >= 2.
    edges : array_like, shape (m, 2), optional, keyword-only
        The fixed edges; default ``behavior.edges(x)``, the s-disk graph at ``x``.
    rtol : float, keyword-only
        Tolerance of :func:`symmetric_controllable_rank` for ``rank``; default
        1e-8 (``krylov_rank`` uses :func:`controllable_subspace`'s default).

    Returns
    -------
    dict
        The keys above, plus ``mode`` (``behavior.mode``) and ``leader`` (its index).

    Raises
    ------
    ParameterError
        If ``x`` or ``edges`` is malformed, or the leader index is >= n.
    CoincidentAgentsError
        If an edge has zero length.
    """
    from .._validate import check_positions
    from ..potentials import swarm_hessian

    X = check_positions(x, min_agents=2)
    F, G = linearize(behavior, X, edges=edges)
    e = behavior.edges(X) if edges is None else np.asarray(edges)
    g = swarm_control(behavior.pair_potential, X, e)
    residual = float(np.sqrt(np.einsum("ij,ij->i", g, g)).max())
    N, ell = F.shape[0], behavior.leader
    H = swarm_hessian(behavior.pair_potential, X, e)
    lead = np.zeros(N, dtype=bool)
    lead[2 * ell : 2 * ell + 2] = True
    if behavior.mode == "mixed":
        rank = symmetric_controllable_rank(H, G, rtol=rtol)
    elif not np.any(G):
        rank = 0
    else:
        rank = 2 + symmetric_controllable_rank(H[~lead][:, ~lead], H[~lead][:, lead], rtol=rtol)
    rot = (X - X[ell]) @ np.array([[0.0, 1.0], [-1.0, 0.0]])  # J(x_i − x_ℓ)
    w = rot.ravel() / max(np.linalg.norm(rot), 1e-300)
    # PBH: w is a left eigenvector of F for the eigenvalue 0 (up to the equilibrium's
    # residual) with wᵀG = 0, so the rotation cannot be steered
    rot_fixed = np.abs(w @ F).max() <= 1e3 * max(residual, 1e-12) and np.abs(w @ G).max() <= 1e-12
    return {
        "mode": behavior.mode,
        "leader": ell,
        "dimension": N,
        "rank": int(rank),
        "krylov_rank": int(controllable_subspace(F, G).shape[1]),
        "kalman_rank": int(kalman_rank(F, G)),
        "controllable": rank == N,
        "uncontrollable": N - int(rank),
        "equilibrium_residual": residual,
        "rotation_uncontrollable": bool(rot_fixed),
    }
