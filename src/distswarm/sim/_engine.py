"""The large-swarm engine: the one state and step behind both discrete runners on cells.

:func:`distswarm.sim.large.simulate_large` (summary records, checkpoints) and the counted
runner of :func:`distswarm.simulate` (``events="counted"``: a recorded run with the edges
born and lost counted) are two recording modes of :class:`Engine`: a
:class:`~distswarm._kernels.CellSwarm` advanced by Euler steps (thesis eq. 1.2) of the
aggregation protocol (eq. 4.6) or of its leader-follower control (§5.3, the leader's
row set by its law, eqs. 5.2, 5.6, 5.12, after the protocol's kernel). The behaviour is
defined here once for both.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import _kernels as kernels


class Stats(NamedTuple):
    """The engine's state at one step, in its (cell) order."""

    u: np.ndarray  #: (n, 2) the field, the leader's row by its law (may view scratch)
    deg: np.ndarray  #: (n,) neighbours within s
    energy: np.ndarray  #: (n,) shares of the potential over the edges (eq. 4.8; they sum to it)
    #: (n,) the nearest other agent within s, inf if none (on a hashed grid without
    #: ``track``: the nearest in its 3 × 3 cells, which may be beyond s)
    dmin: np.ndarray
    pot: float  #: the potential over the edges (eq. 4.8)
    speed: float  #: the equilibrium speed: max ‖u_i‖, or max ‖u_i − u_ℓ‖ with a leader
    born: float  #: edges born since the previous step, twice per pair (tracking; else 0)
    #: collisions begun, twice per pair, and once per agent where ``c2p < 0 < c2``
    hits: float


class Engine:
    """A behaviour's Euler steps on the cell-ordered state.

    Parameters
    ----------
    behavior : Aggregation or LeaderFollower
    x : ndarray (n, 2)
        Trusted, finite positions (rows in the order of ``ids``).
    ids : ndarray (n,), optional
        Original index of each row (a resumed run).
    track : bool
        Keep the previous step's positions and count edges born and collisions begun
        against them (:class:`~distswarm._kernels.CellSwarm`'s ``track``).
    """

    def __init__(self, behavior, x, ids=None, *, track: bool = False):
        from ..behaviors.leader import LeaderFollower

        self.behavior = behavior
        self.lead = behavior if isinstance(behavior, LeaderFollower) else None
        self.sw = kernels.CellSwarm(x, behavior.s, behavior.pair_potential.r, ids, track=track)

    def stats(self, t: float, c2: float = -1.0, c2p: float = -1.0) -> Stats:
        """The field and per-agent statistics now (the statistics kernel), and with
        ``track`` the counts against the previous positions (``c2``, ``c2p``: the squared
        collision distance now and before; -1: none). Where there is no dense grid: the
        fused kernel on a hashed grid without ``track``, else the behaviour's own edges
        and field (:func:`_by_edges`).

        Raises
        ------
        CoincidentAgentsError
            If two agents coincide.
        """
        sw = self.sw
        g = sw.sort()
        born = hits = 0.0
        if g is not None and g.dense and sw.prev is not None:
            u, deg, energy, dmin, born, hits = sw.counted_field(c2, c2p)
        elif g is not None and sw.prev is None:
            u, deg, energy, dmin = sw.field()
        else:
            return _by_edges(self, t, c2, c2p)
        if self.lead is None:
            speed = math.sqrt(float(np.einsum("ij,ij->i", u, u).max()))
        else:  # the leader's row by its law; the speed relative to it (equilibrium_speed)
            p = sw.row_of(self.lead.leader)
            u[p] = self._leader(p, u[p], t)
            rel = u - u[p]
            speed = math.sqrt(float(np.einsum("ij,ij->i", rel, rel).max()))
        return Stats(u, deg, energy, dmin, float(energy.sum()), speed, born, hits)

    def step(self, dt: float, t: float) -> None:
        """One Euler step that keeps nothing of the field (``simulate_large`` between
        records): the fused kernel, then the leader's row by its law. ``sw.finite`` says
        whether the state stayed finite.

        Raises
        ------
        ParameterError
            If the agents span too many cells for a grid.
        CoincidentAgentsError
            On a hashed grid only (see :meth:`~distswarm._kernels.CellSwarm.step`).
        """
        sw, lead = self.sw, self.lead
        if lead is None:
            sw.step(dt)
            return
        sw.sort()
        p = sw.row_of(lead.leader)
        x_l = np.array([sw.px[p], sw.py[p]])
        mixed = lead.mode == "mixed"
        v = None if mixed else self._leader(p, None, t)
        sw.step(dt)
        if mixed:  # the kernel moved it by its protocol input: add the reference
            new = np.array([sw.px[p], sw.py[p]]) + dt * lead.reference.velocity(t)
        else:
            new = x_l + dt * v
        sw.px[p], sw.py[p] = new
        sw.lo, sw.hi = np.minimum(sw.lo, new), np.maximum(sw.hi, new)
        sw.finite = sw.finite and bool(np.all(np.isfinite(new)))

    def propose(self, dt: float, c2: float, c2p: float) -> np.ndarray | None:
        """The counted Euler step without a leader (``_cells`` mode 3), not yet taken: its
        table (see :meth:`~distswarm._kernels.CellSwarm.counted_step`), or None where there
        is no dense grid or there is a leader (then :meth:`stats` and :meth:`advance`)."""
        if self.lead is not None:
            return None
        return self.sw.counted_step(dt, c2, c2p)

    def take(self, cb: np.ndarray) -> None:
        """Take the step :meth:`propose` computed."""
        self.sw.take(cb)

    def advance(self, u: np.ndarray, dt: float) -> None:
        """``x += dt·u`` for a field from :meth:`stats`."""
        self.sw.advance(u, dt)

    def positions(self) -> np.ndarray:
        """Positions (n, 2) in the original order."""
        return self.sw.positions()

    def previous(self) -> np.ndarray:
        """The positions before the last step (``track``), in the original order."""
        sw = self.sw
        out = np.empty((sw.n, 2))
        out[sw.ids, 0], out[sw.ids, 1] = sw.prev
        return out

    def _leader(self, p: int, protocol, t: float) -> np.ndarray:
        """The leader's velocity (eqs. 5.2, 5.6, 5.12) at row ``p`` (sorted state), its
        neighbours read off its 3 × 3 cells."""
        sw = self.sw
        x_l = np.array([sw.px[p], sw.py[p]])

        def neighbours():
            rows = sw.near(p)
            return np.column_stack([sw.px[rows], sw.py[rows]])

        return self.lead.leader_velocity(protocol, x_l, neighbours, t)


def _by_edges(engine: Engine, t: float, c2: float, c2p: float) -> Stats:
    """:meth:`Engine.stats` where there is no dense grid to count on (a hashed grid with
    ``track``, or agents too spread for any grid): the behaviour's own edges and field in
    the caller's order (the leader's row included), put back into the engine's order; the
    counts from edge lists (:func:`begun_by_edges`)."""
    from .runner import _edge_lengths

    sw, b = engine.sw, engine.behavior
    n = sw.n
    x = engine.positions()
    e = b.edges(x)
    u = b.field(x, e, t)
    d = _edge_lengths(x, e)
    deg = np.bincount(e.ravel(), minlength=n)
    energy = np.zeros(n)  # each edge's φ(d) shared by its two ends
    half = 0.5 * b.pair_potential.energy(d)
    np.add.at(energy, e[:, 0], half)
    np.add.at(energy, e[:, 1], half)
    dmin = np.full(n, np.inf)
    np.minimum.at(dmin, e[:, 0], d)
    np.minimum.at(dmin, e[:, 1], d)
    born = hits = 0.0
    if sw.prev is not None:
        born, hits = begun_by_edges(engine, c2, c2p, now=(x, e))
    p = sw.ids
    pot = float(b.pair_potential.energy(d).sum())  # (the full runner's sum, in its order)
    return Stats(u[p], deg[p], energy[p], dmin[p], pot, b.equilibrium_speed(u), born, hits)


def begun_by_edges(engine: Engine, c2: float, c2p: float, now=None) -> tuple[float, float]:
    """The counts of ``_cells`` mode 4 from edge lists: the edges born and collisions begun
    between the engine's previous and current positions, twice per pair, plus one per
    agent where ``c2p < 0 < c2`` (the kernel counts each agent with itself). ``now``: the
    current positions and edges, where the caller has them."""
    from .runner import _member, _sorted_keys

    b, n = engine.behavior, engine.sw.n
    prev = engine.previous()
    x, e_now = (engine.positions(), None) if now is None else now
    e_now = b.edges(x) if e_now is None else e_now
    e_prev = b.edges(prev)
    k_now, k_prev = _sorted_keys(e_now, n), _sorted_keys(e_prev, n)
    born = int((~_member(k_now, k_prev)).sum())
    near = k_now[_squared_lengths(x, e_now) <= c2]
    before = k_prev[_squared_lengths(prev, e_prev) <= c2p]
    hits = int((~_member(near, before)).sum())
    return 2.0 * born, 2.0 * hits + (n if c2p < 0 < c2 else 0)


def _squared_lengths(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Each edge's squared length, as the kernels compute it (``dx·dx + dy·dy``)."""
    z = x[edges[:, 0]] - x[edges[:, 1]]
    return z[:, 0] * z[:, 0] + z[:, 1] * z[:, 1]
