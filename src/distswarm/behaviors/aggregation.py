"""The distance-based aggregation protocol (thesis Ch. 4, eqs. 4.5-4.16)."""

from __future__ import annotations

import numpy as np

from .._serial import Serialisable
from .._validate import check_positions
from ..graphs.proximity import proximity_edges
from ..graphs.rigidity import edge_lengths
from ..potentials import (
    DistancePotential,
    PairPotential,
    agent_control,
    edge_energy,
    grid_field,
    saturated_energy,
    swarm_control,
)

__all__ = ["Aggregation", "Behavior"]


class Behavior(Serialisable):
    """A pair-potential behaviour over the s-disk proximity graph.

    The runner (:func:`distswarm.simulate`) talks to a behaviour through
    :meth:`edges`, :meth:`field`, :meth:`energy`, :meth:`continuous_energy`,
    :meth:`equilibrium_speed` and :meth:`breakpoints` on trusted arrays; the
    public methods (:meth:`control`, :meth:`potential`, …) validate their
    input first. Other behaviours (leaders, flocking) plug in by overriding
    :meth:`field`; one whose field depends on time says where it jumps in
    :meth:`breakpoints`.

    Parameters
    ----------
    potential : PairPotential
        The pair potential; its ``cutoff`` is the sensing radius ``s``.

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> b = ds.Behavior(ds.DistancePotential(1.0, 1.5))
    >>> x = np.array([[0.0, 0.0], [1.2, 0.0], [3.0, 0.0]])
    >>> b.edges(x)
    array([[0, 1]])
    >>> b.control(x)
    array([[ 0.2,  0. ],
           [-0.2,  0. ],
           [ 0. ,  0. ]])
    >>> round(b.potential(x), 6), round(b.continuous_potential(x), 6)
    (0.02, 0.27)
    """

    system = "swarm"  #: what a recorded run of it says it is (distswarm.records)
    #: True for a behaviour whose :meth:`edges` never change with the positions: the
    #: continuous runner then locates no switches (it would otherwise re-derive the s-disk
    #: graph at each located crossing of s)
    fixed_graph = False

    def __init__(self, potential: PairPotential):
        self.pair_potential = potential

    def _init_args(self) -> dict:
        return {"potential": self.pair_potential}

    @property
    def s(self) -> float:
        """Sensing radius: agents within ``s`` are neighbours."""
        return self.pair_potential.cutoff

    # -- trusted kernels used by the runner -------------------------------------
    def edges(self, x: np.ndarray) -> np.ndarray:
        """Edges of the s-disk graph at ``x``, shape (m, 2), ``i < j``.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).

        Returns
        -------
        ndarray of int64, shape (m, 2)
            The pairs within ``s``, ``i < j``, sorted lexicographically.
        """
        return proximity_edges(x, self.s)

    def field(self, x: np.ndarray, edges: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Velocity of every agent at time ``t``, shape (n, 2), over the given edges.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        edges : ndarray, shape (m, 2)
            Edge list ``i < j`` (trusted), e.g. from :meth:`edges`.
        t : float
            Time (default 0); the field of this class does not depend on it.

        Returns
        -------
        ndarray, shape (n, 2)
            The pair-potential field :func:`~distswarm.potentials.swarm_control`
            over ``edges``.
        """
        return swarm_control(self.pair_potential, x, edges)

    def grid_field(self, x: np.ndarray, t: float = 0.0) -> np.ndarray | None:
        """:meth:`field` over the s-disk graph of ``x`` without an edge list, or None.

        The compiled cell-order path (:func:`~distswarm.potentials.grid_field`) where
        the behaviour's field is the potential's own; None where it has none (the
        reference backend, a potential without the aggregation kernel, a subclass
        whose :meth:`field` or :meth:`edges` differs and that does not override this).

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        t : float
            Time (default 0); the field of this class does not depend on it.

        Returns
        -------
        ndarray, shape (n, 2), or None
            The velocities in the caller's order, or None where there is no such path.
        """
        if type(self).field is not Behavior.field or type(self).edges is not Behavior.edges:
            return None
        return grid_field(self.pair_potential, x)

    def check_state(self, x: np.ndarray) -> None:
        """Refuse an initial state this behaviour cannot run from (none here).

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).

        Raises
        ------
        ParameterError
            In a subclass, for a state it cannot run from (here never).
        """

    def equilibrium_speed(self, u: np.ndarray) -> float:
        """The speed that must fall below the runner's ``tol`` at an equilibrium.

        ``max_i ‖u_i‖``: every agent at rest (thesis eq. 4.16).

        Parameters
        ----------
        u : ndarray, shape (n, 2)
            The velocities, e.g. from :meth:`field`.

        Returns
        -------
        float
            The largest speed ``max_i ‖u_i‖``, >= 0.
        """
        return float(np.sqrt(np.einsum("ij,ij->i", u, u)).max())

    def breakpoints(self, t_final: float) -> np.ndarray:
        """Times in ``(0, t_final)`` where :meth:`field` jumps in ``t`` (none here).

        The continuous runner ends an integration segment at each, and declares
        convergence only after the last.

        Parameters
        ----------
        t_final : float
            The run's final time.

        Returns
        -------
        ndarray, shape (k,)
            The jump times, ascending; empty here.
        """
        return np.empty(0)

    def energy(self, x: np.ndarray, edges: np.ndarray) -> float:
        """Potential summed over the given (current) edges (thesis eq. 4.8).

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        edges : ndarray, shape (m, 2)
            Edge list ``i < j`` (trusted), e.g. from :meth:`edges`.

        Returns
        -------
        float
            ``Σ_k φ(‖z_k‖)`` over ``edges`` (:func:`~distswarm.potentials.edge_energy`).
        """
        return edge_energy(self.pair_potential, x, edges)

    def continuous_energy(self, x: np.ndarray, edges: np.ndarray) -> float:
        """Saturated all-pairs potential, continuous across switches.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        edges : ndarray, shape (m, 2)
            Every pair within ``s``, each once (trusted), e.g. from :meth:`edges`.

        Returns
        -------
        float
            The potential over ``edges`` plus ``φ(s)`` per pair farther than ``s``
            (:func:`~distswarm.potentials.saturated_energy`).
        """
        return saturated_energy(self.pair_potential, x, edges)

    # -- public, validated API --------------------------------------------------
    def control(self, x, t: float = 0.0) -> np.ndarray:
        """Swarm control at positions ``x`` (n, 2) and time ``t`` over the s-disk graph, (n, 2).

        In the caller's order. On the compiled backend the aggregation field runs on
        the large-swarm kernel (cells, no edge list: :meth:`grid_field`); otherwise
        over the edges (:meth:`edges`, :meth:`field`). The two agree to rounding.

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).
        t : float
            Time (default 0), for a behaviour whose field depends on it.

        Returns
        -------
        ndarray, shape (n, 2)
            Every agent's velocity, in the order of ``x``.

        Raises
        ------
        ParameterError
            If ``x`` is not a finite (n, 2) array, or the behaviour cannot run
            from it (:meth:`check_state`).
        """
        x = check_positions(x, min_agents=1)
        self.check_state(x)
        t = float(t)
        u = self.grid_field(x, t)
        return self.field(x, self.edges(x), t) if u is None else u

    def agent_control(self, relative_positions) -> np.ndarray:
        """Control of one agent from the relative positions ``x_j − x_i`` it senses, shape (2,).

        Parameters
        ----------
        relative_positions : array_like, shape (k, 2)
            ``x_j − x_i`` for the agents the sensor returns; only those within
            ``s`` act.

        Returns
        -------
        ndarray, shape (2,)
            The agent's velocity (:func:`~distswarm.potentials.agent_control`).
        """
        return agent_control(self.pair_potential, relative_positions)

    def potential(self, x) -> float:
        """Total potential over the current edges of the s-disk graph (thesis eq. 4.8).

        Jumps by ``φ(s)`` each time an edge appears or disappears; see
        :meth:`continuous_potential` for the one that is non-increasing.

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).

        Returns
        -------
        float
            ``Σ_k φ(‖z_k‖)`` over the edges of the s-disk graph of ``x``.
        """
        x = check_positions(x, min_agents=1)
        return self.energy(x, self.edges(x))

    def continuous_potential(self, x) -> float:
        """All-pairs saturated potential (reading notes on Lemma 2): non-increasing.

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).

        Returns
        -------
        float
            :meth:`potential` plus ``φ(s)`` per pair farther than ``s``.
        """
        x = check_positions(x, min_agents=1)
        return self.continuous_energy(x, self.edges(x))


class Aggregation(Behavior):
    """The aggregation protocol of thesis Ch. 4.

    Each agent follows the negative gradient of ``φ(d) = ½(d − r)²`` (eq. 4.5)
    summed over the neighbours within ``s``:
    ``u_i = −Σ_{j∈N_i} (‖x_i − x_j‖ − r)/‖x_i − x_j‖ · (x_i − x_j)`` (eq. 4.6),
    in compact form ``ẋ = −A(x)ᵀδ(x)`` (eq. 4.15).

    Parameters
    ----------
    r : float, keyword-only
        Desired distance, > 0.
    s : float, keyword-only
        Sensing radius, > r.

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> agg = ds.Aggregation(r=1.0, s=1.5)
    >>> agg.control(np.array([[0.0, 0.0], [1.2, 0.0]]))
    array([[ 0.2,  0. ],
           [-0.2,  0. ]])
    """

    system = "aggregation"

    def __init__(self, *, r: float, s: float):
        super().__init__(DistancePotential(r, s))
        self.r = self.pair_potential.r

    def residuals(self, x, edges=None) -> np.ndarray:
        """Edge residuals ``δ_k = ‖z_k‖ − r`` (thesis eq. 4.14), shape (m,).

        ``edges`` defaults to the s-disk graph of ``x``.

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).
        edges : array_like, shape (m, 2), optional
            Edge list of node indices in ``[0, n)`` (validated); default the
            s-disk graph of ``x``.

        Returns
        -------
        ndarray, shape (m,)
            ``‖x_i − x_j‖ − r`` per edge, in the order of ``edges``: negative for
            an edge shorter than r.

        Raises
        ------
        ParameterError
            If ``x`` or ``edges`` is malformed.
        CoincidentAgentsError
            If an edge has zero length.
        """
        x = check_positions(x)
        if edges is None:
            edges = self.edges(x)
        else:
            from .._validate import check_edges

            edges = check_edges(edges, x.shape[0])
        return edge_lengths(x, edges)[1] - self.r

    def __repr__(self) -> str:
        return f"Aggregation(r={self.r!r}, s={self.s!r})"
