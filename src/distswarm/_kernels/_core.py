"""The switches (backend, parallel builds, threads), the kernel wrapper and the constants
of the compiled kernels."""

from __future__ import annotations

import contextlib
import contextvars
import os
import types

from .._validate import check_int
from ..errors import ParameterError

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
    nb = njit = prange = None
BACKENDS = ("numba", "reference")
#: cells are ``s·(1 + CELL_MARGIN)`` wide, so rounding never puts a pair two cells apart
CELL_MARGIN = 1e-7
#: above this many cells across the box (coordinates too spread for the margin), use the k-d tree
MAX_CELL_SPAN = 1e8
#: up to this many agents :func:`cell_edges` tests all pairs (no grid, no row sort): faster
#: than the cell list at every size and density measured up to n = 400 (3-7x at n = 100,
#: 2-18x at n = 400; benchmarks/README.md, "All pairs for small swarms")
PAIRS_MAX = 256
#: default refusal threshold of :func:`cell_edges`: 2^28 edges, 4 GiB of int64 pairs
DEFAULT_MAX_EDGES = 1 << 28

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
    "_vicsek_cells": 3_000,  # agents (not measured: as _cells)
    "_vicsek_pairs": 3_000,
    "_vicsek_gather": 100_000,
    "_edge_field": 200_000,  # edges
    "_edge_pass": 3_000,
    "_fused": 1_000,
    "_key_hist": 300_000,
    "_offsets": 100_000,  # buckets
    "_scatter_order": 500_000,
    "_scatter_state": 200_000,
    "_unsort": 500_000,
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
    """The neighbour backend in use: ``"numba"`` (default) or ``"reference"`` (NumPy/SciPy).

    Returns
    -------
    str
        One of ``BACKENDS``, as :func:`use_backend` set it for this thread
        (or ``DISTSWARM_BACKEND``, the default).

    Examples
    --------
    >>> from distswarm.kernels import backend, use_backend
    >>> with use_backend("reference"):
    ...     print(backend())
    reference
    """
    return _BACKEND.get()


@contextlib.contextmanager
def use_backend(name: str):
    """Use backend ``name`` inside a ``with`` block (``DISTSWARM_BACKEND`` sets the default).

    A context variable: the block's thread (and asyncio tasks started in it) see
    the change; other threads keep theirs.

    Parameters
    ----------
    name : {"numba", "reference"}
        The backend: the compiled kernels, or the NumPy/SciPy reference.

    Yields
    ------
    None
        Control returns to the block; the previous backend is restored when it
        exits, however it exits.

    Raises
    ------
    ParameterError
        If ``name`` is not one of ``BACKENDS``, or is ``"numba"`` without
        the numba package.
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

    Parameters
    ----------
    mode : {"auto", "serial", "parallel"}
        Which build runs (``PARALLEL_MODES``).

    Yields
    ------
    None
        Control returns to the block; the previous mode is restored when it
        exits, however it exits.

    Raises
    ------
    ParameterError
        If ``mode`` is not one of ``PARALLEL_MODES``.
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
    is cached on disk under its own name (``cache=False``: not cached, for builds with
    other globals). ``by_size`` (a kernel whose builds differ
    in the last bits, :func:`_cells`): choose by size alone, not by the thread
    count too, so that a run's bits do not depend on ``NUMBA_NUM_THREADS`` (the
    parallel build gives the same bits on any number of threads).
    """

    def __init__(self, fn, size, *, by_size=False, cache=True, **opts):
        self.name = fn.__name__
        self.py = fn  #: the Python function, for builds with other globals (custom_field)
        self.size = size
        self.by_size = by_size
        twin = types.FunctionType(
            fn.__code__, fn.__globals__, fn.__name__ + "_serial", fn.__defaults__, fn.__closure__
        )
        twin.__qualname__ = fn.__qualname__ + "_serial"  # its own cache file
        self.serial = njit(cache=cache, **opts)(twin)
        self.parallel = njit(cache=cache, parallel=True, **opts)(fn)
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

    Parameters
    ----------
    n : int or None
        The most threads, >= 1; None leaves the count as it is.

    Yields
    ------
    None
        Control returns to the block; the previous thread count is restored when
        it exits, however it exits.

    Raises
    ------
    ParameterError
        If ``n`` is not an integer >= 1 or None (checked where numba is installed).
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

    Parameters
    ----------
    n : int
        The most BLAS threads, >= 1.

    Raises
    ------
    ParameterError
        If ``n`` is not an integer >= 1.
    """
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=check_int("threads", n, minimum=1), user_api="blas")


def _kernel(size, **opts):
    """Decorator: a :class:`_Kernel` with work size ``size(*args)`` and Numba options."""
    return lambda fn: _Kernel(fn, size, **opts)


def _agents(x, *_):
    return x.shape[0]


# -- the grid ---------------------------------------------------------------------------------
