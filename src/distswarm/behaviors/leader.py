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

import math
from abc import ABC, abstractmethod

import numpy as np

from .._serial import Serialisable
from .._validate import check_positive, check_rng
from ..errors import ParameterError
from ..params import LEADER_MODES
from ..potentials import swarm_control
from .aggregation import Aggregation

__all__ = [
    "LEADER_MODES",
    "LEADER_RULES",
    "LeaderFollower",
    "Ramp",
    "Reference",
    "Step",
    "Waypoints",
    "choose_leader",
    "controllability",
    "controllable_subspace",
    "kalman_rank",
    "linearize",
    "reference_from_params",
    "symmetric_controllable_rank",
]

LEADER_RULES = ("index", "last", "random", "degree", "closeness", "eigenvector")
_ISOLATED = ("stop", "reference")


def _vector(name: str, value, *, nonzero: bool = True) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (2,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} must be a finite 2-vector, got {name}={value!r}")
    if nonzero and not np.any(v):
        raise ParameterError(f"{name} must be non-zero, got {name}={value!r}")
    return v


def _time(name: str, value) -> float:
    return check_positive(name, value, allow_zero=True)


class Reference(ABC, Serialisable):
    """A reference velocity signal ``u_ref(t)`` in R² (a function of time only)."""

    @abstractmethod
    def velocity(self, t: float) -> np.ndarray:
        """``u_ref(t)``, shape (2,)."""

    @abstractmethod
    def displacement(self, t: float) -> np.ndarray:
        """``∫₀ᵗ u_ref(τ) dτ``, shape (2,): where the reference has gone by ``t``."""

    @abstractmethod
    def breakpoints(self, t_final: float) -> np.ndarray:
        """Times where ``u_ref`` jumps (or its slope does)."""

    @abstractmethod
    def as_dict(self) -> dict:
        """JSON-ready description."""

    _peak_speed: float

    @property
    def peak_speed(self) -> float:
        """The largest ``‖u_ref(t)‖`` over all t (inf for a ramp that never ends)."""
        return self._peak_speed


class Step(Reference):
    """Step velocity: ``u_ref(t) = velocity`` for ``t >= t0``, 0 before (as in thesis §5.3).

    Parameters
    ----------
    velocity : array_like, shape (2,)
        Finite, non-zero.
    t0 : float
        Step time, >= 0.
    """

    def __init__(self, velocity, *, t0: float = 0.0):
        self.v = _vector("velocity", velocity)
        self.t0 = _time("t0", t0)
        self._peak_speed = float(np.linalg.norm(self.v))

    def _init_args(self) -> dict:
        return {"velocity": self.v, "t0": self.t0}

    @classmethod
    def polar(cls, speed: float, heading: float = 0.0, *, t0: float = 0.0) -> Step:
        """A step of the given speed (> 0) along ``heading`` (radians)."""
        speed = check_positive("speed", speed)
        if not np.isfinite(heading):
            raise ParameterError(f"heading must be finite, got heading={heading!r}")
        return cls(speed * np.array([np.cos(heading), np.sin(heading)]), t0=t0)

    def velocity(self, t):
        return self.v.copy() if t >= self.t0 else np.zeros(2)

    def displacement(self, t):
        return self.v * max(0.0, t - self.t0)

    def breakpoints(self, t_final):
        return np.array([self.t0]) if 0.0 < self.t0 < t_final else np.empty(0)

    def as_dict(self):
        return {"kind": "step", "velocity": self.v.tolist(), "t0": self.t0}

    def __repr__(self):
        return f"Step(velocity={self.v.tolist()!r}, t0={self.t0!r})"


class Ramp(Reference):
    """Ramp velocity: ``u_ref(t) = acceleration · clip(t − t0, 0, t1 − t0)``.

    Parameters
    ----------
    acceleration : array_like, shape (2,)
        Finite, non-zero.
    t0 : float
        Start of the ramp, >= 0.
    t1 : float, optional
        End of the ramp (> t0): the velocity holds its value after it. Default:
        the ramp never ends.
    """

    def __init__(self, acceleration, *, t0: float = 0.0, t1: float | None = None):
        self.a = _vector("acceleration", acceleration)
        self.t0 = _time("t0", t0)
        if t1 is not None:
            t1 = check_positive("t1", t1)
            if not t1 > self.t0:
                raise ParameterError(f"t1 must be > t0={self.t0:g}, got t1={t1!r}")
        self.t1 = t1
        a = float(np.linalg.norm(self.a))
        self._peak_speed = math.inf if t1 is None else a * (t1 - self.t0)

    def _init_args(self) -> dict:
        return {"acceleration": self.a, "t0": self.t0, "t1": self.t1}

    def _tau(self, t):
        tau = max(0.0, t - self.t0)
        return tau if self.t1 is None else min(tau, self.t1 - self.t0)

    def velocity(self, t):
        return self.a * self._tau(t)

    def displacement(self, t):
        tau = self._tau(t)
        return self.a * (0.5 * tau**2 + tau * max(0.0, t - self.t0 - tau))

    def breakpoints(self, t_final):
        b = [self.t0] + ([] if self.t1 is None else [self.t1])
        return np.array([v for v in b if 0.0 < v < t_final])

    def as_dict(self):
        return {"kind": "ramp", "acceleration": self.a.tolist(), "t0": self.t0, "t1": self.t1}

    def __repr__(self):
        return f"Ramp(acceleration={self.a.tolist()!r}, t0={self.t0!r}, t1={self.t1!r})"


class Waypoints(Reference):
    """A polyline at constant speed: the reference velocity that walks ``points``.

    ``u_ref`` is ``speed`` along segment k while the path is on it, zero before
    ``t0`` and after the last point. The path is relative: the leader is asked
    to move *by* the path's displacements, from wherever it starts.

    Parameters
    ----------
    points : array_like, shape (k, 2)
        k >= 2 finite points, consecutive points distinct.
    speed : float
        Path speed, > 0.
    t0 : float
        Start time, >= 0.
    """

    def __init__(self, points, *, speed: float, t0: float = 0.0):
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise ParameterError(
                f"points must be a finite (k, 2) array with k >= 2, got shape {p.shape}"
            )
        seg = np.diff(p, axis=0)
        length = np.linalg.norm(seg, axis=1)
        if not np.all(length > 0):
            k = int(np.argmin(length))
            raise ParameterError(f"waypoints {k} and {k + 1} coincide: {p[k].tolist()}")
        self.points = p
        self.speed = check_positive("speed", speed)
        self.t0 = _time("t0", t0)
        self._dirs = seg / length[:, None]
        self._times = self.t0 + np.concatenate([[0.0], np.cumsum(length)]) / self.speed
        self._peak_speed = self.speed

    def _segment(self, t) -> int:
        """Index of the segment in force at t, or -1 before / after the path."""
        if t < self.t0 or t >= self._times[-1]:
            return -1
        return int(np.searchsorted(self._times, t, side="right") - 1)

    def velocity(self, t):
        k = self._segment(t)
        return np.zeros(2) if k < 0 else self.speed * self._dirs[k]

    def displacement(self, t):
        tc = min(max(t, self.t0), self._times[-1])
        k = min(int(np.searchsorted(self._times, tc, side="right") - 1), len(self._dirs) - 1)
        base = self.points[k] - self.points[0]
        return base + self.speed * (tc - self._times[k]) * self._dirs[k]

    def breakpoints(self, t_final):
        return self._times[(self._times > 0.0) & (self._times < t_final)].copy()

    def as_dict(self):
        return {
            "kind": "waypoints",
            "points": self.points.tolist(),
            "speed": self.speed,
            "t0": self.t0,
        }

    def __repr__(self):
        return f"Waypoints(points={self.points.tolist()!r}, speed={self.speed!r}, t0={self.t0!r})"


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
    reference : Reference
        E.g. ``Step.polar(0.05)``.
    isolated : {"stop", "reference"}
        Feedback mode only: what a leader with no neighbours does.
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
        """Refuse a state the leader index does not fit (called by the runner)."""
        n = x.shape[0]
        if self.leader >= n:
            raise ParameterError(
                f"leader must be in [0, {n - 1}] for n={n}, got leader={self.leader}"
            )

    def field(self, x, edges, t=0.0):
        """Velocities (n, 2) at time t: eq. (5.2), (5.6) or (5.12) by ``mode``."""
        u = swarm_control(self.pair_potential, x, edges)
        ref = self.reference.velocity(t)
        ell = self.leader
        if self.mode == "mixed":
            u[ell] += ref
        elif self.mode == "stubborn":
            u[ell] = ref
        else:
            u[ell] = ref * (1.0 - self._psi(x, edges))
        return u

    def equilibrium_speed(self, u):
        """``max_i ‖u_i − u_ℓ‖``: zero when the swarm translates rigidly with its leader."""
        d = u - u[self.leader]
        return float(np.sqrt(np.einsum("ij,ij->i", d, d)).max())

    def breakpoints(self, t_final):
        return self.reference.breakpoints(t_final)

    # -- leader quantities ----------------------------------------------------------
    def neighbors(self, edges: np.ndarray) -> np.ndarray:
        """Indices of the leader's neighbours ``N_ℓ`` over ``edges``, sorted."""
        ell = self.leader
        at = edges == ell
        return np.sort(np.concatenate([edges[at[:, 0], 1], edges[at[:, 1], 0]]))

    def _psi(self, x, edges) -> float:
        nb = self.neighbors(edges)
        if nb.size == 0:
            return 1.0 if self.isolated == "stop" else 0.0
        dist = float(np.linalg.norm(x[self.leader] - x[nb].mean(axis=0)))
        return (dist - self.r) / (self.s - self.r)

    def psi(self, x, edges=None) -> float:
        """The loss ψ(x_ℓ, x̂_ℓ) of eq. (5.11) (with the ``isolated`` rule when N_ℓ is empty)."""
        from .._validate import check_edges, check_positions

        x = check_positions(x)
        self.check_state(x)
        edges = self.edges(x) if edges is None else check_edges(edges, x.shape[0])
        return self._psi(x, edges)

    def measurement(self, x, edges=None) -> np.ndarray:
        """The leader's measurement y of eq. (5.13), shape (2,).

        The velocity of its neighbours' centroid (eq. 5.9): the mean of the
        neighbours' protocol velocities ``−(A(x)ᵀδ)_j``; zeros with no neighbours.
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

    Returns
    -------
    F : ndarray (2n, 2n)
    G : ndarray (2n, 2)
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

    Returns
    -------
    ndarray, shape (N, rank)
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


def reference_from_params(p) -> Reference:
    """The reference signal a :class:`~distswarm.params.LeaderFollowerParams` describes.

    ``reference="step"``: :meth:`Step.polar` of ``speed`` along ``heading`` from ``t0``;
    ``"ramp"``: a ramp from ``t0`` reaching ``speed`` at ``ramp_end``; ``"waypoints"``:
    the points of ``waypoints`` (``"x,y;x,y;..."``) at ``speed``, from ``t0``.
    """
    if p.reference == "step":
        return Step.polar(p.speed, p.heading, t0=p.t0)
    if p.reference == "ramp":  # LeaderFollowerParams checked ramp_end > t0
        acc = p.speed / (p.ramp_end - p.t0)
        return Ramp([acc * math.cos(p.heading), acc * math.sin(p.heading)], t0=p.t0, t1=p.ramp_end)
    try:
        pts = [[float(v) for v in q.split(",")] for q in p.waypoints.split(";") if q.strip()]
    except ValueError:
        raise ParameterError(f"waypoints must read 'x,y;x,y;...', got {p.waypoints!r}") from None
    return Waypoints(pts, speed=p.speed, t0=p.t0)
