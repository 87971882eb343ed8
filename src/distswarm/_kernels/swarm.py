"""The large-swarm state (:class:`CellSwarm`) and the kernel-call census of the benchmarks."""

from __future__ import annotations

import numpy as np

from ..errors import CoincidentAgentsError, ParameterError
from ._compiled import _advance, _bounds, _cell_components, _cells, _scatter_state, _unsort
from ._core import _Kernel
from .fields import _cell_field, cell_field, fused_field
from .grid import (
    CellGrid,
    _buffer,
    _geometry,
    _sort_keys,
    _spread_message,
    cell_edges,
)


class CellSwarm:
    """A swarm kept sorted by cell, advanced by Euler steps of the aggregation (eqs. 1.2, 4.6).

    The large-swarm runner's state (:func:`distswarm.sim.large.simulate_large`):
    coordinates as two contiguous arrays in cell order, with ``ids`` (the original
    index of each). Each :meth:`step` re-sorts the agents into cells (bucket keys
    and histograms in one pass, the state moved in a second: no order array, no
    gather; the agents mostly stay in their cells, so the moves are nearly
    sequential) and runs one kernel: :func:`_cells` on a dense grid (which
    also yields the next step's bounding box), :func:`fused_field` on a hashed one.
    Every buffer is allocated once. Nothing per step in Python grows with n.

    Parameters
    ----------
    x : ndarray (n, 2)
        Trusted, finite positions (n >= 2).
    s, r : float
        The protocol's sensing radius and target distance.
    ids : ndarray (n,), optional
        Original indices of the rows of ``x`` (a resumed run); default ``arange(n)``.
    track : bool
        Keep the positions before each step (:attr:`prev`), carried through every sort:
        what :meth:`counted_step` and :meth:`counted_field` count edges born and
        collisions begun against (the counted runner of :func:`distswarm.simulate`).
        Until the first step they are the current positions.
    """

    def __init__(
        self,
        x: np.ndarray,
        s: float,
        r: float,
        ids: np.ndarray | None = None,
        *,
        track: bool = False,
    ):
        n = x.shape[0]
        self.s, self.r, self.n = float(s), float(r), n
        self.px, self.py = np.ascontiguousarray(x[:, 0]), np.ascontiguousarray(x[:, 1])
        self.ids = np.arange(n) if ids is None else np.asarray(ids, np.int64).copy()
        self._spare = (np.empty(n), np.empty(n), np.empty(n, np.int64))
        self.lo, self.hi, bad = _bounds(self.px, self.py)
        self.finite = bad == 0
        self.grid: CellGrid | None = None  # valid while ``sorted``
        self.sorted = False
        self._work: dict = {}
        self._identity = None
        #: the previous step's positions in the current order (``track``), else None
        self.prev = (self.px.copy(), self.py.copy()) if track else None
        self._prev_spare = (np.empty(n), np.empty(n)) if track else None

    @property
    def x(self) -> np.ndarray:
        """Positions (n, 2) in the current (cell) order: row ``p`` is agent ``ids[p]``."""
        return np.column_stack([self.px, self.py])

    def positions(self) -> np.ndarray:
        """Positions (n, 2) in the original order."""
        out = np.empty((self.n, 2))
        out[self.ids, 0] = self.px
        out[self.ids, 1] = self.py
        return out

    def sort(self) -> CellGrid | None:
        """Sort the agents into the cells of their current positions; the grid.

        ``None`` (nothing moved) when the box spans more than :data:`MAX_CELL_SPAN`
        cells of ``s``.
        """
        if self.sorted:
            return self.grid
        geo = _geometry(self.lo, self.hi, self.s, self.n)
        if geo is None:
            return None
        keys, hist, start = _sort_keys(self.px, self.py, self.lo, geo, self._work)
        qx, qy, qids = self._spare
        if self.prev is None:
            none = self._work.setdefault("none", np.empty(0))
            _scatter_state(keys, hist, self.px, self.py, self.ids, qx, qy, qids,
                           none, none, none, none)  # fmt: skip
        else:  # the previous positions moved with the state
            (ax, ay), (bx, by) = self.prev, self._prev_spare
            _scatter_state(keys, hist, self.px, self.py, self.ids, qx, qy, qids, ax, ay, bx, by)
            self.prev, self._prev_spare = (bx, by), (ax, ay)
        self._spare = (self.px, self.py, self.ids)
        self.px, self.py, self.ids = qx, qy, qids
        cell, nx, ny, dense, _, mask = geo
        order = None
        if not dense:  # the general kernels read an order: the identity now
            if self._identity is None:
                self._identity = np.arange(self.n)
            order = self._identity
        self.grid = CellGrid(self.lo.copy(), cell, nx, ny, dense, mask, order, start)
        self.sorted = True
        return self.grid

    def field(self):
        """Sort, then :func:`fused_field` (field and per-agent statistics) in the cell order."""
        g = self.sort()
        if g is None:
            raise ParameterError(_spread_message(self.s))
        if g.dense:
            return _cell_field(self.px, self.py, g, self.s, self.r, self._work)
        return fused_field(self.x, self.s, self.r, g, in_cell_order=True)

    def row_of(self, agent: int) -> int:
        """The row (current order) holding original agent ``agent``."""
        return int(np.flatnonzero(self.ids == agent)[0])

    def near(self, row: int) -> np.ndarray:
        """Rows (current order) of the agents within ``s`` of the one at ``row``
        (``d² <= s²``, the s-disk graph's test), itself excluded, sorted. Sorts first."""
        g = self.sort()
        if g is None:
            raise ParameterError(_spread_message(self.s))
        xa, ya = self.px[row], self.py[row]
        if g.dense:
            rows = _rows_within(self.px, self.py, g.start, g.lo, g.cell, g.nx, g.ny, xa, ya, self.s)
        else:  # hashed cells: a scan
            rows = _within(self.px, self.py, np.arange(self.n), xa, ya, self.s)
        rows = np.sort(rows)
        return rows[rows != row]

    def advance(self, u: np.ndarray, dt: float) -> None:
        """``x += dt·u`` with a field ``u`` in the current order (from :meth:`field`)."""
        qx, qy, _ = self._spare
        _advance(self.px, self.py, u, float(dt), qx, qy)
        self._moved(qx, qy)
        self.lo, self.hi, bad = _bounds(self.px, self.py)
        self.finite = bad == 0

    def step(self, dt: float) -> None:
        """One Euler step ``x += dt·u(x)`` (eqs. 1.2, 4.6); ``finite`` says if it stayed finite.

        Raises
        ------
        ParameterError
            If the agents span more than :data:`MAX_CELL_SPAN` cells of ``s``.
        CoincidentAgentsError
            On a hashed grid only, if two agents coincide (a dense grid's kernel
            does not check: see :func:`_cells`).
        """
        g = self.sort()
        if g is None:
            raise ParameterError(_spread_message(self.s))
        if not g.dense:
            self.advance(self.field()[0], dt)
            return
        qx, qy, _ = self._spare
        cb = _buffer(self._work, "cb", 5 * g.nx, np.float64).reshape(g.nx, 5)
        none = self._work.setdefault("none", np.empty(0))
        _cells(self.px, self.py, g.start, g.nx, g.ny, self.s**2, (self.r,), float(dt), 0,
               qx, qy, none, none, none, none, cb, none, none, 0.0, 0.0)  # fmt: skip
        self.take(cb)

    def counted_step(self, dt: float, c2: float, c2p: float) -> np.ndarray | None:
        """The Euler step of :meth:`step` on a dense grid, counting against :attr:`prev`
        (``track``): the per-column table of ``_cells`` mode 3 (nx, 11: bounds, the largest
        ``‖u‖²``, neighbour counts, edges born and collisions begun, each pair from both
        ends, within ``d² <= c2`` now and not ``<= c2p`` before). The new positions are
        held until :meth:`take` (a runner that stops here keeps the current ones). None,
        with nothing done, on a hashed grid or where the agents span too many cells for
        any grid. Coincident agents are counted (column 10), not raised.
        """
        g = self.sort()
        if g is None or not g.dense:
            return None
        qx, qy, _ = self._spare
        cb = _buffer(self._work, "cb11", 11 * g.nx, np.float64).reshape(g.nx, 11)
        none = self._work.setdefault("none", np.empty(0))
        _cells(self.px, self.py, g.start, g.nx, g.ny, self.s**2, (self.r,), float(dt), 3,
               qx, qy, none, none, none, none, cb, *self.prev, float(c2), float(c2p))  # fmt: skip
        return cb

    def take(self, cb: np.ndarray) -> None:
        """Take the positions the last :meth:`step` or :meth:`counted_step` computed, with the
        bounds and finiteness of its table ``cb``."""
        self._moved(*self._spare[:2])
        self.lo, self.hi = cb[:, :2].min(axis=0), cb[:, 2:4].max(axis=0)
        self.finite = not cb[:, 4].any()

    def counted_field(self, c2: float, c2p: float):
        """:meth:`field` on a dense grid with the counts of :meth:`counted_step`:
        ``(u, degree, energy, nearest, born, begun)``, the last two summed over the agents
        (each pair twice). None, with nothing done, on a hashed grid or where the agents
        span too many cells for any grid.

        Raises
        ------
        CoincidentAgentsError
            If two agents coincide.
        """
        g = self.sort()
        if g is None or not g.dense:
            return None
        return _cell_field(self.px, self.py, g, self.s, self.r, self._work,
                           prev=self.prev, c2=c2, c2p=c2p)  # fmt: skip

    def components(self) -> int | None:
        """Connected components of the s-disk graph now (``d² <= s²``), by union-find over
        the cells (no edge list); None, with nothing done, on a hashed grid."""
        g = self.sort()
        if g is None or not g.dense:
            return None
        return int(_cell_components(self.px, self.py, g.start, g.nx, g.ny, self.s**2))

    def _moved(self, qx, qy) -> None:
        if self.prev is None:
            self._spare = (self.px, self.py, self._spare[2])
        else:  # the positions now become the previous ones
            self._spare = (*self.prev, self._spare[2])
            self.prev = (self.px, self.py)
        self.px, self.py = qx, qy
        self.sorted = False


def _coincident_pair(x: np.ndarray, i: int) -> CoincidentAgentsError:
    """The reference's error for agent ``i`` (caller's order) and the first agent at
    distance 0 from it (its squared distance 0 in floating point: an underflow counts, as
    in the kernels and the reference)."""
    dx, dy = x[:, 0] - x[i, 0], x[:, 1] - x[i, 1]
    d2 = dx * dx + dy * dy
    same = np.flatnonzero(d2 == 0.0)
    if same.size < 2:  # the kernel's rounding differed: the nearest other agent
        d2[i] = np.inf
        same = np.sort([i, int(np.argmin(d2))])
    i, j = (int(v) for v in same[:2])
    return CoincidentAgentsError(
        f"agents {i} and {j} are coincident (distance 0.0): the direction between them "
        "is undefined (thesis eq. 4.12)",
        i,
        j,
    )


def ordered_field(
    x: np.ndarray,
    s: float,
    r: float,
    work: dict | None = None,
    *,
    around: int | None = None,
    gain=None,
):
    """The aggregation field ``u_i = −Σ_{j∈N_i} (d_ij − r)/d_ij (x_i − x_j)`` (thesis eq.
    4.6) of trusted positions ``x`` (n, 2), returned in the caller's order.

    The large-swarm step's path, for one call: the agents are counting-sorted into
    cells (two passes), the field is one vectorised kernel over the cell order
    (:func:`_cells`, no edge list) and comes back to the caller's order by one
    scatter. A box too sparse for a dense grid takes :func:`fused_field` (hashed
    cells, the caller's order); ``None`` when the agents span more than
    :data:`MAX_CELL_SPAN` cells of ``s`` (the caller takes the k-d tree path).
    ``work``: scratch arrays kept for the next call. ``around``: an agent whose
    neighbours within ``s`` (``d² <= s²``, the s-disk graph's test) are also wanted;
    the result is then ``(u, neighbours)``, the neighbours sorted, read off its 3 × 3
    cells (on a hashed grid, by a scan). ``gain``: ``(kernel, p)``, a
    :func:`~distswarm._kernels.custom_cells` build and its gain's parameters, for a
    user's compiled gain in place of the aggregation law's (``r`` unused); None on a
    hashed grid (its kernel inlines the aggregation law).

    Raises
    ------
    CoincidentAgentsError
        If two agents coincide (as the reference :func:`~distswarm.swarm_control`).
    """
    n = x.shape[0]
    work = {} if work is None else work
    px = _buffer(work, "px", n, np.float64)
    py = _buffer(work, "py", n, np.float64)
    px[:], py[:] = x[:, 0], x[:, 1]
    lo, hi, _ = _bounds(px, py)
    geo = _geometry(lo, hi, s, n)
    if geo is None:
        return None
    if not geo[3] and gain is not None:
        return None
    if not geo[3]:  # hashed: the general kernel reads the caller's order itself
        try:
            u = fused_field(x, s, r)[0]
        except CoincidentAgentsError as err:
            raise _coincident_pair(x, err.i) from None
        if around is None:
            return u
        nb = _within(x[:, 0], x[:, 1], np.arange(n), x[around, 0], x[around, 1], s)
        return u, nb[nb != around]
    keys, hist, start = _sort_keys(px, py, lo, geo, work)
    qx, qy = _buffer(work, "qx", n, np.float64), _buffer(work, "qy", n, np.float64)
    ids = _buffer(work, "ids", n, np.int64)
    order = _buffer(work, "arange", n, np.int64)
    if work.get("arange_n") != n:
        order[:] = np.arange(n)
        work["arange_n"] = n
    none = work.setdefault("none", np.empty(0))
    _scatter_state(keys, hist, px, py, order, qx, qy, ids, none, none, none, none)
    _, nx, ny = geo[:3]
    ox, oy = _buffer(work, "ox", n, np.float64), _buffer(work, "oy", n, np.float64)
    zeros = _buffer(work, "zeros", n, np.float64)
    cb = _buffer(work, "cb", 5 * nx, np.float64).reshape(nx, 5)
    cells, p = (_cells, (float(r),)) if gain is None else gain
    cells(qx, qy, start, nx, ny, s * s, p, 0.0, 2, ox, oy, none, none, none, zeros, cb,
           none, none, 0.0, 0.0)  # fmt: skip
    if n and zeros.max() > 1.0:  # itself, and another agent at distance 0
        raise _coincident_pair(x, int(ids[zeros > 1.0].min()))
    u = np.empty((n, 2))
    _unsort(ids, ox, oy, u)
    if around is None:
        return u
    rows = _rows_within(qx, qy, start, lo, geo[0], nx, ny, x[around, 0], x[around, 1], s)
    nb = np.sort(ids[rows])
    return u, nb[nb != around]


def _rows_within(px, py, start, lo, cell, nx, ny, xa, ya, s) -> np.ndarray:
    """Rows of the cell-ordered positions ``px, py`` (a dense grid: ``start``, ``lo``,
    ``cell``, ``nx``, ``ny``) within ``s`` of the point ``(xa, ya)`` in the grid's box
    (``d² <= s²``, the s-disk graph's test; the point's own row included): its 3 × 3
    cells, by the key arithmetic of ``_key_hist``."""
    inv = 1.0 / cell
    cx, cy = int(np.int64((xa - lo[0]) * inv)), int(np.int64((ya - lo[1]) * inv))
    y0, y1 = max(cy - 1, 0), min(cy + 1, ny - 1)
    p = np.concatenate(
        [
            np.arange(start[ax * ny + y0], start[ax * ny + y1 + 1])
            for ax in range(max(cx - 1, 0), min(cx + 2, nx))
        ]
    )
    return _within(px[p], py[p], p, xa, ya, s)


def _within(px, py, rows, xa, ya, s) -> np.ndarray:
    """The ``rows`` whose points ``(px, py)`` lie within ``s`` of ``(xa, ya)``: ``d² <= s²``,
    the s-disk graph's test."""
    dx, dy = px - xa, py - ya
    return rows[dx * dx + dy * dy <= s * s]


def _every_kernel_call(x: np.ndarray, s: float, r: float) -> list:
    """Every compiled kernel called once or more on ``x``, as ``(kernel, copied args)``.

    Runs the pipelines that use them: :func:`cell_edges` and :func:`cell_field`
    (what ``simulate`` calls), :func:`fused_field` on two clusters far apart (the
    hashed grid), a :class:`CellSwarm` step, record field and advance (what
    ``simulate_large`` calls) and :func:`ordered_field` (what ``control`` calls). For
    the build tests and ``benchmarks/threads_bench.py``.
    """
    calls = []
    call = _Kernel.__call__

    def spy(self, *args):
        calls.append((self, [a.copy() if isinstance(a, np.ndarray) else a for a in args]))
        return call(self, *args)

    _Kernel.__call__ = spy
    try:
        cell_field(x, cell_edges(x, s), r)
        far = x.copy()
        far[: x.shape[0] // 2] += 1e6
        fused_field(far, s, r)
        sw = CellSwarm(x, s, r)
        sw.step(0.01)
        sw.advance(sw.field()[0], 0.01)
        ordered_field(x, s, r)
        from .baselines import vicsek_step

        box = float(np.ptp(x, axis=0).max()) + s
        theta = np.linspace(-np.pi, np.pi, x.shape[0], endpoint=False)
        vicsek_step(x - x.min(axis=0), theta, box, s, 0.03, np.zeros(x.shape[0]))
        small = x[: min(x.shape[0], 50)]
        vicsek_step(
            small - small.min(axis=0),
            theta[: small.shape[0]],
            2.0 * s,
            s,
            0.03,
            np.zeros(small.shape[0]),
        )
    finally:
        _Kernel.__call__ = call
    return calls
