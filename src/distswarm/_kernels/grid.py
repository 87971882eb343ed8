"""The cell grid: bounds, a counting sort of the agents by cell (dense or hashed), the
s-disk edges from it, the density check."""

from __future__ import annotations

import math

import numpy as np

from ._compiled import (
    _bounds,
    _candidate_bound,
    _edge_pass,
    _key_hist,
    _offsets,
    _pair_pass,
    _scatter_order,
)
from ._core import (
    CELL_MARGIN,
    DEFAULT_MAX_EDGES,
    MAX_CELL_SPAN,
    PAIRS_MAX,
    DenseGraphError,
    GridSpanError,
    nb,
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
    sorted lexicographically). Time and memory O(n + m); up to :data:`PAIRS_MAX` agents
    all pairs are tested instead (no grid).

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
    if n <= PAIRS_MAX:  # all pairs: no grid (its span limit does not apply)
        return _listed(lambda *a: _pair_pass(x, s * s, *a), s, n, max_edges)
    g = build_grid(x, s)
    if g is None:  # the caller (distswarm.graphs) falls back to its k-d tree
        raise GridSpanError(_spread_message(s))
    check_density(x, s, g, max_edges)
    args = _grid_args(g)
    return _listed(lambda *a: _edge_pass(x, *args, s * s, *a), s, n, max_edges)


def _listed(edge_pass, s: float, n: int, max_edges: int) -> np.ndarray:
    """The edge list from a kernel ``edge_pass(off, out, fill)`` run twice: counting each
    agent's neighbours j > i, then (after refusing more than ``max_edges``) writing them
    from row ``off[i]`` on."""
    cnt = edge_pass(np.zeros(1, np.int64), np.zeros((0, 2), np.int64), False)
    m = int(cnt.sum())
    if m > max_edges:
        raise _dense_error(s, n, m, max_edges, "has")
    off = np.zeros(n + 1, np.int64)
    np.cumsum(cnt, out=off[1:])
    out = np.empty((m, 2), np.int64)
    edge_pass(off, out, True)
    return out


def _spread_message(s: float) -> str:
    return f"the agents span more than {MAX_CELL_SPAN:g} cells of s={s!r}: too spread for cells"
