"""Linear consensus on the s-disk graph, thesis eqs. (2.6)-(2.7): a baseline of Ch. 2.

``ẋ_i = −Σ_j w_ij (x_i − x_j)`` with ``w_ij = 1`` on the edges of the graph, in
matrix form ``ẋ = −L x`` (eq. 2.7). On the s-disk graph it is the pair potential
``φ(d) = ½ d²`` within ``s`` (gain ``k(d) = 1``), so the same runner, kernels and
metrics as the aggregation protocol apply: :func:`distswarm.simulate`. With a
fixed graph (``edges=``) the Laplacian never changes and ``x(t) = e^{−Lt} x(0)``.
"""

from __future__ import annotations

import numpy as np

from .._validate import check_edges, check_positive
from ..potentials import PairPotential
from .aggregation import Behavior

__all__ = ["Consensus", "ConsensusPotential", "FixedGraphConsensus"]


class ConsensusPotential(PairPotential):
    """``φ(d) = ½ d²`` on the pairs within ``s``: the consensus weight ``w_ij = 1`` (eq. 2.6).

    Parameters
    ----------
    s : float
        Sensing radius (the cutoff), > 0.
    """

    def __init__(self, s: float):
        self.s = check_positive("s", s)
        self.cutoff = self.s

    @staticmethod
    def compiled_gain(d, p):
        """The scalar gain ``k(d) = 1`` the compiled field runs (Numba compiles it).

        Parameters
        ----------
        d : float
            A distance.
        p : tuple
            The gain's parameters,
            :meth:`~distswarm.potentials.PairPotential.gain_parameters` (empty: unused).

        Returns
        -------
        float
            1.0 at every distance.
        """
        return 1.0

    def energy(self, d):
        """``φ(d) = ½ d²`` elementwise.

        Parameters
        ----------
        d : array_like
            Distances, >= 0.

        Returns
        -------
        ndarray
            ``½ d²``, the shape of ``d``.
        """
        return 0.5 * np.asarray(d, dtype=float) ** 2

    def derivative(self, d):
        """``φ'(d) = d`` elementwise.

        Parameters
        ----------
        d : array_like
            Distances, >= 0.

        Returns
        -------
        ndarray
            ``d`` as floats.
        """
        return np.asarray(d, dtype=float)

    def second_derivative(self, d):
        """``φ''(d) = 1`` elementwise.

        Parameters
        ----------
        d : array_like
            Distances, >= 0.

        Returns
        -------
        ndarray
            Ones, the shape of ``d``.
        """
        return np.ones_like(np.asarray(d, dtype=float))

    def gain(self, d):
        """``k(d) = 1`` (also at d = 0, where ``φ'(d)/d`` is 0/0).

        Parameters
        ----------
        d : array_like
            Distances, >= 0.

        Returns
        -------
        ndarray
            Ones, the shape of ``d``: the consensus weight ``w_ij = 1``.
        """
        return np.ones_like(np.asarray(d, dtype=float))

    def __repr__(self) -> str:
        return f"ConsensusPotential(s={self.s!r})"


class Consensus(Behavior):
    """Consensus ``ẋ = −L(t) x`` (thesis eqs. 2.6-2.7) on the switching s-disk graph.

    Parameters
    ----------
    s : float, keyword-only
        Sensing radius, > 0: agents within ``s`` are neighbours (``w_ij = 1``).

    Notes
    -----
    Each agent needs the relative positions of its neighbours only (as the
    aggregation protocol). The average ``x̄`` is invariant (``1ᵀL = 0``). On the
    s-disk graph the agents of each component end at one point: they collide,
    the failure the thesis' protocol avoids; the graph may also split on the way.
    :class:`FixedGraphConsensus` keeps one graph.

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> c = ds.behaviors.Consensus(s=1.5)
    >>> c.control(np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]))
    array([[ 1.,  0.],
           [-1.,  0.],
           [ 0.,  0.]])
    """

    system = "consensus"

    def __init__(self, *, s: float):
        super().__init__(ConsensusPotential(s))

    def _init_args(self) -> dict:
        return {"s": self.s}

    def field(self, x: np.ndarray, edges: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``u = −L x`` over the given edges (eq. 2.7), O(n + m), shape (n, 2).

        Written as the Laplacian, not through the pair-potential field: the weight is 1
        at every distance, so agents that meet (as consensus makes them) are no
        singularity here, where the field of a ``φ'(d)/d`` gain refuses them.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        edges : ndarray, shape (m, 2)
            Edge list (trusted), e.g. from :meth:`edges`.
        t : float
            Time (default 0); the field does not depend on it.

        Returns
        -------
        ndarray, shape (n, 2)
            ``u_i = Σ_{j∈N_i} (x_j − x_i)``: the row i of ``−L x``.
        """
        n = x.shape[0]
        u = np.zeros_like(x)
        if edges.shape[0] == 0:
            return u
        i, j = edges[:, 0], edges[:, 1]
        z = x[j] - x[i]  # what i senses of j
        for c in range(2):
            u[:, c] = np.bincount(i, weights=z[:, c], minlength=n) - np.bincount(
                j, weights=z[:, c], minlength=n
            )
        return u

    def laplacian(self, x) -> np.ndarray:
        """``L`` of eq. (2.7) at positions ``x`` (of the graph :meth:`edges` gives), (n, n).

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).

        Returns
        -------
        ndarray, shape (n, n)
            The dense graph Laplacian: degrees on the diagonal, −1 per edge off it.
        """
        from .._validate import check_positions
        from ..graphs.matrices import laplacian

        x = check_positions(x, min_agents=1)
        self.check_state(x)
        return laplacian(x.shape[0], self.edges(x)).toarray()

    def __repr__(self) -> str:
        return f"Consensus(s={self.s!r})"


class FixedGraphConsensus(Consensus):
    """Consensus ``ẋ = −L x`` (eq. 2.7) on one fixed graph, whatever the distances.

    Parameters
    ----------
    s : float, keyword-only
        The length scale of the record (collisions are counted as in a swarm run), > 0.
    edges : array_like of int, shape (m, 2), keyword-only
        The graph, ``i < j``.

    Notes
    -----
    ``x(t) = e^{−Lt} x(0)``; on a connected graph the disagreement ``x − 1x̄``
    decays as ``e^{−λ₂ t}``, ``λ₂`` the algebraic connectivity (Olfati-Saber, Fax
    and Murray, Proc. IEEE 2007), not a statement of the thesis.
    """

    fixed_graph = True

    def __init__(self, *, s: float, edges):
        super().__init__(s=s)
        # the form here; the indices against n where a state is given (check_state)
        self.fixed = check_edges(edges, np.iinfo(np.int64).max)

    def _init_args(self) -> dict:
        return {"s": self.s, "edges": self.fixed.tolist()}

    def edges(self, x: np.ndarray) -> np.ndarray:
        """The fixed graph.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions; not used (the graph does not depend on them).

        Returns
        -------
        ndarray of int64, shape (m, 2)
            The ``edges`` given to the constructor.
        """
        return self.fixed

    def check_state(self, x: np.ndarray) -> None:
        """Refuse a state whose agents the fixed graph's indices do not fit.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (only ``n`` is read).

        Raises
        ------
        ParameterError
            If an edge names a node outside ``[0, n)``.
        """
        check_edges(self.fixed, x.shape[0])

    def __repr__(self) -> str:
        return f"FixedGraphConsensus(s={self.s!r}, edges={self.fixed.tolist()!r})"
