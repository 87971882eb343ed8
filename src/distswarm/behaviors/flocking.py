"""Olfati-Saber's flocking (2006), Algorithms 1 and 2: a baseline of Ch. 2.

Not the thesis' law: the thesis cites it (§2.4.4) among the collective-potential
methods. From R. Olfati-Saber, "Flocking for multi-agent dynamic systems:
algorithms and theory", IEEE Trans. Automatic Control 51(3), 2006:

* double integrators ``q̇_i = p_i``, ``ṗ_i = u_i`` (their eq. 1);
* σ-norm ``‖z‖_σ = (√(1 + ε‖z‖²) − 1)/ε`` (eq. 8), its gradient
  ``σ_ε(z) = z/√(1 + ε‖z‖²)``;
* bump ``ρ_h(z)``: 1 on [0, h), ``½(1 + cos(π(z − h)/(1 − h)))`` on [h, 1], 0
  beyond (eq. 10);
* ``φ(z) = ½((a + b)σ₁(z + c) + (a − b))``, ``σ₁(z) = z/√(1 + z²)``,
  ``c = |a − b|/√(4ab)``; ``φ_α(z) = ρ_h(z/r_α) φ(z − d_α)`` with
  ``r_α = ‖r‖_σ``, ``d_α = ‖d‖_σ`` (eqs. 15-16);
* Algorithm 1 (eq. 23): ``u_i = Σ_{j∈N_i} φ_α(‖q_j − q_i‖_σ) n_ij +
  Σ_{j∈N_i} a_ij(q)(p_j − p_i)``, ``n_ij = σ_ε(q_j − q_i)``,
  ``a_ij = ρ_h(‖q_j − q_i‖_σ / r_α)``, ``N_i = {j : ‖q_j − q_i‖ < r}``;
* Algorithm 2 (eq. 24) adds the γ-agent's feedback
  ``−c₁(q_i − q_r) − c₂(p_i − p_r)``.

The first sum is ``−∇_{q_i} V(q)``, ``V = ½ Σ_i Σ_{j≠i} ψ_α(‖q_j − q_i‖_σ)`` with
``ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds`` (eq. 17). Agents sense their neighbours'
relative positions **and velocities** (the thesis' protocol: positions only).
"""

from __future__ import annotations

import math

import numpy as np

from .._serial import Serialisable
from .._validate import check_positive
from ..errors import ParameterError

__all__ = [
    "Flocking",
    "bump",
    "deviation_energy",
    "relative_connectivity",
    "sigma_norm",
    "velocity_mismatch",
]


def sigma_norm(z, epsilon: float) -> np.ndarray:
    """``‖z‖_σ = (√(1 + ε‖z‖²) − 1)/ε`` (Olfati-Saber 2006, eq. 8) over the last axis.

    Parameters
    ----------
    z : array_like, shape (..., 2)
        Vectors.
    epsilon : float
        The σ-norm's ε, > 0.

    Returns
    -------
    ndarray, shape (...)
        The σ-norm of each vector, >= 0 (``‖z‖²/2`` as ε → 0).
    """
    z = np.asarray(z, dtype=float)
    return (np.sqrt(1.0 + epsilon * np.sum(z * z, axis=-1)) - 1.0) / epsilon


def _sigma_scalar(d, epsilon):
    return (np.sqrt(1.0 + epsilon * np.asarray(d, dtype=float) ** 2) - 1.0) / epsilon


def bump(z, h: float) -> np.ndarray:
    """The bump function ``ρ_h(z)`` (eq. 10).

    Parameters
    ----------
    z : array_like
        Arguments (σ-norms over r_α, for φ_α and a_ij).
    h : float
        In (0, 1): ρ_h is 1 below h and 0 above 1.

    Returns
    -------
    ndarray
        ``ρ_h(z)`` elementwise, in [0, 1].
    """
    z = np.asarray(z, dtype=float)
    out = np.where(z < h, 1.0, 0.5 * (1.0 + np.cos(np.pi * (z - h) / (1.0 - h))))
    return np.where(z > 1.0, 0.0, out)


class Flocking(Serialisable):
    """Olfati-Saber's flocking protocol, Algorithm 1, or 2 with a γ-agent (see the module).

    Every argument is required: the defaults are :class:`distswarm.params.FlockingParams`'
    (:meth:`from_params`).

    Parameters
    ----------
    d : float, keyword-only
        The α-lattice's distance, > 0.
    r : float, keyword-only
        Interaction range, > d (the paper: r = 1.2 d).
    epsilon : float, keyword-only
        The σ-norm's ε, > 0 (the paper: 0.1).
    a, b : float, keyword-only
        ``0 < a <= b`` of φ (the paper: 5, 5).
    h : float, keyword-only
        The bump's h for φ_α and a_ij, in (0, 1) (the paper: 0.2).
    gamma : bool, keyword-only
        Algorithm 2: add the γ-agent's feedback.
    c1, c2 : float, keyword-only
        Its gains, > 0.
    """

    def __init__(self, *, d, r, epsilon, a, b, h, gamma, c1, c2):
        self.d = check_positive("d", d)
        self.r = check_positive("r", r)
        if not self.r > self.d:
            raise ParameterError(f"r must be > d={self.d:g}, got r={self.r!r}")
        self.epsilon = check_positive("epsilon", epsilon)
        self.a = check_positive("a", a)
        self.b = check_positive("b", b)
        if not self.a <= self.b:
            raise ParameterError(f"a must be <= b={self.b:g}, got a={self.a!r}")
        self.h = float(h)
        if not 0.0 < self.h < 1.0:
            raise ParameterError(f"h must be in (0, 1), got h={h!r}")
        self.gamma = bool(gamma)
        self.c1 = check_positive("c1", c1)
        self.c2 = check_positive("c2", c2)
        self.r_alpha = float(_sigma_scalar(self.r, self.epsilon))
        self.d_alpha = float(_sigma_scalar(self.d, self.epsilon))
        self.c = abs(self.a - self.b) / math.sqrt(4.0 * self.a * self.b)

    @classmethod
    def from_params(cls, params) -> Flocking:
        """The protocol of a :class:`~distswarm.params.FlockingParams` (c2 = 2√c1 when unset).

        Parameters
        ----------
        params : FlockingParams
            Its ``d``, ``r`` (``r_over_d · d``), ``epsilon``, ``a``, ``b``, ``h``,
            ``gamma``, ``c1`` and ``c2`` are used.

        Returns
        -------
        Flocking
            The protocol with those arguments.
        """
        c2 = 2.0 * math.sqrt(params.c1) if params.c2 is None else params.c2
        return cls(
            d=params.d,
            r=params.r,
            epsilon=params.epsilon,
            a=params.a,
            b=params.b,
            h=params.h,
            gamma=params.gamma,
            c1=params.c1,
            c2=c2,
        )

    # -- the paper's functions ------------------------------------------------------
    def phi(self, z) -> np.ndarray:
        """``φ(z) = ½((a + b)σ₁(z + c) + (a − b))`` (eq. 15).

        Parameters
        ----------
        z : array_like
            Arguments (σ-norm differences ``z − d_α`` for φ_α).

        Returns
        -------
        ndarray
            ``φ(z)`` elementwise, in ``(−b, a)``.
        """
        t = np.asarray(z, dtype=float) + self.c
        return 0.5 * ((self.a + self.b) * t / np.sqrt(1.0 + t * t) + (self.a - self.b))

    def phi_alpha(self, z) -> np.ndarray:
        """``φ_α(z) = ρ_h(z/r_α) φ(z − d_α)`` (eq. 16), z a σ-norm.

        Parameters
        ----------
        z : array_like
            The σ-norms ``‖q_j − q_i‖_σ``.

        Returns
        -------
        ndarray
            ``φ_α(z)`` elementwise: the pair's action along ``n_ij``, zero from
            ``z = r_α`` on.
        """
        z = np.asarray(z, dtype=float)
        return bump(z / self.r_alpha, self.h) * self.phi(z - self.d_alpha)

    def adjacency(self, z) -> np.ndarray:
        """``a_ij = ρ_h(z/r_α)`` of a σ-norm ``z`` (eq. 11).

        Parameters
        ----------
        z : array_like
            The σ-norms ``‖q_j − q_i‖_σ``.

        Returns
        -------
        ndarray
            The adjacency weights elementwise, in [0, 1].
        """
        return bump(np.asarray(z, dtype=float) / self.r_alpha, self.h)

    # -- the control --------------------------------------------------------------
    def control_reference(self, q, p, gamma_state=None) -> np.ndarray:
        """``u`` of eq. (23) (and eq. 24 with ``gamma_state``) by the naive O(n²) sum.

        Parameters
        ----------
        q, p : ndarray, shape (n, 2)
            Positions and velocities.
        gamma_state : tuple of ndarray (2,), optional
            ``(q_r, p_r)``; with :attr:`gamma`, the γ-agent's feedback is added.

        Returns
        -------
        ndarray, shape (n, 2)
            The accelerations ``u_i``.
        """
        q = np.asarray(q, dtype=float)
        p = np.asarray(p, dtype=float)
        z = q[None, :, :] - q[:, None, :]  # z[i, j] = q_j - q_i
        dist = np.sqrt(np.sum(z * z, axis=-1))
        near = (dist < self.r) & ~np.eye(q.shape[0], dtype=bool)
        sig = sigma_norm(z, self.epsilon)
        nij = z / np.sqrt(1.0 + self.epsilon * dist * dist)[..., None]
        w = np.where(near, self.phi_alpha(sig), 0.0)
        aij = np.where(near, self.adjacency(sig), 0.0)
        u = np.einsum("ij,ijk->ik", w, nij) + np.einsum("ij,ijk->ik", aij, p[None] - p[:, None])
        return u + self._gamma_term(q, p, gamma_state)

    def control(self, q, p, gamma_state=None) -> np.ndarray:
        """``u`` of eq. (23)/(24) over the neighbours found by the cell list, compiled
        where Numba is available (:meth:`control_reference` otherwise), shape (n, 2).

        Parameters
        ----------
        q, p : array_like, shape (n, 2)
            Positions and velocities.
        gamma_state : tuple of ndarray (2,), optional
            ``(q_r, p_r)``; with :attr:`gamma`, the γ-agent's feedback is added.

        Returns
        -------
        ndarray, shape (n, 2)
            The accelerations ``u_i``, equal to :meth:`control_reference`'s to rounding.
        """
        from .. import _kernels

        q = np.ascontiguousarray(q, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        if _kernels.nb is None or not _kernels._compiled():
            return self.control_reference(q, p, gamma_state)
        from .._kernels.baselines import flocking_edges

        e = np.ascontiguousarray(_pairs(q, self.r)[0])  # N_i: ‖q_j − q_i‖ < r
        u = flocking_edges(
            q, p, e, self.d_alpha, self.r_alpha, self.epsilon, self.h, self.a, self.b, self.c
        )
        return u + self._gamma_term(q, p, gamma_state)

    def _gamma_term(self, q, p, gamma_state):
        if not self.gamma or gamma_state is None:
            return 0.0
        qr, pr = (np.asarray(v, dtype=float) for v in gamma_state)
        return -self.c1 * (q - qr) - self.c2 * (p - pr)

    def __repr__(self) -> str:
        return (
            f"Flocking(d={self.d!r}, r={self.r!r}, epsilon={self.epsilon!r}, a={self.a!r}, "
            f"b={self.b!r}, h={self.h!r}, gamma={self.gamma!r}, c1={self.c1!r}, c2={self.c2!r})"
        )


def _pairs(q, r):
    """The pairs ``‖q_j − q_i‖ < r`` (i < j) and their distances (the paper's N_i)."""
    from ..graphs.proximity import proximity_edges

    e = proximity_edges(np.ascontiguousarray(q, dtype=float), r)
    if e.shape[0]:
        z = q[e[:, 1]] - q[e[:, 0]]
        d = np.sqrt(np.einsum("ij,ij->i", z, z))
        keep = d < r
        return e[keep], d[keep]
    return e, np.empty(0)


def deviation_energy(q, *, d: float, r: float) -> float:
    """Olfati-Saber's deviation energy ``E(q) = Σ_{(i,j)∈E} (‖q_j − q_i‖ − d)² / (|E| + 1)``
    (eq. 7, each edge once), normalised by d²: 0 on an α-lattice.

    Parameters
    ----------
    q : array_like, shape (n, 2)
        Positions.
    d : float, keyword-only
        The lattice distance.
    r : float, keyword-only
        Interaction range: the edges are the pairs closer than r.

    Returns
    -------
    float
        The normalised deviation energy, >= 0.
    """
    e, dist = _pairs(np.asarray(q, dtype=float), r)
    return float(np.sum((dist - d) ** 2) / (e.shape[0] + 1) / d**2)


def velocity_mismatch(p) -> float:
    """``K = ½ Σ_i ‖p_i − p̄‖²`` (the kinetic energy of the motion relative to the centre),
    divided by n.

    Parameters
    ----------
    p : array_like, shape (n, 2)
        Velocities.

    Returns
    -------
    float
        ``K / n``, >= 0: 0 when every agent moves with the same velocity.
    """
    p = np.asarray(p, dtype=float)
    v = p - p.mean(axis=0)
    return float(0.5 * np.sum(v * v) / p.shape[0])


def relative_connectivity(q, *, r: float) -> float:
    """``rank L(q) / (n − 1)`` of the graph ``‖q_j − q_i‖ < r`` (1: connected).

    Parameters
    ----------
    q : array_like, shape (n, 2)
        Positions.
    r : float, keyword-only
        Interaction range.

    Returns
    -------
    float
        In [0, 1]; 1 for n < 2.
    """
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import connected_components

    q = np.asarray(q, dtype=float)
    n = q.shape[0]
    if n < 2:
        return 1.0
    e, _ = _pairs(q, r)
    g = coo_array((np.ones(e.shape[0]), (e[:, 0], e[:, 1])), shape=(n, n))
    k, _ = connected_components(g, directed=False)
    return float((n - k) / (n - 1))  # rank of the Laplacian is n minus the components
