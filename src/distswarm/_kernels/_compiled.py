"""Every compiled kernel of distswarm, in one file.

Numba's disk cache (``cache=True``) is invalidated by the timestamp of the file
that holds the cached function only: a kernel that inlines another, or reads a
module constant, must sit in the same file as it, or an edit there would load a
stale build. So the kernels and the constants they read live here, and
:mod:`.grid`, :mod:`.fields` and :mod:`.swarm` hold the Python around them.
"""

from __future__ import annotations

import math

import numpy as np

from ._core import _agents, _kernel, nb, njit, prange

_CHUNK = 256  # agents a parallel work item (each allocates its scratch once)
#: the Euler step's kernel may reassociate sums and use a reciprocal (no approximate functions);
#: not "contract": a fused multiply-add in d² = dx² + dy² rounds a pair at exactly s the other
#: way from the s-disk graph's test (the reference's, and the edge kernels')
_FASTMATH = {"reassoc", "nsz", "arcp"}
_MAX_FLOAT = float(np.finfo(np.float64).max)
_BLOCK = 2  # cells up a column that the Euler kernel takes at once
_CAP = 1024  # candidates it buffers for a block (a more crowded one reads them in place)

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

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_field_z(xi, yi, cx, cy, j0, j1, s2, r):
        """:func:`_agent_field` and the candidates at distance 0 (the agent itself included),
        in the same vectorised loop."""
        ux, uy, z = 0.0, 0.0, 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g, _, d2, _ = _terms(dx, dy, s2, r)
            ux -= g * dx
            uy -= g * dy
            z += 1.0 if d2 == 0.0 else 0.0
        return ux, uy, z

    @_kernel(_agents, by_size=True, fastmath=_FASTMATH)
    def _cells(px, py, start, nx, ny, s2, r, dt, stats, ox, oy, deg, energy, dmin, zeros, cb):
        """The aggregation field (eq. 4.6) of positions ``px, py`` in the cell order of a
        dense grid, straight from the grid.

        ``stats`` 0, the Euler step (eq. 1.2): ``ox, oy`` receive ``p + dt·u`` and
        ``cb`` (nx, 5) each column's bounds of it and its non-finite count; coincident
        agents add no term and are not reported. ``stats`` 1: ``ox, oy`` receive
        ``u``; ``deg`` the neighbours within ``s`` (itself included), ``energy``
        Σ_j (d − r)²/4 over them (itself included: r²/4), ``dmin`` the distance to the
        nearest other one within ``s`` (``inf`` if none) and ``zeros`` the number at
        distance 0 (1: itself only). ``stats`` 2 (the field alone, for ``control``):
        ``ox, oy`` receive ``u`` and ``zeros`` as for 1; nothing else is written.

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
                    if stats == 2:
                        if buffered:
                            ux, uy, z = _agent_field_z(xi, yi, bx, by, 0, k, s2, r)
                        else:
                            ux, uy, z = 0.0, 0.0, 0.0
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t2 = _agent_field_z(xi, yi, px, py, j0, j1, s2, r)
                                ux, uy, z = ux + t2[0], uy + t2[1], z + t2[2]
                        ox[i], oy[i], zeros[i] = ux, uy, z
                        continue
                    if stats == 1:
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
    def _unsort(ids, ox, oy, u):
        """``u[ids[p]] = (ox[p], oy[p])``: a field in cell order back to the caller's order."""
        for p in prange(ids.shape[0]):
            i = ids[p]
            u[i, 0] = ox[p]
            u[i, 1] = oy[p]

    @_kernel(_agents)
    def _advance(px, py, u, dt, ox, oy):
        """``o = p + dt·u`` for a given field (the runner's record steps)."""
        for i in prange(px.shape[0]):
            ox[i] = px[i] + dt * u[i, 0]
            oy[i] = py[i] + dt * u[i, 1]

else:  # pragma: no cover - without Numba: the names exist, the reference path runs
    _bounds = _hash = _key_hist = _offsets = _scatter_order = _scatter_state = None
    _neighbour_buckets = _edge_pass = _candidate_bound = None
    distance_gain = distance_energy = _GAIN = _edge_field = _fused = None
    _terms = _agent_field = _agent_field_z = _agent_stats = _cells = _advance = _unsort = None
