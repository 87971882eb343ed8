"""Leader-follower control of the aggregating swarm (thesis Ch. 5, §5.3).

One agent, the leader ℓ, receives an exogenous reference velocity ``u_ref(t)``;
the followers run the aggregation protocol of Ch. 4 unchanged. Three
architectures (:class:`LeaderFollower`, ``mode=``):

* ``"mixed"`` (eq. 5.2): the reference is added to the leader's protocol
  input, ``ẋ = −A(x)ᵀδ + B u_ℓ``; the centroid moves at ``u_ℓ/n`` (eq. 5.3).
* ``"stubborn"`` (eq. 5.6): the leader moves only by ``u_ℓ``; the centroid
  moves at ``(A_ℓ(x)ᵀδ + u_ℓ)/n`` (eq. 5.7).
* ``"feedback"`` (eqs. 5.8-5.12): a stubborn leader whose input is
  ``u_ℓ = u_ref (1 − ψ)``, ``ψ = (‖x_ℓ − x̂_ℓ‖ − r)/(s − r)`` with ``x̂_ℓ`` the
  centroid of the leader's neighbours (eq. 5.8; the ``d`` of eq. 5.11 is
  ``r``, reading notes).

References (:class:`Step`, :class:`Ramp`, :class:`Waypoints`) are functions of
time only, so the runner can integrate across their jumps exactly.
"""

from __future__ import annotations

import numpy as np

from .._compat import moved
from .._validate import check_positive, check_rng
from ..errors import ParameterError
from ..params import LEADER_MODES
from ..potentials import grid_field, swarm_control
from .aggregation import Aggregation
from .references import Ramp, Reference, Step, Waypoints, reference_from_params

# Controllability (linearize, kalman_rank, ...) is in .controllability, the signals in
# .references; their names stay importable from here.
__all__ = [
    "LEADER_MODES",
    "LEADER_RULES",
    "LeaderFollower",
    "Ramp",
    "Reference",
    "Step",
    "Waypoints",
    "choose_leader",
    "reference_from_params",
]


LEADER_RULES = ("index", "last", "random", "degree", "closeness", "eigenvector")


_ISOLATED = ("stop", "reference")


class LeaderFollower(Aggregation):
    """The aggregation protocol with one leader driven by a reference (thesis §5.3).

    Followers run ``u_i = −(A(x)ᵀδ)_i`` (eq. 4.15). The leader's velocity is

    * ``mode="mixed"``: ``−(A(x)ᵀδ)_ℓ + u_ref(t)`` (eq. 5.2),
    * ``mode="stubborn"``: ``u_ref(t)`` (eq. 5.6),
    * ``mode="feedback"``: ``u_ref(t)(1 − ψ)`` with
      ``ψ = (‖x_ℓ − x̂_ℓ‖ − r)/(s − r)`` (eqs. 5.10-5.12).

    In feedback mode ψ is 0 when the neighbours' centroid ``x̂_ℓ`` (eq. 5.8) is
    at distance r, 1 at distance s (the leader stops) and negative below r (the
    leader goes faster than the reference, up to ``s/(s − r)`` times it). The
    neighbours' centroid lies in the disc of radius s, so ψ <= 1: the leader
    never moves against the reference. With **no** neighbours the thesis is
    silent; ``isolated="stop"`` (default) sets ψ = 1 (the leader waits, the
    continuous extension of the last neighbour leaving at distance s),
    ``isolated="reference"`` sets ψ = 0 (it goes on at ``u_ref``).

    Parameters
    ----------
    r, s : float, keyword-only
        Desired distance (> 0) and sensing radius (> r).
    leader : int
        Index of the leader, in ``[0, n)`` (checked when a run starts); see
        :func:`choose_leader`.
    mode : {"mixed", "stubborn", "feedback"}
        The leader's law: eq. (5.2), eq. (5.6) or eqs. (5.10-5.12), above.
    reference : Reference
        The reference velocity ``u_ref(t)``, e.g. ``Step.polar(0.05)``.
    isolated : {"stop", "reference"}
        Feedback mode only: what a leader with no neighbours does.

    Examples
    --------
    A stubborn leader (agent 0) pulls away from a follower at rest at distance r:

    >>> import numpy as np, distswarm as ds
    >>> from distswarm.behaviors import Step
    >>> lf = ds.LeaderFollower(
    ...     r=1.0, s=1.5, leader=0, mode="stubborn", reference=Step.polar(0.05)
    ... )
    >>> lf.control(np.array([[0.0, 0.0], [1.0, 0.0]]))
    array([[0.05, 0.  ],
           [0.  , 0.  ]])
    """

    system = "leader-follower"

    def __init__(
        self,
        *,
        r: float,
        s: float,
        leader: int,
        mode: str,
        reference: Reference,
        isolated: str = "stop",
    ):
        super().__init__(r=r, s=s)
        if mode not in LEADER_MODES:
            raise ParameterError(f"mode must be one of {LEADER_MODES}, got mode={mode!r}")
        if not isinstance(reference, Reference):
            raise ParameterError(
                f"reference must be a Step, Ramp or Waypoints, got {type(reference).__name__}"
            )
        if isolated not in _ISOLATED:
            raise ParameterError(f"isolated must be one of {_ISOLATED}, got isolated={isolated!r}")
        if isinstance(leader, bool) or not isinstance(leader, int | np.integer) or leader < 0:
            raise ParameterError(f"leader must be an agent index >= 0, got leader={leader!r}")
        self.leader = int(leader)
        self.mode = mode
        self.reference = reference
        self.isolated = isolated

    # -- the runner's interface ---------------------------------------------------
    def check_state(self, x: np.ndarray) -> None:
        """Refuse a state the leader index does not fit (called by the runner).

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (only ``n`` is read).

        Raises
        ------
        ParameterError
            If ``leader >= n``.
        """
        n = x.shape[0]
        if self.leader >= n:
            raise ParameterError(
                f"leader must be in [0, {n - 1}] for n={n}, got leader={self.leader}"
            )

    def field(self, x, edges, t=0.0):
        """Velocities (n, 2) at time t: eq. (5.2), (5.6) or (5.12) by ``mode``.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        edges : ndarray, shape (m, 2)
            Edge list (trusted), e.g. from :meth:`edges`.
        t : float
            Time, at which the reference is read (default 0).

        Returns
        -------
        ndarray, shape (n, 2)
            The followers' protocol velocities, and the leader's by ``mode``.
        """
        u = swarm_control(self.pair_potential, x, edges)
        return self._lead(u, x, lambda: self.neighbors(edges), t)

    def grid_field(self, x, t=0.0):
        """:meth:`field` without an edge list (the aggregation field on the compiled
        cell-order kernel, the leader's row set as in :meth:`field`), or None.

        Parameters
        ----------
        x : ndarray, shape (n, 2)
            Positions (trusted: not validated).
        t : float
            Time, at which the reference is read (default 0).

        Returns
        -------
        ndarray, shape (n, 2), or None
            The velocities in the caller's order, or None where there is no such
            path (the reference backend, a subclass whose field or edges differ).
        """
        if (
            type(self).field is not LeaderFollower.field
            or type(self).edges is not Aggregation.edges
        ):
            return None
        out = grid_field(self.pair_potential, x, around=self.leader)
        if out is None:
            return None
        u, nb = out
        return self._lead(u, x, lambda: nb, t)

    def _lead(self, u, x, neighbours, t):
        """The leader's row of ``u`` (the protocol's field) by ``mode``; ``neighbours()``
        gives ``N_ℓ`` (called in feedback mode only)."""
        ell = self.leader
        u[ell] = self.leader_velocity(u[ell], x[ell], lambda: x[neighbours()], t)
        return u

    def leader_velocity(self, protocol, position, neighbour_positions, t) -> np.ndarray:
        """The leader's velocity (2,) at time ``t``: eq. (5.2), (5.6) or (5.12) by ``mode``.

        ``protocol``: its aggregation input ``−(A(x)ᵀδ)_ℓ``; ``position``: ``x_ℓ``;
        ``neighbour_positions()``: the positions (k, 2) of ``N_ℓ`` (called in feedback
        mode only). Trusted input: the runners' one place for the leader's law.

        Parameters
        ----------
        protocol : ndarray, shape (2,)
            The leader's aggregation input ``−(A(x)ᵀδ)_ℓ``.
        position : ndarray, shape (2,)
            The leader's position ``x_ℓ``.
        neighbour_positions : callable
            Called with no argument, returns the positions (k, 2) of ``N_ℓ``
            (feedback mode only).
        t : float
            Time, at which the reference is read.

        Returns
        -------
        ndarray, shape (2,)
            ``protocol + u_ref(t)`` (mixed), ``u_ref(t)`` (stubborn) or
            ``u_ref(t)(1 − ψ)`` (feedback).
        """
        ref = self.reference.velocity(t)
        if self.mode == "mixed":
            return protocol + ref
        if self.mode == "stubborn":
            return np.array(ref, dtype=np.float64)
        return ref * (1.0 - self._psi_at(position, neighbour_positions()))

    def equilibrium_speed(self, u):
        """``max_i ‖u_i − u_ℓ‖``: zero when the swarm translates rigidly with its leader.

        Parameters
        ----------
        u : ndarray, shape (n, 2)
            The velocities, e.g. from :meth:`field`.

        Returns
        -------
        float
            The largest speed relative to the leader, >= 0.
        """
        d = u - u[self.leader]
        return float(np.sqrt(np.einsum("ij,ij->i", d, d)).max())

    def breakpoints(self, t_final):
        """Times in ``(0, t_final)`` where the reference, and so :meth:`field`, jumps.

        Parameters
        ----------
        t_final : float
            The run's final time.

        Returns
        -------
        ndarray, shape (k,)
            The reference's :meth:`~distswarm.behaviors.Reference.breakpoints`.
        """
        return self.reference.breakpoints(t_final)

    # -- leader quantities ----------------------------------------------------------
    def neighbors(self, edges: np.ndarray) -> np.ndarray:
        """Indices of the leader's neighbours ``N_ℓ`` over ``edges``, sorted.

        Parameters
        ----------
        edges : ndarray, shape (m, 2)
            Edge list (trusted), e.g. from :meth:`edges`.

        Returns
        -------
        ndarray of int, shape (k,)
            The agents sharing an edge with the leader, ascending.
        """
        ell = self.leader
        at = edges == ell
        return np.sort(np.concatenate([edges[at[:, 0], 1], edges[at[:, 1], 0]]))

    def _psi(self, x, edges) -> float:
        return self._psi_at(x[self.leader], x[self.neighbors(edges)])

    def _psi_at(self, position, neighbour_positions) -> float:
        """ψ of eq. (5.11) from ``x_ℓ`` and the positions of ``N_ℓ`` (the ``isolated``
        rule when there are none)."""
        if neighbour_positions.shape[0] == 0:
            return 1.0 if self.isolated == "stop" else 0.0
        dist = float(np.linalg.norm(position - neighbour_positions.mean(axis=0)))
        return (dist - self.r) / (self.s - self.r)

    def psi(self, x, edges=None) -> float:
        """The loss ψ(x_ℓ, x̂_ℓ) of eq. (5.11) (with the ``isolated`` rule when N_ℓ is empty).

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).
        edges : array_like, shape (m, 2), optional
            Edge list (validated); default the s-disk graph of ``x``.

        Returns
        -------
        float
            ``ψ = (‖x_ℓ − x̂_ℓ‖ − r)/(s − r)``, <= 1 over the s-disk graph; 1
            (``isolated="stop"``) or 0 (``"reference"``) with no neighbours.
        """
        from .._validate import check_edges, check_positions

        x = check_positions(x)
        self.check_state(x)
        edges = self.edges(x) if edges is None else check_edges(edges, x.shape[0])
        return self._psi(x, edges)

    def measurement(self, x, edges=None) -> np.ndarray:
        """The leader's measurement y of eq. (5.13), shape (2,).

        The velocity of its neighbours' centroid (eq. 5.9): the mean of the
        neighbours' protocol velocities ``−(A(x)ᵀδ)_j``; zeros with no neighbours.

        Parameters
        ----------
        x : array_like, shape (n, 2)
            Positions, one row per agent (validated).
        edges : array_like, shape (m, 2), optional
            Edge list (validated); default the s-disk graph of ``x``.

        Returns
        -------
        ndarray, shape (2,)
            The measurement ``y``.
        """
        from .._validate import check_edges, check_positions

        x = check_positions(x)
        self.check_state(x)
        edges = self.edges(x) if edges is None else check_edges(edges, x.shape[0])
        nb = self.neighbors(edges)
        if nb.size == 0:
            return np.zeros(2)
        return swarm_control(self.pair_potential, x, edges)[nb].mean(axis=0)

    def __repr__(self):
        return (
            f"LeaderFollower(r={self.r!r}, s={self.s!r}, leader={self.leader}, "
            f"mode={self.mode!r}, reference={self.reference!r}, isolated={self.isolated!r})"
        )


def choose_leader(x, *, s: float, rule: str = "last", index: int | None = None, rng=None) -> int:
    """Pick the leader of a swarm at positions ``x`` (thesis §5.3 and §7.2).

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Positions, one row per agent, n >= 2.
    s : float
        Sensing radius of the s-disk graph the centralities are computed on.
    rule : {"index", "last", "random", "degree", "closeness", "eigenvector"}
        ``"index"``: the given ``index``; ``"last"``: agent n − 1 (the ordering
        of eq. 5.4); ``"random"``: uniform, from ``rng`` (the thesis' choice);
        the others: the most central agent by that NetworkX centrality
        (§7.2's future work), ties to the lowest index.
    index : int, optional
        For ``rule="index"``.
    rng : numpy.random.Generator, optional
        For ``rule="random"``.

    Returns
    -------
    int
        The leader's index, in ``[0, n)``.

    Raises
    ------
    ParameterError
        If ``x`` is invalid, ``rule`` unknown, or ``index`` missing or out of range
        for ``rule="index"``.
    """
    from .._validate import check_positions
    from ..graphs.proximity import proximity_edges

    x = check_positions(x, min_agents=2)
    n = x.shape[0]
    if rule not in LEADER_RULES:
        raise ParameterError(f"rule must be one of {LEADER_RULES}, got rule={rule!r}")
    if rule == "index":
        if index is None or isinstance(index, bool) or not 0 <= int(index) < n:
            raise ParameterError(f"leader index must be in [0, {n - 1}], got index={index!r}")
        return int(index)
    if rule == "last":
        return n - 1
    if rule == "random":
        return int(check_rng(rng).integers(n))
    import networkx as nx

    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(proximity_edges(x, check_positive("s", s)).tolist())
    if rule == "degree":
        c = nx.degree_centrality(g)
    elif rule == "closeness":
        c = nx.closeness_centrality(g)
    else:
        c = nx.eigenvector_centrality_numpy(g)
    values = np.array([c[i] for i in range(n)])
    return int(np.flatnonzero(values >= values.max() - 1e-12 * max(1.0, abs(values.max())))[0])


_MOVED = {
    k: "distswarm.behaviors.controllability"
    for k in (
        "controllability",
        "controllable_subspace",
        "kalman_rank",
        "linearize",
        "symmetric_controllable_rank",
    )
}

__getattr__ = moved(__name__, _MOVED)  # the old names, with a DeprecationWarning
