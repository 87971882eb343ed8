"""The pair field (thesis eq. 4.6): the one radial gain, over edges, fused with the grid,
and the vectorised Euler kernel of the large-swarm step."""

from __future__ import annotations

import types

import numpy as np

from ..errors import CoincidentAgentsError, ParameterError
from ._compiled import _FASTMATH, _cells, _edge_field, _fused, distance_energy
from ._core import _agents, _Kernel, njit
from .grid import (
    CellGrid,
    _buffer,
    _grid_args,
    _spread_message,
    build_grid,
)


def _coincident(i) -> CoincidentAgentsError:
    return CoincidentAgentsError(
        f"agent {i} is coincident with a neighbour: the direction between them is "
        "undefined (thesis eq. 4.12)",
        int(i),
        -1,
    )


def _cell_field(
    px, py, g: CellGrid, s: float, r: float, work: dict | None = None, *, prev=None, c2=0.0, c2p=0.0
):
    """:func:`fused_field` for positions in the cell order of a dense grid ``g``.

    ``work``: scratch arrays reused from call to call (the results are views into them).
    ``prev``: the previous positions ``(qx, qy)`` in the same order; then also the edges
    born and collisions begun against them (``_cells`` mode 4, with ``c2``, ``c2p``),
    summed over the agents (each pair twice), after the four arrays.
    """
    n = px.shape[0]
    u = _buffer(work, "u", 2 * n, np.float64).reshape(2, n)
    deg, energy, dmin, zeros = (_buffer(work, k, n, np.float64) for k in ("deg", "e", "d", "z"))
    cb = np.empty((g.nx, 5 if prev is None else 11))
    qx, qy = (np.empty(0), np.empty(0)) if prev is None else prev
    mode = 1 if prev is None else 4
    _cells(px, py, g.start, g.nx, g.ny, s * s, (r,), 0.0, mode, u[0], u[1], deg, energy, dmin,
           zeros, cb, qx, qy, float(c2), float(c2p))  # fmt: skip
    if zeros.max() > 1.0:  # itself, and another agent at distance 0
        raise _coincident(int(np.argmax(zeros > 1.0)))
    energy -= 0.5 * distance_energy.py_func(0.0, (r,))  # its own term (half of φ(0))
    out = (u.T, deg.astype(np.int64) - 1, energy, dmin)
    return out if prev is None else (*out, float(cb[:, 8].sum()), float(cb[:, 9].sum()))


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
        raise zero_edge(edges, bad)
    return u


def zero_edge(edges: np.ndarray, bad: int) -> CoincidentAgentsError:
    """The error for edge ``edges[bad]`` of length 0 (its agents coincide)."""
    i, j = (int(v) for v in edges[bad])
    return CoincidentAgentsError(
        f"agents {i} and {j} are coincident (distance 0.0): the direction between them "
        "is undefined (thesis eq. 4.12)",
        i,
        j,
    )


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


#: the continuous runner's kernels that call the gain, directly or through each other
_ODE_CHAIN = (
    "_ode_field",
    "_ode_rhs",
    "_ode_value",
    "_ode_root",
    "_ode_build_dense",
    "_ode_segment",
    "_ode_run",
)


#: the cell kernel and the inlined functions between it and the gain
_CELLS_CHAIN = (
    "_terms",
    "_agent_field",
    "_agent_stats",
    "_agent_field_z",
    "_agent_counted",
)


def custom_cells(gain):
    """The cell kernel ``_cells`` with radial gain ``gain`` in place of
    :func:`distance_gain` (for ``control(x)`` of a user's potential: its mode 2, the
    field and the coincidence count; the energies of modes 1 and 4 stay the
    aggregation law's), rebuilt as :func:`custom_ode` rebuilds its chain: the inlined
    functions between it and the gain with the gain in their globals, then the kernel's
    serial and parallel builds, compiled on first call and not cached on disk (a cache
    file is keyed by the source, not the gain).
    """
    module = _edge_field.py.__globals__
    glob = {**module, "_GAIN": gain}
    for name in _CELLS_CHAIN:
        fn = module[name].py_func
        twin = types.FunctionType(fn.__code__, glob, name + "_custom", fn.__defaults__)
        glob[name] = njit(inline="always", fastmath=_FASTMATH)(twin)
    fn = module["_cells"].py
    twin = types.FunctionType(fn.__code__, glob, "_cells", fn.__defaults__)
    return _Kernel(twin, _agents, by_size=True, cache=False, fastmath=_FASTMATH)


def custom_ode(gain):
    """The continuous runner's kernel (``_ode_run``) with radial gain ``gain``
    in place of :func:`distance_gain`, as :func:`custom_field`: each kernel of the chain
    that reaches the gain is rebuilt with globals in which the gain and the other rebuilt
    kernels replace the originals; serial, compiled on first call, not cached on disk.
    """
    module = _edge_field.py.__globals__  # the namespace of ._compiled
    glob = {**module, "_GAIN": gain}
    for name in _ODE_CHAIN:
        fn = module[name].py_func
        glob[name] = njit(types.FunctionType(fn.__code__, glob, name + "_custom", fn.__defaults__))
    return glob["_ode_run"]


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
