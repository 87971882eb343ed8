"""The pair field (thesis eq. 4.6): the one radial gain, over edges, fused with the grid,
and the vectorised Euler kernel of the large-swarm step."""

from __future__ import annotations

import math
import types

import numpy as np

from ..errors import CoincidentAgentsError, ParameterError
from ._core import (
    _BLOCK,
    _CAP,
    _CHUNK,
    _FASTMATH,
    _MAX_FLOAT,
    _agents,
    _kernel,
    nb,
    njit,
    prange,
)
from .grid import (
    CellGrid,
    _buffer,
    _grid_args,
    _neighbour_buckets,
    _spread_message,
    build_grid,
)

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

else:  # pragma: no cover - without Numba: the names exist, the reference path runs
    distance_gain = distance_energy = _GAIN = _edge_field = _fused = None
    _terms = _agent_field = _agent_stats = _cells = _advance = None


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
