"""The cell grid: bounds, a counting sort of the agents by cell (dense or hashed), the
s-disk edges from it, the density check."""

from __future__ import annotations

import math

import numpy as np

from ._core import (
    _CHUNK,
    CELL_MARGIN,
    DEFAULT_MAX_EDGES,
    MAX_CELL_SPAN,
    DenseGraphError,
    GridSpanError,
    _agents,
    _kernel,
    nb,
    njit,
    prange,
)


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


def _geometry(lo, hi, s: float, n: int):
    """Cell side, ``nx``, ``ny``, dense or hashed, bucket count and hash mask of a box.

    ``None`` when the box spans more than :data:`MAX_CELL_SPAN` cells on an axis.
    """
    span = hi - lo
    cell = s * (1.0 + CELL_MARGIN)
    if not float(span.max()) / cell <= MAX_CELL_SPAN:
        return None
    # the keys' own arithmetic ((x − lo)·(1/cell), monotone in x), so the last cell holds hi
    inv = 1.0 / cell
    nx, ny = int(span[0] * inv) + 1, int(span[1] * inv) + 1
    if nx * ny <= 2 * n + 64:
        return cell, nx, ny, True, nx * ny, 0
    buckets = 1 << max(6, math.ceil(math.log2(2 * n)))
    return cell, nx, ny, False, buckets, buckets - 1


def _sort_keys(xs, ys, lo, geo, work: dict | None):
    """Bucket keys and per-chunk histograms turned into write offsets; ``(keys, hist, start)``.

    The first two passes of the parallel counting sort (see :func:`_key_hist`); the
    caller scatters with the offsets left in ``hist``.
    """
    n = xs.shape[0]
    cell, _, ny, dense, buckets, mask = geo
    # 32-bit keys and counts where they fit: half the memory traffic of the two passes
    kt = np.int32 if max(n, buckets) < 2**31 - 1 else np.int64
    keys = _buffer(work, f"keys{kt.__name__}", n, kt)
    # chunks for the parallel passes; one when they run serially (no split work for nothing)
    par = n >= 8192 and _key_hist.runs_parallel(n)
    chunks = max(1, min(nb.get_num_threads(), n // 4096)) if par else 1
    hist = _buffer(work, f"hist{kt.__name__}", chunks * buckets, kt).reshape(chunks, buckets)
    start = _buffer(work, "start", buckets + 1, np.int64)
    _key_hist(xs, ys, lo[0], lo[1], 1.0 / cell, ny, dense, mask, keys, hist)
    _offsets(hist, start)
    return keys, hist, start


def build_grid(x: np.ndarray, s: float, work: dict | None = None) -> CellGrid | None:
    """The cell grid of trusted positions ``x`` (n, 2) for radius ``s``.

    Returns ``None`` when the box spans more than :data:`MAX_CELL_SPAN` cells on an
    axis (the caller then uses the k-d tree). ``work``: a dict of scratch arrays
    reused from call to call (a loop that builds a grid every step; fresh
    arrays of 10⁶ agents cost page faults each time); the grid's arrays are then
    views into it, valid until the next call with the same ``work``.
    """
    n = x.shape[0]
    lo, hi, _ = _bounds(x[:, 0], x[:, 1])
    geo = _geometry(lo, hi, s, n)
    if geo is None:
        return None
    keys, hist, start = _sort_keys(x[:, 0], x[:, 1], lo, geo, work)
    order = _buffer(work, "order", n, np.int64)
    _scatter_order(keys, hist, order)
    cell, nx, ny, dense, _, mask = geo
    return CellGrid(lo, cell, nx, ny, dense, mask, order, start)


if nb is not None:

    @_kernel(_agents)
    def _bounds(xs, ys):
        """Per-axis min and max of the finite points, and how many are not finite.

        (NumPy's strided ``min(axis=0)`` is many times slower.)
        """
        n = xs.shape[0]
        lox, loy, hix, hiy = np.inf, np.inf, -np.inf, -np.inf
        bad = 0
        for i in prange(n):
            a = xs[i]
            b = ys[i]
            if math.isfinite(a) and math.isfinite(b):
                lox = min(lox, a)
                loy = min(loy, b)
                hix = max(hix, a)
                hiy = max(hiy, b)
            else:
                bad += 1
        return np.array([lox, loy]), np.array([hix, hiy]), bad

    @njit(cache=True, inline="always")
    def _hash(cx, cy, mask):
        return ((cx * np.int64(73856093)) ^ (cy * np.int64(19349663))) & mask

    @_kernel(_agents)
    def _key_hist(xs, ys, lox, loy, inv, ny, dense, mask, keys, hist):
        """Each agent's bucket, and each chunk's histogram of them (rows of ``hist``).

        The parallel counting sort: a few contiguous chunks of agents each count
        their own histogram; :func:`_offsets` turns the histograms into write
        offsets (chunk 0's agents first in every bucket) and the chunks scatter
        in parallel. The result is the serial, stable counting sort's: within a
        bucket, agents keep increasing index.
        """
        n = keys.shape[0]
        chunks = hist.shape[0]
        size = (n + chunks - 1) // chunks
        for c in prange(chunks):
            hist[c, :] = 0
            for i in range(c * size, min(n, (c + 1) * size)):
                cx = np.int64((xs[i] - lox) * inv)
                cy = np.int64((ys[i] - loy) * inv)
                k = cx * ny + cy if dense else _hash(cx, cy, mask)
                keys[i] = k
                hist[c, k] += 1

    @_kernel(lambda hist, start: start.shape[0] - 1)
    def _offsets(hist, start):
        """Histograms to write offsets (in place) and bucket starts ``start``.

        An exclusive scan over (bucket, chunk) in that order, in parallel: each of a
        few ranges of buckets sums its counts, a serial scan over the ranges gives
        each its offset, and the ranges are scanned in parallel from it.
        """
        chunks, buckets = hist.shape
        parts = max(1, min(64, buckets // 4096))
        size = (buckets + parts - 1) // parts
        base = np.zeros(parts + 1, np.int64)
        for p in prange(parts):
            t = 0
            for b in range(p * size, min(buckets, (p + 1) * size)):
                for c in range(chunks):
                    t += hist[c, b]
            base[p + 1] = t
        for p in range(parts):
            base[p + 1] += base[p]
        for p in prange(parts):
            running = base[p]
            for b in range(p * size, min(buckets, (p + 1) * size)):
                start[b] = running
                for c in range(chunks):
                    h = hist[c, b]
                    hist[c, b] = running
                    running += h
        start[buckets] = base[parts]

    @_kernel(_agents)
    def _scatter_order(keys, hist, order):
        """``order``: the agents by bucket, from the offsets :func:`_offsets` left."""
        n = keys.shape[0]
        chunks = hist.shape[0]
        size = (n + chunks - 1) // chunks
        for c in prange(chunks):
            for i in range(c * size, min(n, (c + 1) * size)):
                k = keys[i]
                order[hist[c, k]] = i
                hist[c, k] += 1

    @_kernel(_agents)
    def _scatter_state(keys, hist, xs, ys, ids, px, py, pids):
        """The state itself moved into bucket order (no ``order`` array, no gather)."""
        n = keys.shape[0]
        chunks = hist.shape[0]
        size = (n + chunks - 1) // chunks
        for c in prange(chunks):
            for i in range(c * size, min(n, (c + 1) * size)):
                k = keys[i]
                p = hist[c, k]
                hist[c, k] = p + 1
                px[p] = xs[i]
                py[p] = ys[i]
                pids[p] = ids[i]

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

    @_kernel(_agents)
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

else:  # pragma: no cover - without Numba: the names exist, the reference path runs
    _bounds = _hash = _key_hist = _offsets = _scatter_order = _scatter_state = None
    _neighbour_buckets = _edge_pass = _candidate_bound = None


def _grid_args(g: CellGrid):
    return (g.order, g.start, g.lo[0], g.lo[1], 1.0 / g.cell, g.nx, g.ny, g.dense, g.mask)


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
    GridSpanError
        If the coordinates are too spread for cells (:func:`distswarm.graphs.proximity_edges`
        then uses its k-d tree).
    """
    n = x.shape[0]
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    g = build_grid(x, s)
    if g is None:  # the caller (distswarm.graphs) falls back to its k-d tree
        raise GridSpanError(_spread_message(s))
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


def _spread_message(s: float) -> str:
    return f"the agents span more than {MAX_CELL_SPAN:g} cells of s={s!r}: too spread for cells"
