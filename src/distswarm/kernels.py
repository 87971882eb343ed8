"""Compiled neighbour search and pair interactions: a cell list in Numba.

The s-disk graph (thesis §4.1.1) and the pair-potential field (eq. 4.6) are the
hot loop of every distance-based behaviour. This module does both in O(n + m)
time and memory with a uniform grid of cells of side ``s``: agents within ``s``
of each other lie in the same or adjacent cells, so each agent looks at its 3 × 3
block of cells only.

* The grid is a counting sort of the agents by cell (no per-cell lists), in a
  dense table when the bounding box has at most ``2n + 64`` cells and in a hash
  table of ``2^k >= 2n`` buckets otherwise, so clusters far apart and empty space
  cost no memory. Buckets that collide only add candidates (every candidate's
  distance is checked), never lose a pair.
* :func:`cell_edges` returns exactly the edges of :func:`scipy.spatial.cKDTree`'s
  ``query_pairs`` (``i < j``, sorted), after counting them: a graph too dense for
  ``max_edges`` is refused with the count and the memory it would need, never
  truncated.
* :func:`cell_field` is the aggregation field ``u_i = −Σ_j (d_ij − r)/d_ij (x_i −
  x_j)`` (eq. 4.6) over given edges; :func:`fused_field` computes it straight from
  the grid (no edge list), with per-agent degree, energy and closest neighbour,
  and :func:`euler_step` is the Euler step ``x + dt·u`` (eq. 1.2) in one
  vectorised pass (AVX2 here), both for the large-swarm runner
  (:func:`distswarm.sim.large.simulate_large`).

The NumPy/SciPy implementations in :mod:`distswarm.graphs.proximity` and
:mod:`distswarm.potentials` are the reference: the tests hold these kernels equal
to them. :func:`use_backend` switches every caller between the two.
"""

from __future__ import annotations

import contextlib
import math
import os

import numpy as np

from .errors import CoincidentAgentsError, ParameterError

try:  # Numba is a dependency; the reference path still works without it
    import numba as nb
    from numba import njit, prange
except ImportError:  # pragma: no cover - exercised only where numba is missing
    nb = None

__all__ = [
    "BACKENDS",
    "CELL_MARGIN",
    "MAX_CELL_SPAN",
    "CellGrid",
    "DenseGraphError",
    "backend",
    "build_grid",
    "cell_edges",
    "cell_field",
    "check_density",
    "euler_step",
    "fused_field",
    "gather",
    "use_backend",
]

BACKENDS = ("numba", "reference")
#: cells are ``s·(1 + CELL_MARGIN)`` wide, so rounding never puts a pair two cells apart
CELL_MARGIN = 1e-7
#: above this many cells across the box (coordinates too spread for the margin), use the k-d tree
MAX_CELL_SPAN = 1e8
#: default refusal threshold of :func:`cell_edges`: 2^28 edges, 4 GiB of int64 pairs
DEFAULT_MAX_EDGES = 1 << 28
_CHUNK = 256  # agents a parallel work item (each allocates its scratch once)
#: the Euler step's kernel may reassociate sums and use a reciprocal (no approximate functions)
_FASTMATH = {"reassoc", "contract", "nsz", "arcp"}
_BUF = 64  # neighbours buffered before their field terms are summed

_backend = os.environ.get("DISTSWARM_BACKEND", "numba" if nb is not None else "reference")


class DenseGraphError(ParameterError):
    """The s-disk graph has too many edges for the memory allowed (``max_edges``)."""


def backend() -> str:
    """The neighbour backend in use: ``"numba"`` (default) or ``"reference"`` (NumPy/SciPy)."""
    return _backend


@contextlib.contextmanager
def use_backend(name: str):
    """Use backend ``name`` inside a ``with`` block (``DISTSWARM_BACKEND`` sets the default)."""
    global _backend
    if name not in BACKENDS:
        raise ParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {name!r}")
    if name == "numba" and nb is None:  # pragma: no cover
        raise ParameterError("backend 'numba' needs the numba package")
    old, _backend = _backend, name
    try:
        yield
    finally:
        _backend = old


def _compiled() -> bool:
    return _backend == "numba" and nb is not None


# -- the grid ---------------------------------------------------------------------------------
class CellGrid:
    """Agents sorted by cell: ``order`` (agent ids by bucket), ``start`` (bucket offsets).

    ``dense``: bucket = ``cx·ny + cy`` over an ``nx × ny`` box; otherwise a hash of
    ``(cx, cy)`` masked to ``mask + 1`` buckets. Built by :func:`build_grid`.
    """

    __slots__ = ("cell", "dense", "lo", "mask", "nx", "ny", "order", "start")

    def __init__(self, lo, cell, nx, ny, dense, mask, order, start):
        self.lo, self.cell, self.nx, self.ny = lo, cell, nx, ny
        self.dense, self.mask, self.order, self.start = dense, mask, order, start

    @property
    def buckets(self) -> int:
        return int(self.start.shape[0] - 1)


def _buffer(work: dict | None, name: str, size: int, dtype) -> np.ndarray:
    """A scratch array of ``size`` from ``work`` (kept there for the next call), or a new one."""
    if work is None:
        return np.empty(size, dtype)
    buf = work.get(name)
    if buf is None or buf.shape[0] < size:
        buf = work[name] = np.empty(max(size, 1), dtype)
    return buf[:size]


def build_grid(x: np.ndarray, s: float, work: dict | None = None) -> CellGrid | None:
    """The cell grid of trusted positions ``x`` (n, 2) for radius ``s``.

    Returns ``None`` when the box spans more than :data:`MAX_CELL_SPAN` cells on an
    axis (the caller then uses the k-d tree). ``work``: a dict of scratch arrays
    reused from call to call (a loop that builds a grid every step; fresh
    arrays of 10⁶ agents cost page faults each time); the grid's arrays are then
    views into it, valid until the next call with the same ``work``.
    """
    n = x.shape[0]
    lo, hi = _bounds(x)
    span = hi - lo
    cell = s * (1.0 + CELL_MARGIN)
    if not float(span.max()) / cell <= MAX_CELL_SPAN:
        return None
    nx, ny = int(span[0] // cell) + 1, int(span[1] // cell) + 1
    if nx * ny <= 2 * n + 64:
        dense, buckets, mask = True, nx * ny, 0
    else:
        buckets = 1 << max(6, math.ceil(math.log2(2 * n)))
        dense, mask = False, buckets - 1
    keys = _buffer(work, "keys", n, np.int64)
    _bucket_keys(x, lo[0], lo[1], 1.0 / cell, ny, dense, mask, keys)
    chunks = max(1, min(nb.get_num_threads(), n // 4096))
    hist = _buffer(work, "hist", chunks * buckets, np.int64).reshape(chunks, buckets)
    start = _buffer(work, "start", buckets + 1, np.int64)
    order = _buffer(work, "order", n, np.int64)
    _counting_sort(keys, hist, start, order)
    return CellGrid(lo, cell, nx, ny, dense, mask, order, start)


if nb is not None:

    @njit(cache=True, parallel=True)
    def _bounds(x):
        """Per-axis min and max (NumPy's strided ``min(axis=0)`` is many times slower)."""
        n = x.shape[0]
        lox, loy, hix, hiy = np.inf, np.inf, -np.inf, -np.inf
        for i in prange(n):
            lox = min(lox, x[i, 0])
            loy = min(loy, x[i, 1])
            hix = max(hix, x[i, 0])
            hiy = max(hiy, x[i, 1])
        return np.array([lox, loy]), np.array([hix, hiy])

    @njit(cache=True, parallel=True)
    def _gather(x, ids, order, xo, io):
        n = order.shape[0]
        for p in prange(n):
            q = order[p]
            xo[p, 0] = x[q, 0]
            xo[p, 1] = x[q, 1]
            io[p] = ids[q]

    @njit(cache=True, inline="always")
    def _hash(cx, cy, mask):
        return ((cx * np.int64(73856093)) ^ (cy * np.int64(19349663))) & mask

    @njit(cache=True, parallel=True)
    def _bucket_keys(x, lox, loy, inv, ny, dense, mask, keys):
        for i in prange(x.shape[0]):
            cx = np.int64((x[i, 0] - lox) * inv)
            cy = np.int64((x[i, 1] - loy) * inv)
            keys[i] = cx * ny + cy if dense else _hash(cx, cy, mask)

    @njit(cache=True, parallel=True)
    def _counting_sort(keys, hist, start, order):
        """Stable: within a bucket, agents keep increasing index.

        Parallel: each of a few contiguous chunks of agents counts its own
        histogram, one serial pass over the buckets turns the histograms into
        write offsets (chunk 0's agents first in every bucket), and the chunks
        scatter in parallel. The result is that of the serial counting sort.
        """
        n = keys.shape[0]
        chunks, buckets = hist.shape
        size = (n + chunks - 1) // chunks
        for c in prange(chunks):
            hist[c, :] = 0
            for i in range(c * size, min(n, (c + 1) * size)):
                hist[c, keys[i]] += 1
        running = 0
        for b in range(buckets):
            start[b] = running
            for c in range(chunks):
                h = hist[c, b]
                hist[c, b] = running
                running += h
        start[buckets] = running
        for c in prange(chunks):
            for i in range(c * size, min(n, (c + 1) * size)):
                k = keys[i]
                order[hist[c, k]] = i
                hist[c, k] += 1

    @njit(cache=True, inline="always")
    def _neighbour_buckets(px, py, lox, loy, inv, nx, ny, dense, mask, out):
        """The distinct buckets of the 3 × 3 cells around (px, py), into ``out``; their count."""
        cx = np.int64((px - lox) * inv)
        cy = np.int64((py - loy) * inv)
        k = 0
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                ax, ay = cx + dx, cy + dy
                if dense:
                    if ax < 0 or ay < 0 or ax >= nx or ay >= ny:
                        continue
                    out[k] = ax * ny + ay
                    k += 1
                else:
                    b = _hash(ax, ay, mask)
                    seen = False
                    for q in range(k):
                        if out[q] == b:
                            seen = True
                    if not seen:
                        out[k] = b
                        k += 1
        return k

    @njit(cache=True, parallel=True)
    def _edge_pass(x, order, start, lox, loy, inv, nx, ny, dense, mask, s2, off, out, fill):
        """Count each agent's neighbours j > i (``fill`` False), or write them into ``out``
        from row ``off[i]`` on, sorted by j (``fill`` True). Returns the counts."""
        n = x.shape[0]
        cnt = np.zeros(n, np.int64)
        chunks = (n + _CHUNK - 1) // _CHUNK
        for ch in prange(chunks):
            nbr = np.empty(9, np.int64)  # one scratch array a chunk, not an agent
            for i in range(ch * _CHUNK, min(n, (ch + 1) * _CHUNK)):
                nb_ = _neighbour_buckets(x[i, 0], x[i, 1], lox, loy, inv, nx, ny, dense, mask, nbr)
                k = off[i] if fill else 0
                for q in range(nb_):
                    b = nbr[q]
                    for p in range(start[b], start[b + 1]):
                        j = order[p]
                        if j > i:
                            dx = x[i, 0] - x[j, 0]
                            dy = x[i, 1] - x[j, 1]
                            if dx * dx + dy * dy <= s2:
                                if fill:
                                    out[k, 0] = i
                                    out[k, 1] = j
                                k += 1
                if not fill:
                    cnt[i] = k
                    continue
                # insertion sort of i's row by j (a handful of entries)
                for a in range(off[i] + 1, k):
                    v = out[a, 1]
                    b2 = a - 1
                    while b2 >= off[i] and out[b2, 1] > v:
                        out[b2 + 1, 1] = out[b2, 1]
                        b2 -= 1
                    out[b2 + 1, 1] = v
        return cnt

    @njit(cache=True)
    def _candidate_bound(start, nx, ny, dense):
        """Upper bound on the pairs within 3 × 3 blocks of cells (all candidate pairs)."""
        total = 0.0
        for b in range(start.shape[0] - 1):
            c = start[b + 1] - start[b]
            if c == 0:
                continue
            if dense:
                cx, cy = b // ny, b % ny
                tot = 0
                for dx in range(-1, 2):
                    for dy in range(-1, 2):
                        ax, ay = cx + dx, cy + dy
                        if 0 <= ax < nx and 0 <= ay < ny:
                            bb = ax * ny + ay
                            tot += start[bb + 1] - start[bb]
                total += c * (tot - 1) / 2.0
            else:  # a hashed bucket may merge cells: bound by 9 buckets as full as this one
                total += 9.0 * c * c / 2.0
        return total

    @njit(cache=True, parallel=True)
    def _edge_field(x, edges, r, u):
        """u_i = −Σ_j k(d)(x_i − x_j) over edges; serial scatter (no races), parallel lengths."""
        m = edges.shape[0]
        f = np.empty((m, 2))
        bad = np.full(1, -1, np.int64)  # an array: a scalar assigned in prange is not kept
        for k in prange(m):
            i, j = edges[k, 0], edges[k, 1]
            zx = x[i, 0] - x[j, 0]
            zy = x[i, 1] - x[j, 1]
            d = math.sqrt(zx * zx + zy * zy)
            if d > 0.0:
                g = (d - r) / d
                f[k, 0] = zx * g
                f[k, 1] = zy * g
            else:
                f[k, 0] = 0.0
                f[k, 1] = 0.0
                bad[0] = k
        for k in range(m):
            i, j = edges[k, 0], edges[k, 1]
            u[j, 0] += f[k, 0]
            u[j, 1] += f[k, 1]
            u[i, 0] -= f[k, 0]
            u[i, 1] -= f[k, 1]
        return bad[0]

    @njit(cache=True, parallel=True)
    def _fused(x, order, start, lox, loy, inv, nx, ny, dense, mask, s2, r, u, deg, energy, dmin):
        """Field (eq. 4.6), degree, half the pair energy and the closest neighbour per agent."""
        n = x.shape[0]
        bad = np.full(1, -1, np.int64)
        chunks = (n + _CHUNK - 1) // _CHUNK
        for ch in prange(chunks):
            nbr = np.empty(9, np.int64)  # one scratch array a chunk, not an agent
            for i in range(ch * _CHUNK, min(n, (ch + 1) * _CHUNK)):
                nb_ = _neighbour_buckets(x[i, 0], x[i, 1], lox, loy, inv, nx, ny, dense, mask, nbr)
                ux = 0.0
                uy = 0.0
                e = 0.0
                c = 0
                best = np.inf
                for q in range(nb_):
                    b = nbr[q]
                    for p in range(start[b], start[b + 1]):
                        j = order[p]
                        if j == i:
                            continue
                        dx = x[i, 0] - x[j, 0]
                        dy = x[i, 1] - x[j, 1]
                        d2 = dx * dx + dy * dy
                        if d2 < best:
                            best = d2
                        if d2 <= s2:
                            d = math.sqrt(d2)
                            if d > 0.0:
                                g = (d - r) / d
                                ux -= g * dx
                                uy -= g * dy
                            else:
                                bad[0] = i
                            e += 0.25 * (d - r) * (d - r)
                            c += 1
                u[i, 0] = ux
                u[i, 1] = uy
                deg[i] = c
                energy[i] = e
                dmin[i] = math.sqrt(best)
        return bad[0]

    @njit(cache=True, inline="always")
    def _stencil(xi, yi, lox, loy, inv, nx, ny):
        """The columns ``[a0, a1)`` and rows ``[y0, y1]`` of the 3 × 3 cells around a point."""
        cx = np.int64((xi - lox) * inv)
        cy = np.int64((yi - loy) * inv)
        return max(cx - 1, 0), min(cx + 2, nx), max(cy - 1, 0), min(cy + 1, ny - 1)

    @njit(cache=True, inline="always")
    def _flush(x, i, buf, k, r, acc):
        """Field terms of the buffered neighbours j of i (all within s, i itself included).

        ``acc``: u_x, u_y, zero distances, energy, closest d² (other than i) and
        the number of neighbours.
        """
        xi = x[i, 0]
        yi = x[i, 1]
        for q in range(k):
            j = buf[q]
            dx = xi - x[j, 0]
            dy = yi - x[j, 1]
            d2 = dx * dx + dy * dy
            d = math.sqrt(d2)
            g = (d - r) / (d if d > 0.0 else 1.0)
            acc[0] -= g * dx
            acc[1] -= g * dy
            acc[2] += 1.0 if d == 0.0 else 0.0
            acc[3] += 0.25 * (d - r) * (d - r)
            acc[4] = min(acc[4], d2 if j != i else np.inf)
            acc[5] += 1.0

    @njit(cache=True, parallel=True)
    def _fused_sorted(x, start, lox, loy, inv, nx, ny, s2, r, u, deg, energy, dmin):
        """:func:`_fused` for a dense grid with ``x`` already in cell order (``order`` = identity).

        The three cells (ax, cy−1 … cy+1) of a column are consecutive buckets, so
        their agents are one contiguous run of ``x``: three runs per agent. The
        neighbour test is branch-free (it would mispredict a third of the time):
        candidates within ``s`` are appended to a small buffer, and the square
        root and division are taken only for those.
        """
        n = x.shape[0]
        bad = np.full(1, -1, np.int64)
        chunks = (n + _CHUNK - 1) // _CHUNK
        for ch in prange(chunks):
            buf = np.empty(_BUF, np.int64)
            acc = np.empty(6)
            for i in range(ch * _CHUNK, min(n, (ch + 1) * _CHUNK)):
                xi = x[i, 0]
                yi = x[i, 1]
                a0, a1, y0, y1 = _stencil(xi, yi, lox, loy, inv, nx, ny)
                acc[:] = 0.0
                acc[4] = np.inf
                k = 0
                for ax in range(a0, a1):
                    for j in range(start[ax * ny + y0], start[ax * ny + y1 + 1]):
                        dx = xi - x[j, 0]
                        dy = yi - x[j, 1]
                        buf[k] = j
                        k += 1 if dx * dx + dy * dy <= s2 else 0
                        if k == _BUF:
                            _flush(x, i, buf, k, r, acc)
                            k = 0
                _flush(x, i, buf, k, r, acc)
                if acc[2] > 1.0:  # itself, and another agent at distance 0
                    bad[0] = i
                u[i, 0] = acc[0]
                u[i, 1] = acc[1]
                deg[i] = np.int64(acc[5]) - 1  # not itself (distance 0 <= s)
                energy[i] = acc[3] - 0.25 * r * r
                dmin[i] = math.sqrt(acc[4])
        return bad[0]

    @njit(cache=True, parallel=True, fastmath=_FASTMATH)
    def _euler_sorted(x, start, lox, loy, inv, nx, ny, s2, r, dt, out):
        """``out = x + dt·u(x)`` (eqs. 1.2, 4.6) for ``x`` in cell order: the runner's step
        between records.

        Unlike :func:`_fused_sorted` every candidate of the three runs is computed
        and masked (no branch, no buffer), which lets LLVM vectorise the runs; the
        flags allow reassociating the sums and a reciprocal, nothing that changes
        more than the last bits (the tests hold it to the reference at 1e-12).
        Coincident agents are not checked here (a count in the loop would stop
        the vectorisation): a pair at distance 0 adds no term.
        """
        n = x.shape[0]
        for i in prange(n):
            xi = x[i, 0]
            yi = x[i, 1]
            a0, a1, y0, y1 = _stencil(xi, yi, lox, loy, inv, nx, ny)
            ux = 0.0
            uy = 0.0
            for ax in range(a0, a1):
                for j in range(start[ax * ny + y0], start[ax * ny + y1 + 1]):
                    dx = xi - x[j, 0]
                    dy = yi - x[j, 1]
                    d2 = dx * dx + dy * dy
                    d = math.sqrt(d2)
                    g = (d - r) / max(d, 1e-300)  # itself: d = 0, dx = dy = 0, no term
                    g = g if d2 <= s2 else 0.0
                    ux -= g * dx
                    uy -= g * dy
            out[i, 0] = xi + dt * ux
            out[i, 1] = yi + dt * uy

else:  # pragma: no cover
    _bucket_keys = _counting_sort = _gather = None


def gather(x: np.ndarray, ids: np.ndarray, order: np.ndarray, out=None):
    """``x[order], ids[order]`` in parallel (the reordering into cells); ``out``: two arrays."""
    xo, io = (np.empty_like(x), np.empty_like(ids)) if out is None else out
    _gather(x, ids, order, xo, io)
    return xo, io


def _grid_args(g: CellGrid):
    return (g.order, g.start, g.lo[0], g.lo[1], 1.0 / g.cell, g.nx, g.ny, g.dense, g.mask)


def _coincident(i) -> CoincidentAgentsError:
    return CoincidentAgentsError(
        f"agent {i} is coincident with a neighbour: the direction between them is "
        "undefined (thesis eq. 4.12)",
        int(i),
        -1,
    )


def _dense_args(g: CellGrid, s: float, r: float):
    return (g.start, g.lo[0], g.lo[1], 1.0 / g.cell, g.nx, g.ny, s * s, float(r))


def _mem(m: float) -> str:
    return f"{16 * m / 2**30:.3g} GiB"


def _dense_error(s, n, m, max_edges, verb) -> DenseGraphError:
    return DenseGraphError(
        f"the s-disk graph at s={s!r} {verb} m={m} edges for n={n} agents (mean degree "
        f"{2 * m / n:.1f}): its edge list would need {_mem(m)}, more than max_edges="
        f"{max_edges} ({_mem(max_edges)}); use a smaller s or raise max_edges"
    )


def _same_cell_pairs(x: np.ndarray, s: float) -> int:
    """A lower bound on the edges: pairs sharing a cell of side ``s/√2`` are within ``s``."""
    side = s / math.sqrt(2.0) * (1.0 - 1e-9)
    cells = np.floor((x - x.min(axis=0)) / side).astype(np.int64)
    _, c = np.unique(cells, axis=0, return_counts=True)
    return int((c * (c - 1) // 2).sum())


def check_density(x: np.ndarray, s: float, grid: CellGrid, max_edges: int) -> None:
    """Refuse, before any O(m) work, a graph certain to exceed ``max_edges`` edges.

    When the candidate pairs (3 × 3 blocks of cells) could exceed ``max_edges``, the
    pairs sharing a cell of side ``s/√2`` (all within ``s``) give a lower bound; if
    even that exceeds it, :class:`DenseGraphError` says how many edges at least and
    the memory they would need.
    """
    if _candidate_bound(grid.start, grid.nx, grid.ny, grid.dense) <= max_edges:
        return
    low = _same_cell_pairs(x, s)
    if low > max_edges:
        raise _dense_error(s, x.shape[0], low, max_edges, "has at least")


def cell_edges(x: np.ndarray, s: float, *, max_edges: int = DEFAULT_MAX_EDGES) -> np.ndarray:
    """Edges of the s-disk graph of trusted positions by the compiled cell list.

    Same result as the k-d tree reference (pairs ``i < j`` with ``‖x_i − x_j‖ <= s``,
    sorted lexicographically). Time and memory O(n + m).

    Raises
    ------
    DenseGraphError
        If the graph has more than ``max_edges`` edges: the message gives the count
        and the memory the edge list would need (16 bytes an edge).
    """
    n = x.shape[0]
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    g = build_grid(x, s)
    if g is None:  # coordinates too spread for cells: the reference k-d tree
        from .graphs.proximity import _kdtree_edges

        return _kdtree_edges(x, s)
    check_density(x, s, g, max_edges)
    s2 = s * s
    args = _grid_args(g)
    cnt = _edge_pass(x, *args, s2, np.zeros(1, np.int64), np.zeros((0, 2), np.int64), False)
    m = int(cnt.sum())
    if m > max_edges:
        raise _dense_error(s, n, m, max_edges, "has")
    off = np.zeros(n + 1, np.int64)
    np.cumsum(cnt, out=off[1:])
    out = np.empty((m, 2), np.int64)
    _edge_pass(x, *args, s2, off, out, True)
    return out


def cell_field(x: np.ndarray, edges: np.ndarray, r: float) -> np.ndarray:
    """The aggregation field (thesis eq. 4.6) over trusted ``edges``, compiled.

    Raises
    ------
    CoincidentAgentsError
        If an edge has zero length, as the reference :func:`~distswarm.swarm_control`.
    """
    u = np.zeros_like(x)
    if edges.shape[0] == 0:
        return u
    bad = _edge_field(x, edges, float(r), u)
    if bad >= 0:
        i, j = (int(v) for v in edges[bad])
        raise CoincidentAgentsError(
            f"agents {i} and {j} are coincident (distance 0.0): the direction between them "
            "is undefined (thesis eq. 4.12)",
            i,
            j,
        )
    return u


def euler_step(x: np.ndarray, s: float, r: float, dt: float, grid: CellGrid, out=None):
    """``x + dt·u(x)`` (eqs. 1.2, 4.6) for ``x`` already in the cell order of ``grid``.

    The large-swarm runner's step between records: :func:`fused_field` without
    the statistics, the Euler update fused in, vectorised. It does not check for
    coincident agents (a pair at distance 0 adds no term): :func:`fused_field`,
    which the runner calls at every record, does. Equal to ``x + dt·u`` of the
    reference to rounding (reassociated sums). ``out``: where to write (not ``x``).
    """
    out = np.empty_like(x) if out is None else out
    if not grid.dense:
        u = fused_field(x, s, r, grid)[0]
        np.add(x, dt * u, out=out)
        return out
    _euler_sorted(x, *_dense_args(grid, s, r), float(dt), out)
    return out


def fused_field(
    x: np.ndarray, s: float, r: float, grid: CellGrid | None = None, *, in_cell_order=False
):
    """Field (eq. 4.6) and per-agent statistics straight from the cell grid, no edge list.

    Returns ``(u, degree, energy, nearest)``: the field (n, 2), each agent's number of
    neighbours within ``s``, its share of the current-edge potential (eq. 4.8; the
    shares sum to it) and the distance to its nearest agent: exact when that is
    within ``s``; otherwise ``inf`` (``in_cell_order``) or the nearest among its
    3 × 3 cells, both farther than ``s``. ``in_cell_order``: ``x`` is
    already sorted by ``grid`` (``grid.order`` is the identity), the runner's fast path.
    """
    n = x.shape[0]
    g = build_grid(x, s) if grid is None else grid
    if g is None:
        raise ParameterError(
            f"positions span more than {MAX_CELL_SPAN:g} cells of s={s!r}: too spread for "
            "the cell list"
        )
    u = np.empty_like(x)
    deg = np.empty(n, np.int64)
    energy = np.empty(n)
    dmin = np.empty(n)
    if in_cell_order and g.dense:
        bad = _fused_sorted(x, *_dense_args(g, s, r), u, deg, energy, dmin)
    else:
        bad = _fused(x, *_grid_args(g), s * s, float(r), u, deg, energy, dmin)
    if bad >= 0:
        raise _coincident(bad)
    return u, deg, energy, dmin
