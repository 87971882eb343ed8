"""The collision-localization model of thesis §6.2-6.3 and its two measurement generators.

A domain of M cells with areas ``D_j`` and a column-stochastic transition
matrix P (eq. 6.4). N robots move between cells by P; in the mean-field
approximation their occupancy evolves as ``μ[k+1] = P μ[k]`` (eq. 6.5), the
robots in cell j form a Poisson process of intensity ``λ_j = μ_j N / D_j``
(eq. 6.1), and a robot in cell j bumps into another with probability
``φ_j = 1 − exp(−λ_j A)`` (eq. 6.2), A the collision area. The bump sensor's
observation model is ``G[k] = [[1 − φ[k]], [φ[k]]]`` (eqs. 6.6-6.7).

Measurements come from the model itself (:meth:`CollisionModel.sample`) or
from a microscopic simulation (:func:`simulate_microscopic`) where every robot
has a position and a collision is a real footprint overlap, so the mean-field
approximation is tested, not assumed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import check_int, check_positive, check_rng
from ..errors import ParameterError
from .hmm import _check_prob_vector, check_transition

__all__ = [
    "THESIS_WIDTHS",
    "CircularTrack",
    "CollisionModel",
    "MicroscopicRun",
    "simulate_microscopic",
    "track_transition",
]

#: Cell widths of the thesis' ten-cell circular track (§6.3.1).
THESIS_WIDTHS = (0.2, 0.17, 0.16, 0.11, 0.09, 0.13, 0.15, 0.24, 0.26, 0.28)


def _check_widths(widths) -> np.ndarray:
    w = np.asarray(widths, dtype=np.float64)
    if w.ndim != 1 or w.size < 2:
        raise ParameterError(f"widths must be M >= 2 numbers, got {widths!r}")
    if not np.all(np.isfinite(w)) or w.min() <= 0:
        k = int(np.argmin(np.where(np.isfinite(w), w, -np.inf)))
        raise ParameterError(f"widths must be finite and > 0, got widths[{k}]={float(w[k])!r}")
    return w


def track_transition(widths, epsilon: float) -> np.ndarray:
    """The circular track's transition matrix (thesis §6.3.1, reading notes).

    ``P(i, i) = ε / w_i`` (a narrower cell is harder to leave) and
    ``P(i + 1, i) = 1 − P(i, i)``, cell M wrapping to cell 1; column-stochastic.

    Raises :class:`ParameterError` if some ``ε / w_i`` falls outside [0, 1].

    Parameters
    ----------
    widths : array_like (M,)
        Cell widths ``w_i``, M >= 2, finite and > 0.
    epsilon : float
        The ε of ``P(i, i) = ε / w_i``, >= 0 and <= ``min(widths)``.

    Returns
    -------
    ndarray (M, M)
        P, ``P[i, j] = Prob(q[k+1] = i | q[k] = j)`` (eq. 6.4).

    Raises
    ------
    ParameterError
        If ``widths`` is invalid, ``epsilon`` is negative or not finite, or
        ``epsilon > min(widths)``.
    """
    w = _check_widths(widths)
    eps = check_positive("epsilon", epsilon, allow_zero=True)
    stay = eps / w
    if stay.max() > 1.0:
        i = int(np.argmax(stay))
        raise ParameterError(
            f"epsilon / widths[{i}] = {eps:g} / {w[i]:g} = {stay[i]:.4g} is not a probability: "
            f"epsilon must be <= min(widths) = {w.min():g}"
        )
    M = w.size
    P = np.zeros((M, M))
    idx = np.arange(M)
    P[idx, idx] = stay
    P[(idx + 1) % M, idx] = 1.0 - stay
    return P


@dataclass(frozen=True)
class CircularTrack:
    """A ring of M cells of lengths ``widths`` and band thickness ``thickness``.

    Unrolled, cell j is the rectangle ``[start_j, start_j + w_j) × [0, thickness)``
    of a strip of length ``L = Σ w`` whose ends are joined. Its area is
    ``D_j = w_j · thickness`` (the reading notes' D_j of eq. 6.1).

    Parameters
    ----------
    widths : tuple of float
        The cell lengths ``w_j`` along the track, M >= 2, finite and > 0 (stored as
        a tuple of floats).
    thickness : float
        The band thickness, > 0 (default 0.1, in the widths' length unit).
    """

    widths: tuple
    thickness: float = 0.1

    def __post_init__(self):
        object.__setattr__(self, "widths", tuple(float(v) for v in _check_widths(self.widths)))
        check_positive("thickness", self.thickness)

    @property
    def M(self) -> int:
        """Number of cells."""
        return len(self.widths)

    @property
    def w(self) -> np.ndarray:
        """The cell widths ``w_j`` as an array, shape (M,)."""
        return np.asarray(self.widths)

    @property
    def areas(self) -> np.ndarray:
        """The cell areas ``D_j = w_j · thickness``, shape (M,)."""
        return self.w * self.thickness

    @property
    def length(self) -> float:
        """The track's length ``L = Σ w``."""
        return float(self.w.sum())

    @property
    def starts(self) -> np.ndarray:
        """Where each cell begins along the unrolled track, shape (M,) (0 first)."""
        return np.concatenate([[0.0], np.cumsum(self.w)[:-1]])

    def transition(self, epsilon: float) -> np.ndarray:
        """:func:`track_transition` of this track's widths.

        Parameters
        ----------
        epsilon : float
            The ε of ``P(i, i) = ε / w_i``, >= 0 and <= ``min(widths)``.

        Returns
        -------
        ndarray, shape (M, M)
            The column-stochastic transition matrix P (eq. 6.4).
        """
        return track_transition(self.w, epsilon)


class CollisionModel:
    """The mean-field collision model (thesis eqs. 6.1-6.7).

    Parameters
    ----------
    transition : array_like (M, M)
        Column-stochastic, ``P[i, j] = Prob(q[k+1] = i | q[k] = j)`` (eq. 6.4).
    areas : array_like (M,)
        Cell areas ``D_j`` (> 0).
    agents : int
        Number of robots N (>= 1), the observed one included.
    collision_area : float
        A of eq. (6.2), > 0. The thesis prints ``A = 2πr``; the region it
        describes, where another robot's centre must lie for the footprints of
        radius r to overlap, is a disc of radius 2r, area ``π(2r)²``
        (:meth:`for_radius`'s default).
    mu0 : array_like (M,), optional
        Initial occupancy ``μ[0]``; default uniform over the cells.
    """

    def __init__(self, transition, areas, *, agents: int, collision_area: float, mu0=None):
        self.P = check_transition(transition)
        M = self.P.shape[0]
        D = np.asarray(areas, dtype=np.float64)
        if D.shape != (M,) or not np.all(np.isfinite(D)) or D.min() <= 0:
            raise ParameterError(f"areas must be {M} finite numbers > 0, got {areas!r}")
        self.areas = D
        self.agents = check_int("agents", agents, minimum=1)
        self.collision_area = check_positive("collision_area", collision_area)
        self.mu0 = np.full(M, 1.0 / M) if mu0 is None else _check_prob_vector(mu0, M, "mu0")

    @classmethod
    def for_radius(cls, transition, areas, *, agents: int, robot_radius: float, mu0=None):
        """The model with ``A = π(2r)²`` for robots of footprint radius ``r``.

        Parameters
        ----------
        transition : array_like (M, M)
            Column-stochastic P (eq. 6.4).
        areas : array_like (M,)
            Cell areas ``D_j`` (> 0).
        agents : int
            Number of robots N (>= 1), the observed one included.
        robot_radius : float
            Footprint radius r, > 0.
        mu0 : array_like (M,), optional
            Initial occupancy ``μ[0]``; default uniform over the cells.

        Returns
        -------
        CollisionModel
            The model with ``collision_area = π(2r)²``.
        """
        r = check_positive("robot_radius", robot_radius)
        return cls(transition, areas, agents=agents, collision_area=math.pi * (2 * r) ** 2, mu0=mu0)

    @property
    def M(self) -> int:
        """Number of cells."""
        return self.P.shape[0]

    def occupancy(self, steps: int) -> np.ndarray:
        """``μ[0..steps]`` by ``μ[k+1] = P μ[k]`` (eq. 6.5), shape (steps + 1, M).

        Parameters
        ----------
        steps : int
            Number of steps, >= 0.

        Returns
        -------
        ndarray, shape (steps + 1, M)
            Row k is the occupancy ``μ[k]``, a distribution over the cells.
        """
        steps = check_int("steps", steps, minimum=0)
        mu = np.empty((steps + 1, self.M))
        mu[0] = self.mu0
        for k in range(steps):
            mu[k + 1] = self.P @ mu[k]
        return mu

    def collision_probability(self, steps: int) -> np.ndarray:
        """``φ_j[k] = 1 − exp(−μ_j[k] N A / D_j)`` (eqs. 6.1-6.2), shape (steps + 1, M).

        Parameters
        ----------
        steps : int
            Number of steps, >= 0.

        Returns
        -------
        ndarray, shape (steps + 1, M)
            Row k holds, per cell, the probability ``φ[k]`` that a robot there bumps
            into another at step k.
        """
        lam = self.occupancy(steps) * self.agents / self.areas
        return -np.expm1(-lam * self.collision_area)

    def emission(self, steps: int) -> np.ndarray:
        """``G[k]`` for k = 1..steps (eqs. 6.6-6.7), shape (steps, 2, M): ``[1 − φ, φ]``.

        Parameters
        ----------
        steps : int
            Number of steps, >= 0.

        Returns
        -------
        ndarray, shape (steps, 2, M)
            Entry ``[k - 1, γ, j]`` is the probability of reading ``γ`` (0: no bump,
            1: a bump) at step k in cell j.
        """
        phi = self.collision_probability(steps)[1:]
        return np.stack([1.0 - phi, phi], axis=1)

    def sample(self, steps: int, *, rng, q0: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """A cell path and bump readings drawn from the model itself.

        ``q[0]`` is ``q0`` or drawn from ``μ[0]``; ``q[k+1]`` from column
        ``q[k]`` of P; ``γ[k] ~ Bernoulli(φ_{q[k]}[k])`` for k = 1..steps.

        Parameters
        ----------
        steps : int
            Number of steps, >= 1.
        rng : numpy.random.Generator, int, SeedSequence or None
            Randomness (:func:`distswarm._validate.check_rng`'s convention).
        q0 : int, optional
            The start cell, in ``[0, M)`` (default drawn from ``μ[0]``).

        Returns
        -------
        cells : ndarray of int, shape (steps + 1,)
            The cell path ``q[0..steps]``.
        observations : ndarray of int, shape (steps,)
            The bumps ``γ[1..steps]``, each 0 or 1.
        """
        rng = check_rng(rng)
        steps = check_int("steps", steps, minimum=1)
        phi = self.collision_probability(steps)
        q = np.empty(steps + 1, dtype=np.int64)
        q[0] = self._start(q0, rng)
        cum = np.cumsum(self.P, axis=0)
        u = rng.random(steps)
        for k in range(steps):
            q[k + 1] = min(int(np.searchsorted(cum[:, q[k]], u[k], side="right")), self.M - 1)
        gamma = (rng.random(steps) < phi[np.arange(1, steps + 1), q[1:]]).astype(np.int64)
        return q, gamma

    def _start(self, q0, rng) -> int:
        if q0 is None:
            return int(rng.choice(self.M, p=self.mu0))
        if isinstance(q0, bool) or not 0 <= int(q0) < self.M:
            raise ParameterError(f"q0 must be a cell in [0, {self.M - 1}], got q0={q0!r}")
        return int(q0)

    def with_parameters(self, *, agents=None, transition=None) -> CollisionModel:
        """A copy with another N or P (a filter that believes the wrong numbers).

        Parameters
        ----------
        agents : int, optional
            The number of robots N the copy believes in (default this model's).
        transition : array_like (M, M), optional
            The transition matrix P the copy believes in (default this model's).

        Returns
        -------
        CollisionModel
            A new model with the same areas, collision area and ``μ[0]``.
        """
        return CollisionModel(
            self.P if transition is None else transition,
            self.areas,
            agents=self.agents if agents is None else agents,
            collision_area=self.collision_area,
            mu0=self.mu0,
        )


@dataclass(frozen=True)
class MicroscopicRun:
    """A microscopic run: every robot's cell, robot 0's bumps and positions.

    Parameters
    ----------
    cells : ndarray of int, shape (steps + 1, N)
        The cell of every robot at each step.
    observations : ndarray of int, shape (steps,)
        Whether robot 0 bumped into someone at k = 1..steps: 1 if so, else 0.
    positions : ndarray, shape (steps + 1, N, 2)
        Every robot's position in unrolled track coordinates.
    contacts : ndarray of int, shape (steps,)
        How many robots overlapped robot 0 at k = 1..steps.
    """

    cells: np.ndarray  #: (steps + 1, N) int: cell of every robot
    observations: np.ndarray  #: (steps,) int: robot 0 bumped into someone at k = 1..steps
    positions: np.ndarray  #: (steps + 1, N, 2): unrolled track coordinates
    contacts: np.ndarray  #: (steps,) int: how many robots overlapped robot 0


def simulate_microscopic(
    track: CircularTrack,
    transition,
    *,
    agents: int,
    robot_radius: float,
    steps: int,
    rng,
    mu0=None,
    q0: int | None = None,
    cells0=None,
) -> MicroscopicRun:
    """N robots on the track, each moving between cells by P, with real footprints.

    At each step every robot draws its next cell from P (independently), then
    a uniform position inside that cell's rectangle; robot 0 records a bump
    when another robot's centre is within ``2 r`` (periodic along the track,
    across cell borders too). Initial cells are drawn from ``μ[0]`` (default
    uniform), robot 0's is ``q0`` if given. Nothing here assumes the Poisson
    or mean-field approximation of eqs. (6.1)-(6.2).

    Parameters
    ----------
    track : CircularTrack
        The ring of M cells (widths and band thickness).
    transition : array_like (M, M)
        Column-stochastic P (eq. 6.4), of the track's M.
    agents : int, keyword-only
        Number of robots N, >= 1, robot 0 (the observed one) included.
    robot_radius : float, keyword-only
        Footprint radius r, > 0 (a bump: centres within 2r), in the track's length
        unit.
    steps : int, keyword-only
        Number of steps T, >= 1.
    rng : numpy.random.Generator, int, SeedSequence or None, keyword-only
        Randomness (:func:`distswarm._validate.check_rng`'s convention).
    mu0 : array_like (M,), optional, keyword-only
        Initial occupancy ``μ[0]`` the start cells are drawn from (default
        uniform).
    q0 : int, optional, keyword-only
        Robot 0's start cell, in ``[0, M)`` (default drawn from ``μ[0]``).
    cells0 : array_like (N,) of int, optional, keyword-only
        Every robot's start cell, in ``[0, M)`` (default drawn from ``μ[0]``; with
        ``q0``, robot 0's is ``q0``).

    Returns
    -------
    MicroscopicRun
        Every robot's cells (T + 1, N), robot 0's bumps (T,) and contact counts
        (T,) for k = 1..T, and all positions (T + 1, N, 2).

    Raises
    ------
    ParameterError
        If ``transition`` is not column-stochastic or not M × M, or ``agents``,
        ``robot_radius``, ``steps``, ``mu0``, ``q0``, ``cells0`` or ``rng`` is invalid.
    """
    rng = check_rng(rng)
    P = check_transition(transition)
    if P.shape[0] != track.M:
        raise ParameterError(
            f"transition is {P.shape[0]} x {P.shape[0]} but the track has M={track.M}"
        )
    N = check_int("agents", agents, minimum=1)
    r = check_positive("robot_radius", robot_radius)
    steps = check_int("steps", steps, minimum=1)
    M = track.M
    mu = np.full(M, 1.0 / M) if mu0 is None else _check_prob_vector(mu0, M, "mu0")
    cells = np.empty((steps + 1, N), dtype=np.int64)
    cells[0] = rng.choice(M, size=N, p=mu)
    if cells0 is not None:
        c0 = np.asarray(cells0)
        if (
            c0.shape != (N,)
            or not np.issubdtype(c0.dtype, np.integer)
            or c0.min() < 0
            or c0.max() >= M
        ):
            raise ParameterError(f"cells0 must be {N} cells in [0, {M - 1}], got cells0={cells0!r}")
        cells[0] = c0
    if q0 is not None:
        if isinstance(q0, bool) or not 0 <= int(q0) < M:
            raise ParameterError(f"q0 must be a cell in [0, {M - 1}], got q0={q0!r}")
        cells[0, 0] = int(q0)
    cum = np.cumsum(P, axis=0)
    starts, w, h, L = track.starts, track.w, track.thickness, track.length
    pos = np.empty((steps + 1, N, 2))
    obs = np.empty(steps, dtype=np.int64)
    contacts = np.empty(steps, dtype=np.int64)

    def place(c):
        return np.c_[starts[c] + w[c] * rng.random(c.size), h * rng.random(c.size)]

    pos[0] = place(cells[0])
    for k in range(steps):
        u = rng.random(N)
        nxt = (u[:, None] >= cum[:, cells[k]].T).sum(axis=1)
        cells[k + 1] = np.minimum(nxt, M - 1)
        pos[k + 1] = place(cells[k + 1])
        d = pos[k + 1, 1:] - pos[k + 1, 0]
        d[:, 0] = (d[:, 0] + 0.5 * L) % L - 0.5 * L  # the track is a ring
        hit = int(np.sum(np.einsum("ij,ij->i", d, d) <= (2 * r) ** 2))
        contacts[k] = hit
        obs[k] = int(hit > 0)
    return MicroscopicRun(cells, obs, pos, contacts)
