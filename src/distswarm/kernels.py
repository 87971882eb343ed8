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
  the grid (no edge list), with per-agent degree, energy and closest neighbour.
* :class:`CellSwarm` is the large-swarm runner's state
  (:func:`distswarm.sim.large.simulate_large`): coordinates kept in cell order,
  re-sorted and advanced by an Euler step ``x + dt·u`` (eq. 1.2) in two passes
  and one vectorised kernel (AVX2 here) per step.

The NumPy/SciPy implementations in :mod:`distswarm.graphs.proximity` and
:mod:`distswarm.potentials` are the reference: the tests hold these kernels equal
to them. :func:`use_backend` switches every caller between the two.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import os
import types

import numpy as np

from ._validate import check_int
from .errors import CoincidentAgentsError, ParameterError

# Numba's OpenMP layer (libgomp) reads this once, when the library loads: at the first
# parallel region of the process, or the first numba.get/set_num_threads. Its default lets
# a waiting thread spin; with another process on a core, a kernel's threads then wait for
# each other for a scheduler slice at every barrier (measured in benchmarks/README.md:
# parallel calls 10-100x slower, sweeps slower than serial). Passive waiting costs nothing
# measurable at 10^6 agents. A value the user set is kept (and GOMP_SPINCOUNT, if set, still
# rules how long a thread spins). It is set for the whole process and its children, and
# too late if the process ran Numba's threads before importing this module (then set
# OMP_WAIT_POLICY=PASSIVE in the environment).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

try:  # Numba is a dependency; the reference path still works without it
    import numba as nb
    from numba import njit, prange
except ImportError:  # pragma: no cover - exercised only where numba is missing
    nb = None

__all__ = [
    "BACKENDS",
    "CELL_MARGIN",
    "MAX_CELL_SPAN",
    "PARALLEL_MIN",
    "CellGrid",
    "CellSwarm",
    "DenseGraphError",
    "GridSpanError",
    "backend",
    "build_grid",
    "cell_edges",
    "cell_field",
    "check_density",
    "custom_field",
    "fused_field",
    "kernel_threads",
    "limit_blas",
    "use_backend",
    "use_parallel",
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
_MAX_FLOAT = float(np.finfo(np.float64).max)
_BLOCK = 2  # cells up a column that the Euler kernel takes at once
_CAP = 1024  # candidates it buffers for a block (a more crowded one reads them in place)

#: the work size (agents, edges or buckets) from which each kernel runs its parallel
#: build; below it, its serial build. Read off ``benchmarks/threads_bench.py`` on 2 cores
#: (table in benchmarks/README.md): the size from which the parallel build is faster on a
#: quiet machine (``_bounds`` a little above: 1.06× at 300,000). With passive waiting
#: (below) a parallel region costs 60-190 µs to wake its threads, which small swarms never
#: win back; with one core busy, the parallel build is then 0.8-1.3× the serial one above
#: these sizes, never the collapse of spinning threads.
PARALLEL_MIN = {
    "_advance": 300_000,
    "_bounds": 500_000,
    "_cells": 3_000,
    "_edge_field": 200_000,  # edges
    "_edge_pass": 3_000,
    "_fused": 1_000,
    "_key_hist": 300_000,
    "_offsets": 100_000,  # buckets
    "_scatter_order": 500_000,
    "_scatter_state": 200_000,
}
PARALLEL_MODES = ("auto", "serial", "parallel")

# The switches are context variables, not module globals: a ``with`` block changes
# them for its own thread (and the tasks of its context) only, and restores them
# however it exits. A new thread starts from the defaults.
_DEFAULT_BACKEND = os.environ.get("DISTSWARM_BACKEND", "numba" if nb is not None else "reference")
_BACKEND = contextvars.ContextVar("distswarm_backend", default=_DEFAULT_BACKEND)
_PARALLEL = contextvars.ContextVar("distswarm_parallel", default="auto")


class GridSpanError(ParameterError):
    """The coordinates span more than :data:`MAX_CELL_SPAN` cells: no cell list for them."""


class DenseGraphError(ParameterError):
    """The s-disk graph has too many edges for the memory allowed (``max_edges``)."""


def backend() -> str:
    """The neighbour backend in use: ``"numba"`` (default) or ``"reference"`` (NumPy/SciPy)."""
    return _BACKEND.get()


@contextlib.contextmanager
def use_backend(name: str):
    """Use backend ``name`` inside a ``with`` block (``DISTSWARM_BACKEND`` sets the default).

    A context variable: the block's thread (and asyncio tasks started in it) see
    the change; other threads keep theirs.
    """
    if name not in BACKENDS:
        raise ParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {name!r}")
    if name == "numba" and nb is None:  # pragma: no cover
        raise ParameterError("backend 'numba' needs the numba package")
    token = _BACKEND.set(name)
    try:
        yield
    finally:
        _BACKEND.reset(token)


def _compiled() -> bool:
    return nb is not None and _BACKEND.get() == "numba"


@contextlib.contextmanager
def use_parallel(mode: str):
    """Which build of each kernel runs inside a ``with`` block.

    ``"auto"`` (default): the parallel build from :data:`PARALLEL_MIN` on, and only
    when Numba has more than one thread (``numba.set_num_threads``, per calling
    thread; :func:`_cells` by size alone, see :class:`_Kernel`); ``"serial"`` or
    ``"parallel"``: that build at every size (tests and benchmarks). Both builds
    give the same bits (every parallel loop writes disjoint outputs, and its only
    reductions, min, max and integer counts, are exact), except :func:`_cells`,
    whose fastmath lets LLVM reassociate its sums differently in each build: they
    differ in the last bits. (Of several coincident pairs, the error may name
    another one.)
    """
    if mode not in PARALLEL_MODES:
        raise ParameterError(f"mode must be one of {', '.join(PARALLEL_MODES)}, got {mode!r}")
    token = _PARALLEL.set(mode)
    try:
        yield
    finally:
        _PARALLEL.reset(token)


class _Kernel:
    """One Python kernel compiled twice, serial and parallel, called by work size.

    ``size(*args)`` is the work size compared with ``PARALLEL_MIN[name]``. Each build
    compiles on its first call (a small swarm never compiles the parallel one) and
    is cached on disk under its own name. ``by_size`` (a kernel whose builds differ
    in the last bits, :func:`_cells`): choose by size alone, not by the thread
    count too, so that a run's bits do not depend on ``NUMBA_NUM_THREADS`` (the
    parallel build gives the same bits on any number of threads).
    """

    def __init__(self, fn, size, *, by_size=False, **opts):
        self.name = fn.__name__
        self.py = fn  #: the Python function, for builds with other globals (custom_field)
        self.size = size
        self.by_size = by_size
        twin = types.FunctionType(
            fn.__code__, fn.__globals__, fn.__name__ + "_serial", fn.__defaults__, fn.__closure__
        )
        twin.__qualname__ = fn.__qualname__ + "_serial"  # its own cache file
        self.serial = njit(cache=True, **opts)(twin)
        self.parallel = njit(cache=True, parallel=True, **opts)(fn)
        self.__doc__ = fn.__doc__

    def runs_parallel(self, size: int) -> bool:
        """Whether a call of work size ``size`` runs the parallel build."""
        mode = _PARALLEL.get()
        if mode != "auto":
            return mode == "parallel"
        if size < PARALLEL_MIN[self.name]:
            return False
        return self.by_size or nb.get_num_threads() > 1

    def build(self, *args):
        """The build a call with ``args`` runs."""
        return self.parallel if self.runs_parallel(self.size(*args)) else self.serial

    def __call__(self, *args):
        return self.build(*args)(*args)


@contextlib.contextmanager
def kernel_threads(n: int | None):
    """At most ``n`` threads for the compiled kernels called from this thread, in a block.

    ``None`` changes nothing. Numba's setting is per calling thread
    (``numba.set_num_threads``): the block runs with ``min(n, threads now)``, so it
    never raises a limit set before, and the old value is restored after it. A
    sweep task runs inside ``kernel_threads(threads_per_worker)`` (see
    :func:`limit_blas` for BLAS), so worker processes sharing the cores do not
    also share each kernel's threads.
    """
    if n is None or nb is None:
        yield
        return
    n = check_int("threads", n, minimum=1)
    old = nb.get_num_threads()
    nb.set_num_threads(min(n, old))
    try:
        yield
    finally:
        nb.set_num_threads(old)


def limit_blas(n: int) -> None:
    """Limit BLAS to ``n`` threads for the rest of this process (threadpoolctl).

    BLAS thread pools are process-wide, so the limit is not restored: a context
    per task would race with other tasks of the same process (a ``dask worker``
    with several threads). For a worker process, which only runs tasks.
    """
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=check_int("threads", n, minimum=1), user_api="blas")


def _every_kernel_call(x: np.ndarray, s: float, r: float) -> list:
    """Every compiled kernel called once or more on ``x``, as ``(kernel, copied args)``.

    Runs the pipelines that use them: :func:`cell_edges` and :func:`cell_field`
    (what ``simulate`` calls), :func:`fused_field` on two clusters far apart (the
    hashed grid), and a :class:`CellSwarm` step, record field and advance (what
    ``simulate_large`` calls). For the build tests and ``benchmarks/threads_bench.py``.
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
    finally:
        _Kernel.__call__ = call
    return calls


def _kernel(size, **opts):
    """Decorator: a :class:`_Kernel` with work size ``size(*args)`` and Numba options."""
    return lambda fn: _Kernel(fn, size, **opts)


def _agents(x, *_):
    return x.shape[0]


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

    @njit(cache=True, inline="always")  # inlined in Numba IR: the caller's flags apply
    def distance_gain(d, p):
        """The aggregation law's radial gain ``k(d) = φ'(d)/d = (d − r)/d``, ``p = (r,)``
        (thesis eqs. 4.5-4.6): the one place the kernels write it."""
        return (d - p[0]) / d

    @njit(cache=True, inline="always")
    def distance_energy(d, p):
        """The aggregation pair potential ``φ(d) = ½(d − r)²`` (eq. 4.5), ``p = (r,)``."""
        e = d - p[0]
        return 0.5 * e * e

    _GAIN = distance_gain  # what _edge_field calls; custom_field builds it with another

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

    @_kernel(lambda x, edges, *_: edges.shape[0])
    def _edge_field(x, edges, p, u):
        """u_i = −Σ_j k(d)(x_i − x_j) over edges, ``k = _GAIN(d, p)``; serial scatter (no
        races), parallel lengths."""
        m = edges.shape[0]
        f = np.empty((m, 2))
        bad = np.full(1, -1, np.int64)  # an array: a scalar assigned in prange is not kept
        for k in prange(m):
            i, j = edges[k, 0], edges[k, 1]
            zx = x[i, 0] - x[j, 0]
            zy = x[i, 1] - x[j, 1]
            d = math.sqrt(zx * zx + zy * zy)
            if d > 0.0:
                g = _GAIN(d, p)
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

    @_kernel(_agents)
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
                                g = distance_gain(d, (r,))
                                ux -= g * dx
                                uy -= g * dy
                            else:
                                bad[0] = i
                            e += 0.5 * distance_energy(d, (r,))
                            c += 1
                u[i, 0] = ux
                u[i, 1] = uy
                deg[i] = c
                energy[i] = e
                dmin[i] = math.sqrt(best)
        return bad[0]

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _terms(dx, dy, s2, r):
        """For a candidate at offset (dx, dy): ``(g, d, d², near)``, g = (d − r)/d (eq. 4.6)
        when within ``s`` (``near``), else 0.

        Branch-free so that LLVM vectorises the loops calling it; at ``d = 0`` (an
        agent and itself) the offset is 0 and the term vanishes.
        """
        d2 = dx * dx + dy * dy
        d = math.sqrt(d2)
        near = d2 <= s2
        g = distance_gain(max(d, 1e-300), (r,))
        return (g if near else 0.0), d, d2, near

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_field(xi, yi, cx, cy, j0, j1, s2, r):
        """``u`` (eq. 4.6) at (xi, yi) from the candidates ``j0 <= j < j1`` of ``cx, cy``: one
        vectorised loop (no branch, no reduction LLVM cannot vectorise)."""
        ux = 0.0
        uy = 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g = _terms(dx, dy, s2, r)[0]
            ux -= g * dx
            uy -= g * dy
        return ux, uy

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_stats(xi, yi, cx, cy, j0, j1, s2, r):
        """:func:`_agent_field` with the neighbours within ``s``, Σ (d − r)²/4 over them and
        the candidates at distance 0 (the agent itself included), then the closest d² of
        another one within ``s`` (a second, scalar loop: a min would stop the vector one)."""
        ux, uy, c, e, z = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g, d, d2, near = _terms(dx, dy, s2, r)
            ux -= g * dx
            uy -= g * dy
            c += 1.0 if near else 0.0
            e += 0.5 * distance_energy(d, (r,)) if near else 0.0
            z += 1.0 if d2 == 0.0 else 0.0
        best = np.inf
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            d2 = dx * dx + dy * dy
            if d2 <= s2 and d2 > 0.0 and d2 < best:
                best = d2
        return ux, uy, c, e, z, best

    @_kernel(_agents, by_size=True, fastmath=_FASTMATH)
    def _cells(px, py, start, nx, ny, s2, r, dt, stats, ox, oy, deg, energy, dmin, zeros, cb):
        """The aggregation field (eq. 4.6) of positions ``px, py`` in the cell order of a
        dense grid, straight from the grid.

        ``stats`` False, the Euler step (eq. 1.2): ``ox, oy`` receive ``p + dt·u`` and
        ``cb`` (nx, 5) each column's bounds of it and its non-finite count; coincident
        agents add no term and are not reported. ``stats`` True: ``ox, oy`` receive
        ``u``; ``deg`` the neighbours within ``s`` (itself included), ``energy``
        Σ_j (d − r)²/4 over them (itself included: r²/4), ``dmin`` the distance to the
        nearest other one within ``s`` (``inf`` if none) and ``zeros`` the number at
        distance 0 (1: itself only).

        Work goes by blocks of :data:`_BLOCK` cells up a column (one thread a column):
        the block's candidates (3 columns × its rows ± 1, three contiguous runs of
        ``p``) are copied once into a small buffer and each of its agents runs one
        vectorised loop over the buffer (AVX2 here; the runs alone are too short for
        the vector body); a block with more than :data:`_CAP` candidates reads the
        runs in place. Sums may be reassociated and divisions done by a reciprocal,
        nothing that moves more than the last bits.
        """
        nblk = (ny + _BLOCK - 1) // _BLOCK
        for cx in prange(nx):
            bx = np.empty(_CAP)
            by = np.empty(_CAP)
            a0, a1 = max(cx - 1, 0), min(cx + 2, nx)
            lox, loy, hix, hiy, bad = np.inf, np.inf, -np.inf, -np.inf, 0.0
            for blk in range(nblk):
                cy0 = blk * _BLOCK
                cy1 = min(cy0 + _BLOCK, ny)  # the block: rows [cy0, cy1) of column cx
                i0, i1 = start[cx * ny + cy0], start[cx * ny + cy1]
                if i0 == i1:
                    continue
                y0, y1 = max(cy0 - 1, 0), min(cy1, ny - 1)  # candidate rows, inclusive
                k = 0
                for ax in range(a0, a1):
                    k += start[ax * ny + y1 + 1] - start[ax * ny + y0]
                buffered = k <= _CAP
                if buffered:
                    k = 0
                    for ax in range(a0, a1):
                        j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                        bx[k : k + j1 - j0] = px[j0:j1]
                        by[k : k + j1 - j0] = py[j0:j1]
                        k += j1 - j0
                for i in range(i0, i1):
                    xi, yi = px[i], py[i]
                    if stats:
                        if buffered:
                            ux, uy, c, e, z, best = _agent_stats(xi, yi, bx, by, 0, k, s2, r)
                        else:  # a crowded block: the three runs in place
                            ux, uy, c, e, z, best = 0.0, 0.0, 0.0, 0.0, 0.0, np.inf
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t = _agent_stats(xi, yi, px, py, j0, j1, s2, r)
                                ux, uy, c, e, z = ux + t[0], uy + t[1], c + t[2], e + t[3], z + t[4]
                                best = min(best, t[5])
                        ox[i], oy[i] = ux, uy
                        deg[i], energy[i], zeros[i], dmin[i] = c, e, z, math.sqrt(best)
                        continue
                    if buffered:
                        ux, uy = _agent_field(xi, yi, bx, by, 0, k, s2, r)
                    else:
                        ux, uy = 0.0, 0.0
                        for ax in range(a0, a1):
                            j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                            t = _agent_field(xi, yi, px, py, j0, j1, s2, r)
                            ux, uy = ux + t[0], uy + t[1]
                    vx, vy = xi + dt * ux, yi + dt * uy
                    ox[i] = vx
                    oy[i] = vy
                    # (not math.isfinite: under reassociation it folds to True)
                    if abs(vx) <= _MAX_FLOAT and abs(vy) <= _MAX_FLOAT:
                        lox, hix = min(lox, vx), max(hix, vx)
                        loy, hiy = min(loy, vy), max(hiy, vy)
                    else:
                        bad += 1.0
            cb[cx, 0], cb[cx, 1], cb[cx, 2], cb[cx, 3], cb[cx, 4] = lox, loy, hix, hiy, bad

    @_kernel(_agents)
    def _advance(px, py, u, dt, ox, oy):
        """``o = p + dt·u`` for a given field (the runner's record steps)."""
        for i in prange(px.shape[0]):
            ox[i] = px[i] + dt * u[i, 0]
            oy[i] = py[i] + dt * u[i, 1]

else:  # pragma: no cover
    _key_hist = _offsets = _scatter_state = _scatter_order = None


def _grid_args(g: CellGrid):
    return (g.order, g.start, g.lo[0], g.lo[1], 1.0 / g.cell, g.nx, g.ny, g.dense, g.mask)


def _coincident(i) -> CoincidentAgentsError:
    return CoincidentAgentsError(
        f"agent {i} is coincident with a neighbour: the direction between them is "
        "undefined (thesis eq. 4.12)",
        int(i),
        -1,
    )


def _cell_field(px, py, g: CellGrid, s: float, r: float, work: dict | None = None):
    """:func:`fused_field` for positions in the cell order of a dense grid ``g``.

    ``work``: scratch arrays reused from call to call (the results are views into them).
    """
    n = px.shape[0]
    u = _buffer(work, "u", 2 * n, np.float64).reshape(2, n)
    deg, energy, dmin, zeros = (_buffer(work, k, n, np.float64) for k in ("deg", "e", "d", "z"))
    cb = np.empty((g.nx, 5))
    _cells(
        px, py, g.start, g.nx, g.ny, s * s, r, 0.0, True, u[0], u[1], deg, energy, dmin, zeros, cb
    )
    if zeros.max() > 1.0:  # itself, and another agent at distance 0
        raise _coincident(int(np.argmax(zeros > 1.0)))
    energy -= 0.25 * r * r  # its own term
    return u.T, deg.astype(np.int64) - 1, energy, dmin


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


def cell_field(x: np.ndarray, edges: np.ndarray, r: float, *, gain=None) -> np.ndarray:
    """The pair field ``u_i = −Σ_j k(d_ij)(x_i − x_j)`` (thesis eq. 4.6) over trusted
    ``edges``, compiled.

    ``gain``: None for the aggregation law ``k(d) = (d − r)/d``; or ``(kernel, p)`` with
    ``kernel`` from :func:`custom_field` and ``p`` its tuple of parameters (``r`` unused).

    Raises
    ------
    CoincidentAgentsError
        If an edge has zero length, as the reference :func:`~distswarm.swarm_control`.
    """
    u = np.zeros_like(x)
    if edges.shape[0] == 0:
        return u
    if gain is None:
        bad = _edge_field(x, edges, (float(r),), u)
    else:
        kernel, p = gain
        bad = kernel(x, edges, p, u)
    if bad >= 0:
        i, j = (int(v) for v in edges[bad])
        raise CoincidentAgentsError(
            f"agents {i} and {j} are coincident (distance 0.0): the direction between them "
            "is undefined (thesis eq. 4.12)",
            i,
            j,
        )
    return u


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
    """

    def __init__(self, x: np.ndarray, s: float, r: float, ids: np.ndarray | None = None):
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
        _scatter_state(keys, hist, self.px, self.py, self.ids, qx, qy, qids)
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
        _cells(self.px, self.py, g.start, g.nx, g.ny, self.s**2, self.r, float(dt), False,
               qx, qy, none, none, none, none, cb)  # fmt: skip
        self._moved(qx, qy)
        self.lo, self.hi = cb[:, :2].min(axis=0), cb[:, 2:4].max(axis=0)
        self.finite = not cb[:, 4].any()

    def _moved(self, qx, qy) -> None:
        self._spare = (self.px, self.py, self._spare[2])
        self.px, self.py = qx, qy
        self.sorted = False


def custom_field(gain):
    """The :func:`cell_field` kernel with radial gain ``gain(d, p) -> k(d)`` (a Numba
    ``njit`` function of the distance and a tuple of floats) in place of
    :func:`distance_gain`: the same loop, built with another global, serial, compiled on
    its first call (not cached on disk). Raises what Numba raises if ``gain`` does not
    compile, on that first call.
    """
    fn = _edge_field.py
    twin = types.FunctionType(
        fn.__code__, {**fn.__globals__, "_GAIN": gain}, fn.__name__ + "_custom", fn.__defaults__
    )
    return njit(twin)


def _spread_message(s: float) -> str:
    return f"the agents span more than {MAX_CELL_SPAN:g} cells of s={s!r}: too spread for cells"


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
        raise ParameterError(_spread_message(s))
    if in_cell_order and g.dense:
        return _cell_field(np.ascontiguousarray(x[:, 0]), np.ascontiguousarray(x[:, 1]), g, s, r)
    u = np.empty_like(x)
    deg = np.empty(n, np.int64)
    energy = np.empty(n)
    dmin = np.empty(n)
    bad = _fused(x, *_grid_args(g), s * s, float(r), u, deg, energy, dmin)
    if bad >= 0:
        raise _coincident(bad)
    return u, deg, energy, dmin
