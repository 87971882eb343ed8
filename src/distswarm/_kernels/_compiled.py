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
    def _scatter_state(keys, hist, xs, ys, ids, px, py, pids, qs, rs, qx, qy):
        """The state itself moved into bucket order (no ``order`` array, no gather); with
        ``qs, rs`` of length n (else empty), a second pair of coordinates moved with it into
        ``qx, qy`` (the counted runner's previous positions)."""
        n = keys.shape[0]
        chunks = hist.shape[0]
        size = (n + chunks - 1) // chunks
        carry = qs.shape[0] == n
        for c in prange(chunks):
            for i in range(c * size, min(n, (c + 1) * size)):
                k = keys[i]
                p = hist[c, k]
                hist[c, k] = p + 1
                px[p] = xs[i]
                py[p] = ys[i]
                pids[p] = ids[i]
                if carry:
                    qx[p] = qs[i]
                    qy[p] = rs[i]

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
    def _pair_pass(x, s2, off, out, fill):
        """:func:`_edge_pass` by all pairs (a small swarm: no grid to build, no row sort):
        the same test, the same rows in the same order."""
        n = x.shape[0]
        cnt = np.zeros(n, np.int64)
        for i in range(n):
            k = off[i] if fill else 0
            xi, yi = x[i, 0], x[i, 1]
            for j in range(i + 1, n):
                dx = xi - x[j, 0]
                dy = yi - x[j, 1]
                if dx * dx + dy * dy <= s2:
                    if fill:
                        out[k, 0] = i
                        out[k, 1] = j
                    k += 1
            cnt[i] = k - (off[i] if fill else 0)
        return cnt

    @njit(cache=True, inline="always")
    def _unite(parent, a, b):
        """Union-find with path halving: join the sets of ``a`` and ``b``; 1 if they were two."""
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a == b:
            return 0
        parent[max(a, b)] = min(a, b)
        return 1

    @njit(cache=True)
    def _component_total(n, edges):
        """Connected components of the graph on n nodes (union-find, path halving)."""
        parent = np.arange(n)
        count = n
        for k in range(edges.shape[0]):
            count -= _unite(parent, edges[k, 0], edges[k, 1])
        return count

    @njit(cache=True)
    def _cell_components(px, py, start, nx, ny, s2):
        """Connected components of the s-disk graph (``d² <= s²``) of positions in the cell
        order of a dense grid: union-find over each agent's 3 × 3 cells (pairs j > i), no
        edge list."""
        n = px.shape[0]
        parent = np.arange(n)
        count = n
        for cx in range(nx):
            for cy in range(ny):
                for i in range(start[cx * ny + cy], start[cx * ny + cy + 1]):
                    xi, yi = px[i], py[i]
                    for ax in range(max(cx - 1, 0), min(cx + 2, nx)):
                        j0 = start[ax * ny + max(cy - 1, 0)]
                        j1 = start[ax * ny + min(cy + 1, ny - 1) + 1]
                        for j in range(max(j0, i + 1), j1):
                            dx, dy = xi - px[j], yi - py[j]
                            if dx * dx + dy * dy <= s2:
                                count -= _unite(parent, i, j)
        return count

    @njit(cache=True)
    def _in_sorted(a, b):
        """For sorted unique int64 arrays: which entries of ``a`` are in ``b`` (a merge)."""
        out = np.zeros(a.shape[0], np.bool_)
        j = 0
        for i in range(a.shape[0]):
            while j < b.shape[0] and b[j] < a[i]:
                j += 1
            if j == b.shape[0]:
                break
            out[i] = b[j] == a[i]
        return out

    @njit(cache=True)
    def _edge_lengths(x, edges):
        """‖x_i − x_j‖ per edge (the einsum of the NumPy path: dx·dx + dy·dy, then sqrt)."""
        d = np.empty(edges.shape[0])
        for k in range(edges.shape[0]):
            dx = x[edges[k, 0], 0] - x[edges[k, 1], 0]
            dy = x[edges[k, 0], 1] - x[edges[k, 1], 1]
            d[k] = math.sqrt(dx * dx + dy * dy)
        return d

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
    def _terms(dx, dy, s2, p):
        """For a candidate at offset (dx, dy): ``(g, d, d², near)``, g = ``_GAIN(d, p)``
        (the aggregation law's (d − r)/d, eq. 4.6, with ``p = (r,)``; a user's compiled
        gain in a :func:`~distswarm._kernels.custom_cells` build) when within ``s``
        (``near``) and not at distance 0, else 0.

        Branch-free so that LLVM vectorises the loops calling it; at ``d = 0`` (an
        agent and itself, or a coincident one) the term is 0.
        """
        d2 = dx * dx + dy * dy
        d = math.sqrt(d2)
        near = d2 <= s2
        g = _GAIN(max(d, 1e-300), p)
        return (g if near and d2 > 0.0 else 0.0), d, d2, near

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_field(xi, yi, cx, cy, j0, j1, s2, p):
        """``u`` (eq. 4.6) at (xi, yi) from the candidates ``j0 <= j < j1`` of ``cx, cy``: one
        vectorised loop (no branch, no reduction LLVM cannot vectorise)."""
        ux = 0.0
        uy = 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g = _terms(dx, dy, s2, p)[0]
            ux -= g * dx
            uy -= g * dy
        return ux, uy

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_stats(xi, yi, cx, cy, j0, j1, s2, p):
        """:func:`_agent_field` with the neighbours within ``s``, Σ (d − r)²/4 over them and
        the candidates at distance 0 (the agent itself included), then the closest d² of
        another one within ``s`` (a second, scalar loop: a min would stop the vector one)."""
        ux, uy, c, e, z = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g, d, d2, near = _terms(dx, dy, s2, p)
            ux -= g * dx
            uy -= g * dy
            c += 1.0 if near else 0.0
            e += 0.5 * distance_energy(d, p) if near else 0.0
            z += 1.0 if d2 == 0.0 else 0.0
        best = np.inf
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            d2 = dx * dx + dy * dy
            if d2 <= s2 and d2 > 0.0 and d2 < best:
                best = d2
        return ux, uy, c, e, z, best

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_field_z(xi, yi, cx, cy, j0, j1, s2, p):
        """:func:`_agent_field` and the candidates at distance 0 (the agent itself included),
        in the same vectorised loop."""
        ux, uy, z = 0.0, 0.0, 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g, _, d2, _ = _terms(dx, dy, s2, p)
            ux -= g * dx
            uy -= g * dy
            z += 1.0 if d2 == 0.0 else 0.0
        return ux, uy, z

    @njit(cache=True, inline="always")
    def _begun(d2, e2, s2, c2, c2p):
        """A pair now at squared distance ``d2``, at ``e2`` a step before: ``(edge born,
        collision begun)`` as 0/1: within ``s`` now and not before (``d² <= s²``, the s-disk
        graph's test), within the collision distance now (``d² <= c2``) and not before
        (``<= c2p``)."""
        born = 1.0 if (d2 <= s2 and e2 > s2) else 0.0
        hit = 1.0 if (d2 <= c2 and e2 > c2p) else 0.0
        return born, hit

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_counted(xi, yi, qi, ri, cx, cy, cqx, cqy, j0, j1, s2, p, c2, c2p):
        """:func:`_agent_field_z` with the neighbours within ``s`` (itself included) and,
        against the previous positions ``(qi, ri)`` and ``cqx, cqy``, the edges born and
        collisions begun (:func:`_begun`), in one vectorised loop."""
        ux, uy, c, b, h, z = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            g, _, d2, near = _terms(dx, dy, s2, p)
            ux -= g * dx
            uy -= g * dy
            ex, ey = qi - cqx[j], ri - cqy[j]
            born, hit = _begun(d2, ex * ex + ey * ey, s2, c2, c2p)
            c += 1.0 if near else 0.0
            b += born
            h += hit
            z += 1.0 if d2 == 0.0 else 0.0
        return ux, uy, c, b, h, z

    @njit(cache=True, inline="always", fastmath=_FASTMATH)
    def _agent_begun(xi, yi, qi, ri, cx, cy, cqx, cqy, j0, j1, s2, c2, c2p):
        """The edges born and collisions begun of :func:`_agent_counted` alone."""
        b, h = 0.0, 0.0
        for j in range(j0, j1):
            dx, dy = xi - cx[j], yi - cy[j]
            ex, ey = qi - cqx[j], ri - cqy[j]
            born, hit = _begun(dx * dx + dy * dy, ex * ex + ey * ey, s2, c2, c2p)
            b += born
            h += hit
        return b, h

    @_kernel(_agents, by_size=True, fastmath=_FASTMATH)
    def _cells(
        px, py, start, nx, ny, s2, p, dt, stats,
        ox, oy, deg, energy, dmin, zeros, cb, qx, qy, c2, c2p,
    ):  # fmt: skip
        """The aggregation field (eq. 4.6) of positions ``px, py`` in the cell order of a
        dense grid, straight from the grid; ``p`` the gain's parameters (``(r,)``; a
        :func:`~distswarm._kernels.custom_cells` build calls a user's gain with its own,
        and only in mode 2).

        ``stats`` 0, the Euler step (eq. 1.2): ``ox, oy`` receive ``x + dt·u`` and
        ``cb`` (nx, 5) each column's bounds of it and its non-finite count; coincident
        agents add no term and are not reported. ``stats`` 1: ``ox, oy`` receive
        ``u``; ``deg`` the neighbours within ``s`` (itself included), ``energy``
        Σ_j (d − r)²/4 over them (itself included: r²/4), ``dmin`` the distance to the
        nearest other one within ``s`` (``inf`` if none) and ``zeros`` the number at
        distance 0 (1: itself only). ``stats`` 2 (the field alone, for ``control``):
        ``ox, oy`` receive ``u`` and ``zeros`` as for 1; nothing else is written.

        ``stats`` 3 and 4 count, against the previous step's positions ``qx, qy`` (same
        order), the edges born and the collisions begun (:func:`_begun`, with ``c2`` and
        ``c2p``): each pair twice, once from each end. 3 is the Euler step of 0 and writes
        per column in ``cb`` (nx, 11): the bounds and non-finite count (0-4), the largest
        ``‖u‖²`` (5), the neighbours within ``s`` summed (6, each agent itself included)
        and their largest count (7), the edges born (8), the collisions begun (9), the
        largest count of candidates at distance 0 (10: 1 is itself only). 4 is the
        statistics of 1 with columns 8 and 9 of ``cb`` (11 wide). Other modes leave
        ``qx, qy`` unread (they may be empty).

        Work goes by blocks of :data:`_BLOCK` cells up a column (one thread a column):
        the block's candidates (3 columns × its rows ± 1, three contiguous runs of
        rows) are copied once into a small buffer and each of its agents runs one
        vectorised loop over the buffer (AVX2 here; the runs alone are too short for
        the vector body); a block with more than :data:`_CAP` candidates reads the
        runs in place. Sums may be reassociated and divisions done by a reciprocal,
        nothing that moves more than the last bits.
        """
        nblk = (ny + _BLOCK - 1) // _BLOCK
        counted = stats >= 3
        for cx in prange(nx):
            bx = np.empty(_CAP)
            by = np.empty(_CAP)
            bqx = np.empty(_CAP if counted else 0)
            bqy = np.empty(_CAP if counted else 0)
            a0, a1 = max(cx - 1, 0), min(cx + 2, nx)
            lox, loy, hix, hiy, bad = np.inf, np.inf, -np.inf, -np.inf, 0.0
            v2, csum, cmax, born, hits, zmax = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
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
                        if counted:
                            bqx[k : k + j1 - j0] = qx[j0:j1]
                            bqy[k : k + j1 - j0] = qy[j0:j1]
                        k += j1 - j0
                for i in range(i0, i1):
                    xi, yi = px[i], py[i]
                    if stats == 4:  # the statistics of 1, then the counts
                        if buffered:
                            ux, uy, c, e, z, best = _agent_stats(xi, yi, bx, by, 0, k, s2, p)
                            b, h = _agent_begun(
                                xi, yi, qx[i], qy[i], bx, by, bqx, bqy, 0, k, s2, c2, c2p
                            )
                        else:
                            ux, uy, c, e, z, best, b, h = 0.0, 0.0, 0.0, 0.0, 0.0, np.inf, 0.0, 0.0
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t = _agent_stats(xi, yi, px, py, j0, j1, s2, p)
                                ux, uy, c, e, z = ux + t[0], uy + t[1], c + t[2], e + t[3], z + t[4]
                                best = min(best, t[5])
                                t3 = _agent_begun(
                                    xi, yi, qx[i], qy[i], px, py, qx, qy, j0, j1, s2, c2, c2p
                                )
                                b, h = b + t3[0], h + t3[1]
                        ox[i], oy[i] = ux, uy
                        deg[i], energy[i], zeros[i], dmin[i] = c, e, z, math.sqrt(best)
                        born += b
                        hits += h
                        continue
                    if stats == 3:  # the Euler step of 0, counted
                        if buffered:
                            ux, uy, c, b, h, z = _agent_counted(
                                xi, yi, qx[i], qy[i], bx, by, bqx, bqy, 0, k, s2, p, c2, c2p
                            )
                        else:
                            ux, uy, c, b, h, z = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t4 = _agent_counted(
                                    xi, yi, qx[i], qy[i], px, py, qx, qy, j0, j1, s2, p, c2, c2p
                                )
                                ux, uy, c = ux + t4[0], uy + t4[1], c + t4[2]
                                b, h, z = b + t4[3], h + t4[4], z + t4[5]
                        v2 = max(v2, ux * ux + uy * uy)
                        csum += c
                        cmax = max(cmax, c)
                        born += b
                        hits += h
                        zmax = max(zmax, z)
                    if stats == 2:
                        if buffered:
                            ux, uy, z = _agent_field_z(xi, yi, bx, by, 0, k, s2, p)
                        else:
                            ux, uy, z = 0.0, 0.0, 0.0
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t2 = _agent_field_z(xi, yi, px, py, j0, j1, s2, p)
                                ux, uy, z = ux + t2[0], uy + t2[1], z + t2[2]
                        ox[i], oy[i], zeros[i] = ux, uy, z
                        continue
                    if stats == 1:
                        if buffered:
                            ux, uy, c, e, z, best = _agent_stats(xi, yi, bx, by, 0, k, s2, p)
                        else:  # a crowded block: the three runs in place
                            ux, uy, c, e, z, best = 0.0, 0.0, 0.0, 0.0, 0.0, np.inf
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t = _agent_stats(xi, yi, px, py, j0, j1, s2, p)
                                ux, uy, c, e, z = ux + t[0], uy + t[1], c + t[2], e + t[3], z + t[4]
                                best = min(best, t[5])
                        ox[i], oy[i] = ux, uy
                        deg[i], energy[i], zeros[i], dmin[i] = c, e, z, math.sqrt(best)
                        continue
                    if stats == 0:  # (3 has its field from the counted loop)
                        if buffered:
                            ux, uy = _agent_field(xi, yi, bx, by, 0, k, s2, p)
                        else:
                            ux, uy = 0.0, 0.0
                            for ax in range(a0, a1):
                                j0, j1 = start[ax * ny + y0], start[ax * ny + y1 + 1]
                                t = _agent_field(xi, yi, px, py, j0, j1, s2, p)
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
            if counted:
                cb[cx, 5], cb[cx, 6], cb[cx, 7], cb[cx, 10] = v2, csum, cmax, zmax
                cb[cx, 8], cb[cx, 9] = born, hits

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

    # -- the continuous runner's integrator (distswarm.sim.runner, issue 15) -----------------
    # One segment of fixed topology: Dormand-Prince 8(5,3) with its 7th-order dense output,
    # step-size control and event location as scipy.integrate.solve_ivp(method="DOP853",
    # events=...) does them (the same algorithm and tolerances; the coefficients are SciPy's,
    # passed in), on a flat state y = x.ravel(). The event functions are the runner's: the
    # switch (a candidate pair crossing s, or the displacement guard), convergence, and
    # collision.

    @njit(cache=True)
    def _ode_field(y, edges, p, u):
        """u = −Σ k(d)(x_i − x_j) over edges ``i < j`` on flat y (the additions of
        _edge_field's serial build, in its order); the first zero-length edge, or -1."""
        u[:] = 0.0
        bad = -1
        cur = -1  # agent i of the run of edges (i, ·) now summed in registers
        ax = ay = 0.0
        for k in range(edges.shape[0]):
            i, j = edges[k, 0], edges[k, 1]
            if i != cur:  # (the same additions in the same order as u[i] -= f edge by edge)
                if cur >= 0:
                    u[2 * cur] = ax
                    u[2 * cur + 1] = ay
                cur = i
                ax = u[2 * i]
                ay = u[2 * i + 1]
            zx = y[2 * i] - y[2 * j]
            zy = y[2 * i + 1] - y[2 * j + 1]
            d = math.sqrt(zx * zx + zy * zy)
            if d > 0.0:
                g = _GAIN(d, p)
                fx, fy = zx * g, zy * g
                u[2 * j] += fx
                u[2 * j + 1] += fy
                ax -= fx
                ay -= fy
            elif bad < 0:
                bad = k
        if cur >= 0:
            u[2 * cur] = ax
            u[2 * cur + 1] = ay
        return bad

    @njit(cache=True)
    def _ode_rhs(y, edges, p, u):
        """:func:`_ode_field`, checked: -1 fine, the edge's index for a zero-length edge,
        -2 for a non-finite velocity (where the runner's right-hand side raises)."""
        bad = _ode_field(y, edges, p, u)
        if bad >= 0:
            return bad
        for k in range(u.shape[0]):
            if not math.isfinite(u[k]):
                return -2
        return -1

    @njit(cache=True)
    def _ode_speed(u):
        """max_i ‖u_i‖ (Behavior.equilibrium_speed) of a flat field."""
        best = 0.0
        for i in range(u.shape[0] // 2):
            best = max(best, math.sqrt(u[2 * i] * u[2 * i] + u[2 * i + 1] * u[2 * i + 1]))
        return best

    @njit(cache=True)
    def _ode_pairs(y, ci, cj, sign, s, hyst, x0, guard, coll):
        """The switch function (min over candidates of sign·(d − s) + hyst, and the guard
        ``guard − max displacement from x0``) and the collision function (closest
        candidate's distance − coll), at flat y."""
        g = np.inf
        dmin = np.inf
        for k in range(ci.shape[0]):
            zx = y[2 * ci[k]] - y[2 * cj[k]]
            zy = y[2 * ci[k] + 1] - y[2 * cj[k] + 1]
            d = math.sqrt(zx * zx + zy * zy)
            g = min(g, sign[k] * (d - s) + hyst)
            dmin = min(dmin, d)
        disp = 0.0
        for i in range(y.shape[0] // 2):
            zx = y[2 * i] - x0[2 * i]
            zy = y[2 * i + 1] - x0[2 * i + 1]
            disp = max(disp, math.sqrt(zx * zx + zy * zy))
        return min(g, guard - disp), dmin - coll

    @njit(cache=True)
    def _ode_terms(y, ci, cj, sign, s, hyst):
        """Per candidate pair at flat y: the switch term sign·(d − s) + hyst and d."""
        g = np.empty(ci.shape[0])
        d = np.empty(ci.shape[0])
        for k in range(ci.shape[0]):
            zx = y[2 * ci[k]] - y[2 * cj[k]]
            zy = y[2 * ci[k] + 1] - y[2 * cj[k] + 1]
            d[k] = math.sqrt(zx * zx + zy * zy)
            g[k] = sign[k] * (d[k] - s) + hyst
        return g, d

    @njit(cache=True)
    def _ode_dense(F, y_old, t_old, h, t, out):
        """The DOP853 dense output of the last step at t (SciPy's Dop853DenseOutput)."""
        x = (t - t_old) / h
        out[:] = 0.0
        q = F.shape[0]
        for a in range(q):
            out += F[q - 1 - a]
            if a % 2 == 0:
                out *= x
            else:
                out *= 1.0 - x
        out += y_old

    @njit(cache=True, inline="always")
    def _ode_coord(F, y_old, x, k):
        """Coordinate k of the dense output at x = (t − t_old)/h (as :func:`_ode_dense`)."""
        v = 0.0
        q = F.shape[0]
        for a in range(q):
            v += F[q - 1 - a, k]
            v *= x if a % 2 == 0 else 1.0 - x
        return v + y_old[k]

    @njit(cache=True)
    def _ode_value(kind, terms, agents, t, F, y_old, t_old, h, yt, u, edges, p, ev, fail):
        """Event function ``kind`` on the step's dense output at t: 1 convergence, ``max
        speed − tol`` (the whole field; NaN where it fails); 0 switch and 2 collision as
        the minimum over ``terms`` (from :func:`_ode_near`, with the ``agents`` they
        involve, whose coordinates alone are interpolated into yt): for kind 0, term q <
        len(ci) is the switch term sign·(d − s) + hyst of candidate pair q, term q >=
        len(ci) the guard term ``guard − ‖x_a − x0_a‖`` of agent a = q − len(ci); for
        kind 2, q is the collision term d − coll of pair q. ``ev``: (ci, cj, sign, s,
        hyst, x0, guard, coll, quiet, tol). A failed field writes (its code, t) to ``fail``."""
        ci, cj, sign, s, hyst, x0, guard, coll, quiet, tol = ev
        if kind == 1:
            if not quiet:
                return 1.0
            _ode_dense(F, y_old, t_old, h, t, yt)
            r = _ode_rhs(yt, edges, p, u)
            if r != -1:
                fail[0], fail[1] = r, t
                return np.nan
            return _ode_speed(u) - tol
        x = (t - t_old) / h
        for q in range(agents.shape[0]):
            a = agents[q]
            yt[2 * a] = _ode_coord(F, y_old, x, 2 * a)
            yt[2 * a + 1] = _ode_coord(F, y_old, x, 2 * a + 1)
        nc = ci.shape[0]
        v = np.inf
        for q in range(terms.shape[0]):
            w = terms[q]
            if w >= nc:
                a = w - nc
                zx = yt[2 * a] - x0[2 * a]
                zy = yt[2 * a + 1] - x0[2 * a + 1]
                v = min(v, guard - math.sqrt(zx * zx + zy * zy))
                continue
            i, j = ci[w], cj[w]
            zx = yt[2 * i] - yt[2 * j]
            zy = yt[2 * i + 1] - yt[2 * j + 1]
            d = math.sqrt(zx * zx + zy * zy)
            v = min(v, sign[w] * (d - s) + hyst if kind == 0 else d - coll)
        return v

    #: the maxima on [0, 1] of the interpolant's basis x, x(1−x), x²(1−x), x²(1−x)²,
    #: x³(1−x)², x³(1−x)³, x⁴(1−x)³ (the Horner form of _ode_dense): |y(t) − y_old| is at
    #: most Σ_k _BASIS_MAX[k]·|F_k| anywhere in the step
    _BASIS_MAX = (1.0, 0.25, 4.0 / 27.0, 1.0 / 16.0, 108.0 / 3125.0, 1.0 / 64.0, 6912.0 / 823543.0)

    @njit(cache=True)
    def _ode_near(kind, y_old, F, ev):
        """The terms of event ``kind`` (0 or 2) that can be the minimum of all of them
        somewhere in the step: with R_q a bound on how far term q moves in the step (the
        reach of its agents, from the interpolant's coefficients), a term whose lowest
        value term_q − R_q exceeds the lowest highest value min_q (term_q + R_q) is never
        the minimum. On the terms kept the event function is the same function (to
        rounding, covered by the slack), so its zeros and Brent's iterates are too.
        Returns the terms kept (numbered as in :func:`_ode_value`) and their agents."""
        ci, cj, sign, s, hyst, x0, guard, coll = ev[:8]
        nc = ci.shape[0]
        n = y_old.shape[0] // 2
        reach = np.empty(n)
        for a in range(n):
            dx = 0.0
            dy = 0.0
            for q in range(F.shape[0]):
                dx += _BASIS_MAX[q] * abs(F[q, 2 * a])
                dy += _BASIS_MAX[q] * abs(F[q, 2 * a + 1])
            reach[a] = math.sqrt(dx * dx + dy * dy) * (1.0 + 1e-9)
        m = nc + (n if kind == 0 else 0)
        lo = np.empty(m)
        top = np.inf
        for q in range(nc):
            zx = y_old[2 * ci[q]] - y_old[2 * cj[q]]
            zy = y_old[2 * ci[q] + 1] - y_old[2 * cj[q] + 1]
            d = math.sqrt(zx * zx + zy * zy)
            term = sign[q] * (d - s) + hyst if kind == 0 else d - coll
            r = reach[ci[q]] + reach[cj[q]]
            lo[q] = term - r
            top = min(top, term + r)
        if kind == 0:
            for a in range(n):
                zx = y_old[2 * a] - x0[2 * a]
                zy = y_old[2 * a + 1] - x0[2 * a + 1]
                term = guard - math.sqrt(zx * zx + zy * zy)
                lo[nc + a] = term - reach[a]
                top = min(top, term + reach[a])
        top += 1e-12 * (abs(top) + s)  # rounding of the terms
        keep = np.empty(m, np.int64)
        used = np.zeros(n, np.bool_)
        k = 0
        for q in range(m):
            if lo[q] <= top:
                keep[k] = q
                k += 1
                if q >= nc:
                    used[q - nc] = True
                else:
                    used[ci[q]] = True
                    used[cj[q]] = True
        return keep[:k], np.flatnonzero(used)

    @njit(cache=True)
    def _ode_root(kind, terms, agents, a, b, F, y_old, t_old, h, yt, u, edges, p, ev, stats, fail):
        """Brent's method (Brent 1973, ch. 4) for a zero in [a, b] of event ``kind``
        (:func:`_ode_value`), to the tolerance solve_ivp asks of brentq (4 machine
        epsilons, absolute and relative). Counts its evaluations in stats[3]."""
        eps = 2.220446049250313e-16
        fa = _ode_value(kind, terms, agents, a, F, y_old, t_old, h, yt, u, edges, p, ev, fail)
        fb = _ode_value(kind, terms, agents, b, F, y_old, t_old, h, yt, u, edges, p, ev, fail)
        stats[3] += 2
        if fa == 0.0:
            return a
        if fb == 0.0 or fa * fb > 0.0 or not (math.isfinite(fa) and math.isfinite(fb)):
            return b  # the step's end (rounding of the dense output there)
        c, fc = a, fa
        d = e = b - a
        for _ in range(100):
            if (fb > 0.0) == (fc > 0.0):
                c, fc = a, fa
                d = e = b - a
            if abs(fc) < abs(fb):
                a, b, c = b, c, b
                fa, fb, fc = fb, fc, fb
            tol1 = 2.0 * eps * abs(b) + 2.0 * eps
            xm = 0.5 * (c - b)
            if abs(xm) <= tol1 or fb == 0.0:
                return b
            if abs(e) >= tol1 and abs(fa) > abs(fb):
                s_ = fb / fa
                if a == c:  # secant
                    pp = 2.0 * xm * s_
                    qq = 1.0 - s_
                else:  # inverse quadratic interpolation
                    qq = fa / fc
                    r_ = fb / fc
                    pp = s_ * (2.0 * xm * qq * (qq - r_) - (b - a) * (r_ - 1.0))
                    qq = (qq - 1.0) * (r_ - 1.0) * (s_ - 1.0)
                if pp > 0.0:
                    qq = -qq
                pp = abs(pp)
                if 2.0 * pp < min(3.0 * xm * qq - abs(tol1 * qq), abs(e * qq)):
                    e = d
                    d = pp / qq
                else:
                    d = xm
                    e = d
            else:
                d = xm
                e = d
            a, fa = b, fb
            b += d if abs(d) > tol1 else (tol1 if xm > 0.0 else -tol1)
            fb = _ode_value(kind, terms, agents, b, F, y_old, t_old, h, yt, u, edges, p, ev, fail)
            stats[3] += 1
            if not math.isfinite(fb):
                return b
        return b

    @njit(cache=True)
    def _ode_norm(v, scale):
        acc = 0.0
        for k in range(v.shape[0]):
            z = v[k] / scale[k]
            acc += z * z
        return math.sqrt(acc / v.shape[0])

    @njit(cache=True)
    def _ode_segment(y0, t0, t_end, rtol, atol, edges, p, ev, t_eval, co, out, stats, fail):
        """Integrate ẏ = field(y) over fixed ``edges`` from (t0, y0) towards t_end, stopping
        at the first terminal event (switch or convergence), as solve_ivp would.

        ``co``: SciPy's DOP853 tableau (A, B, C, E3, E5, D). ``t_eval``: the record times
        in (t0, t_end]; their states are written to rows of ``out`` (grown as needed).
        ``stats`` (int64, 4) accumulates the accepted and rejected steps, the events
        located and the evaluations of event functions that located them. A field that
        fails (any stage, the dense output's, the convergence event's, as the runner's
        right-hand side raises for each) writes its code and time to ``fail``. Returns
        (status, records written, time, state, terminal event, collision times,
        collision states, the rows): status 0 reached t_end, 1 a terminal event (0
        switch, 1 convergence), -1 step size too small, -2 a zero-length edge (its index
        in ``edges`` in fail[0], the time in fail[1]), -3 a non-finite velocity (at
        fail[1]).
        """
        A, B, C, E3, E5, D = co
        n2 = y0.shape[0]
        K = np.empty((16, n2))
        F = np.zeros((7, n2))
        u = np.empty(n2)
        yt = np.empty(n2)
        y1 = np.empty(n2)
        y = y0.copy()
        y_new = np.empty(n2)
        f = np.empty(n2)
        ct = np.empty(8)
        cy = np.empty((8, n2))
        n_c = 0
        n_out = 0
        t = t0
        r = _ode_rhs(y, edges, p, f)
        if r != -1:
            fail[0], fail[1] = r, t
            return (-2 if r >= 0 else -3), 0, t, y, -1, ct[:0], cy[:0], out
        span = t_end - t0
        # the first step (Hairer, Nørsett & Wanner, Sec. II.4; SciPy's select_initial_step)
        for k in range(n2):
            y1[k] = atol + abs(y[k]) * rtol  # the scale
        d0 = _ode_norm(y, y1)
        d1 = _ode_norm(f, y1)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h0 = min(h0, span)
        for k in range(n2):
            yt[k] = y[k] + h0 * f[k]
        r = _ode_rhs(yt, edges, p, u)
        if r != -1:
            fail[0], fail[1] = r, t + h0
            return (-2 if r >= 0 else -3), 0, t, y, -1, ct[:0], cy[:0], out
        for k in range(n2):
            u[k] -= f[k]
        d2 = _ode_norm(u, y1) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        h_abs = min(100.0 * h0, h1, span)
        quiet, tol = ev[8], ev[9]
        g = np.empty(3)
        g_new = np.empty(3)
        g[0], g[2] = _ode_pairs(y, ev[0], ev[1], ev[2], ev[3], ev[4], ev[5], ev[6], ev[7])
        g[1] = _ode_speed(f) - tol if quiet else 1.0  # convergence, from the field at y
        i_eval = 0
        no_terms = np.empty(0, np.int64)
        exponent = -1.0 / 8.0  # -1 / (error estimator order + 1)
        while True:
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            if h_abs < min_step:
                h_abs = min_step
            rejected = False
            while True:  # one step, shrunk until accepted (SciPy's RungeKutta._step_impl)
                if h_abs < min_step:
                    return -1, n_out, t, y, -1, ct[:n_c], cy[:n_c], out
                t_new = min(t + h_abs, t_end)
                h = t_new - t
                h_abs = abs(h)
                K[0] = f
                for st in range(1, 13):
                    w = y1 if st < 12 else y_new
                    for k in range(n2):
                        acc = 0.0
                        if st < 12:
                            for q in range(st):
                                acc += K[q, k] * A[st, q]
                            w[k] = y[k] + acc * h
                        else:
                            for q in range(12):
                                acc += K[q, k] * B[q]
                            w[k] = y[k] + h * acc
                    r = _ode_rhs(w, edges, p, K[st])
                    if r != -1:
                        fail[0], fail[1] = r, t + (C[st] if st < 12 else 1.0) * h
                        return (-2 if r >= 0 else -3), n_out, t, y, -1, ct[:n_c], cy[:n_c], out
                e5 = 0.0
                e3 = 0.0
                for k in range(n2):
                    sc = atol + max(abs(y[k]), abs(y_new[k])) * rtol
                    a5 = 0.0
                    a3 = 0.0
                    for q in range(13):
                        a5 += K[q, k] * E5[q]
                        a3 += K[q, k] * E3[q]
                    e5 += (a5 / sc) ** 2
                    e3 += (a3 / sc) ** 2
                if e5 == 0.0 and e3 == 0.0:
                    err = 0.0
                else:
                    err = h_abs * e5 / math.sqrt((e5 + 0.01 * e3) * n2)
                if err < 1.0:
                    factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err**exponent)
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    break
                h_abs *= max(0.2, 0.9 * err**exponent)
                rejected = True
                stats[1] += 1
            stats[0] += 1
            t_old = t
            t = t_new
            g_new[0], g_new[2] = _ode_pairs(
                y_new, ev[0], ev[1], ev[2], ev[3], ev[4], ev[5], ev[6], ev[7]
            )
            g_new[1] = _ode_speed(K[12]) - tol if quiet else 1.0  # K[12]: the field at y_new
            # the events of the step (direction -1: g from >= 0 to <= 0), located on its
            # dense output, which is built on first need (three more stages)
            dense = False
            stop = -1
            t_stop = t
            roots = np.full(3, np.inf)
            for kind in range(3):
                if g[kind] >= 0.0 and g_new[kind] <= 0.0:
                    if not dense:
                        dense = _ode_build_dense(
                            K, F, A, C, D, y, y_new, f, t_old, h, edges, p, y1, fail
                        )
                        if not dense:
                            return int(fail[2]), n_out, t_old, y, -1, ct[:n_c], cy[:n_c], out
                    terms, agents = (no_terms, no_terms) if kind == 1 else _ode_near(kind, y, F, ev)
                    root = _ode_root(
                        kind,
                        terms,
                        agents,
                        t_old,
                        t,
                        F,
                        y,
                        t_old,
                        h,
                        yt,
                        u,
                        edges,
                        p,
                        ev,
                        stats,
                        fail,
                    )
                    if fail[0] != -1.0:  # the convergence event's field failed
                        code = -2 if fail[0] >= 0 else -3
                        return code, n_out, t_old, y, -1, ct[:n_c], cy[:n_c], out
                    roots[kind] = min(max(root, t_old), t)  # in the step, whatever the rounding
                    stats[2] += 1
            if dense:
                order = np.argsort(roots)
                for a in range(3):
                    kind = order[a]
                    if roots[kind] == np.inf:
                        break
                    if kind < 2:  # terminal: the events after it are not reached
                        stop = kind
                        t_stop = roots[kind]
                        break
                    ct, cy = _ode_grow(ct, n_c), _ode_grow(cy, n_c)
                    ct[n_c] = roots[kind]
                    _ode_dense(F, y, t_old, h, roots[kind], cy[n_c])
                    n_c += 1
            g[:] = g_new
            while i_eval < t_eval.shape[0] and t_eval[i_eval] <= t_stop:
                if not dense:
                    dense = _ode_build_dense(
                        K, F, A, C, D, y, y_new, f, t_old, h, edges, p, y1, fail
                    )
                    if not dense:
                        return int(fail[2]), n_out, t_old, y, -1, ct[:n_c], cy[:n_c], out
                out = _ode_grow(out, n_out)
                _ode_dense(F, y, t_old, h, t_eval[i_eval], out[n_out])
                n_out += 1
                i_eval += 1
            if stop >= 0:
                _ode_dense(F, y, t_old, h, t_stop, yt)
                return 1, n_out, t_stop, yt.copy(), stop, ct[:n_c], cy[:n_c], out
            y, y_new = y_new, y
            f[:] = K[12]
            if t >= t_end:
                return 0, n_out, t, y, -1, ct[:n_c], cy[:n_c], out

    @njit(cache=True)
    def _ode_build_dense(K, F, A, C, D, y_old, y_new, f_old, t_old, h, edges, p, y1, fail):
        """The three extra stages and the interpolant's coefficients F (SciPy's
        DOP853._dense_output_impl). False where a stage's field fails (the runner's
        right-hand side raises there too): its code and time in fail[0:2], the
        segment's status in fail[2]."""
        n2 = y_old.shape[0]
        for st in range(13, 16):
            for k in range(n2):
                acc = 0.0
                for q in range(st):
                    acc += K[q, k] * A[st, q]
                y1[k] = y_old[k] + acc * h
            r = _ode_rhs(y1, edges, p, K[st])
            if r != -1:
                fail[0], fail[1], fail[2] = r, t_old + C[st] * h, (-2 if r >= 0 else -3)
                return False
        for k in range(n2):
            dy = y_new[k] - y_old[k]
            F[0, k] = dy
            F[1, k] = h * f_old[k] - dy
            F[2, k] = 2.0 * dy - h * (K[12, k] + f_old[k])
            for r_ in range(4):
                acc = 0.0
                for q in range(16):
                    acc += D[r_, q] * K[q, k]
                F[3 + r_, k] = h * acc
        return True

    @njit(cache=True)
    def _ode_grow(a, k):
        """``a`` with room for index k (doubled when full)."""
        if k < a.shape[0]:
            return a
        b = np.empty((2 * a.shape[0],) + a.shape[1:], a.dtype)  # noqa: RUF005 (Numba)
        b[: a.shape[0]] = a
        return b

    @njit(cache=True)
    def _ode_candidates(y, ci, cj, is_edge, n, r2):
        """The candidate pairs at flat y (within r2 = (s + margin)², i < j, sorted: the
        rows of :func:`_pair_pass`), and which of them are edges now (the ``is_edge`` ones
        of the old candidates ``ci, cj``, which hold every edge)."""
        x = y.reshape(n, 2)
        cnt = _pair_pass(x, r2, np.zeros(1, np.int64), np.zeros((0, 2), np.int64), False)
        off = np.zeros(n + 1, np.int64)
        off[1:] = np.cumsum(cnt)
        pairs = np.empty((off[n], 2), np.int64)
        _pair_pass(x, r2, off, pairs, True)
        edge_keys = (ci * n + cj)[is_edge]  # sorted, as the old candidates
        keys = pairs[:, 0] * n + pairs[:, 1]
        return pairs[:, 0].copy(), pairs[:, 1].copy(), _in_sorted(keys, edge_keys)

    @njit(cache=True)
    def _ode_run(
        y0, t0, t_end, rtol, atol, ci, cj, is_edge, p, ev, t_eval, co, max_sw, here, stats
    ):
        """The continuous runner's loop (distswarm.sim.runner._run_continuous) over segments
        of :func:`_ode_segment`, each started as solve_ivp starts one (its initial-step
        rule), until t_end, convergence, ``max_sw`` switch events, or a failure.

        At a located switch event the candidates whose switch term is within hyst/2 of
        zero flip (edge <-> not: none when the displacement guard fired), and the next
        segment starts there over new candidates, the pairs within s + margin, built here
        when ``here`` (all pairs: small swarms) or by the caller (the call returns after
        each switch event). ``ev``: (s, hyst, guard, coll, tol, r2 = (s + margin)²).
        Returns (status, the rows: times, switch-event number (−1 for a record time) and
        states; the time and state reached; per switch event (offsets into flat arrays):
        the flipped pairs' keys i·n + j and whether each was born, the keys of the pairs
        within coll there; per collision located: time, key, distance and the switch
        events before it; the candidates and flags reached; the failing segment's start,
        the failure's code (the edge's index for a zero-length one) and time), status 0
        reached t_end, 1 converged, 3 ``max_sw`` switch events, 2 one switch event (not
        ``here``), or the failure of :func:`_ode_segment` (−1, −2, −3), with everything
        logged before it. Buffers grow as needed (nothing sized by the record grid).
        """
        s, hyst, guard, coll, tol, r2 = ev
        n2 = y0.shape[0]
        n = n2 // 2
        rows = min(t_eval.shape[0] + max_sw, 64)
        row_t = np.empty(rows)
        row_sw = np.empty(rows, np.int64)
        row_y = np.empty((rows, n2))
        fail = np.empty(3)
        f_key = np.empty(16, np.int64)
        f_born = np.empty(16, np.bool_)
        f_off = np.zeros(max_sw + 1, np.int64)
        c_key = np.empty(16, np.int64)
        c_off = np.zeros(max_sw + 1, np.int64)
        k_t = np.empty(8)
        k_key = np.empty(8, np.int64)
        k_d = np.empty(8)
        k_sw = np.empty(8, np.int64)
        n_rows = n_f = n_k = n_cl = 0
        sw = 0
        out = np.empty((min(t_eval.shape[0], 64), n2))
        t = t0
        y = y0.copy()
        i_eval = 0
        while True:
            nc = ci.shape[0]
            sign = np.empty(nc)
            m = 0
            for q in range(nc):
                sign[q] = -1.0 if is_edge[q] else 1.0
                m += 1 if is_edge[q] else 0
            edges = np.empty((m, 2), np.int64)
            k = 0
            for q in range(nc):
                if is_edge[q]:
                    edges[k, 0] = ci[q]
                    edges[k, 1] = cj[q]
                    k += 1
            seg_ev = (ci, cj, sign, s, hyst, y.copy(), guard, coll, True, tol)
            fail[0], fail[1], fail[2] = -1.0, np.nan, 0.0
            status, k, t_s, y_s, stop, c_t, c_y, out = _ode_segment(
                y, t, t_end, rtol, atol, edges, p, seg_ev, t_eval[i_eval:], co, out, stats, fail
            )
            for q in range(k):
                row_t, row_sw = _ode_grow(row_t, n_rows), _ode_grow(row_sw, n_rows)
                row_y = _ode_grow(row_y, n_rows)
                row_t[n_rows] = t_eval[i_eval + q]
                row_sw[n_rows] = -1
                row_y[n_rows] = out[q]
                n_rows += 1
            i_eval += k
            for q in range(c_t.shape[0]):  # the closest candidate pair at each
                _, d = _ode_terms(c_y[q], ci, cj, sign, s, hyst)
                w = np.argmin(d)
                k_t, k_key, k_d, k_sw = (
                    _ode_grow(k_t, n_k),
                    _ode_grow(k_key, n_k),
                    _ode_grow(k_d, n_k),
                    _ode_grow(k_sw, n_k),
                )
                k_t[n_k] = c_t[q]
                k_key[n_k] = ci[w] * n + cj[w]
                k_d[n_k] = d[w]
                k_sw[n_k] = sw
                n_k += 1
            if status == 1 and stop == 0:  # a switch event
                g, d = _ode_terms(y_s, ci, cj, sign, s, hyst)
                for q in range(nc):
                    if g[q] <= 0.5 * hyst:
                        f_key, f_born = _ode_grow(f_key, n_f), _ode_grow(f_born, n_f)
                        f_key[n_f] = ci[q] * n + cj[q]
                        f_born[n_f] = not is_edge[q]
                        is_edge[q] = not is_edge[q]
                        n_f += 1
                    if d[q] < coll:
                        c_key = _ode_grow(c_key, n_cl)
                        c_key[n_cl] = ci[q] * n + cj[q]
                        n_cl += 1
                row_t, row_sw = _ode_grow(row_t, n_rows), _ode_grow(row_sw, n_rows)
                row_y = _ode_grow(row_y, n_rows)
                row_t[n_rows] = t_s
                row_sw[n_rows] = sw
                row_y[n_rows] = y_s
                n_rows += 1
                sw += 1
                f_off[sw] = n_f
                c_off[sw] = n_cl
                t = t_s
                y = y_s
                status = 3 if sw == max_sw else (0 if here else 2)
                if status == 0:
                    ci, cj, is_edge = _ode_candidates(y, ci, cj, is_edge, n, r2)
                    continue
            return (
                status,
                row_t[:n_rows],
                row_sw[:n_rows],
                row_y[:n_rows],
                t_s,
                y_s,
                f_key[:n_f],
                f_born[:n_f],
                f_off[: sw + 1],
                c_key[:n_cl],
                c_off[: sw + 1],
                k_t[:n_k],
                k_key[:n_k],
                k_d[:n_k],
                k_sw[:n_k],
                ci,
                cj,
                is_edge,
                t,
                int(fail[0]),
                fail[1],
            )

else:  # pragma: no cover - without Numba: the names exist, the reference path runs
    _bounds = _hash = _key_hist = _offsets = _scatter_order = _scatter_state = None
    _neighbour_buckets = _edge_pass = _candidate_bound = _pair_pass = None
    _component_total = _edge_lengths = _in_sorted = None
    distance_gain = distance_energy = _GAIN = _edge_field = _fused = None
    _terms = _agent_field = _agent_field_z = _agent_stats = _cells = _advance = _unsort = None
    _ode_field = _ode_rhs = _ode_segment = _ode_terms = _ode_run = _ode_candidates = None


if nb is not None:
    # -- the Ch. 2 baselines (wrappers in .baselines) ------------------------------------

    @nb.njit(cache=True)
    def _periodic_sort(x, y, box, k):
        """Counting sort of the points by cell of a ``k`` × ``k`` periodic grid:
        ``(order, start)``, the points of cell ``c`` are ``order[start[c]:start[c + 1]]``."""
        n = x.shape[0]
        cell = np.empty(n, np.int64)
        count = np.zeros(k * k + 1, np.int64)
        w = box / k
        for i in range(n):
            cx = int(x[i] / w)
            cy = int(y[i] / w)
            cx = min(max(cx, 0), k - 1)
            cy = min(max(cy, 0), k - 1)
            c = cy * k + cx
            cell[i] = c
            count[c + 1] += 1
        for c in range(k * k):
            count[c + 1] += count[c]
        start = count.copy()
        fill = count[:-1].copy()
        order = np.empty(n, np.int64)
        for i in range(n):
            c = cell[i]
            order[fill[c]] = i
            fill[c] += 1
        return order, start

    @_kernel(_agents)
    def _vicsek_gather(order, x, y, theta, xo, yo, co, so):
        """The points and their headings' cos and sin, in cell order."""
        for q in prange(order.shape[0]):
            i = order[q]
            xo[q] = x[i]
            yo[q] = y[i]
            co[q] = math.cos(theta[i])
            so[q] = math.sin(theta[i])

    @_kernel(_agents)
    def _vicsek_cells(xo, yo, co, so, box, radius, k, start, order, noise, speed, out):
        """One step from the points in cell order: ``out[i] = (x, y, θ)`` at t + 1 of the
        point ``i = order[q]``: the mean heading within ``radius`` (itself included, the
        image across the box's edges where the 3 × 3 block wraps) plus ``noise[i]``, and
        the move ``x + speed (cos θ, sin θ)`` wrapped into the box."""
        r2 = radius * radius
        w = box / k
        for q in prange(xo.shape[0]):
            xi = xo[q]
            yi = yo[q]
            cx = min(max(int(xi / w), 0), k - 1)
            cy = min(max(int(yi / w), 0), k - 1)
            sc = 0.0
            ss = 0.0
            for oy in range(-1, 2):
                ny = cy + oy
                sy = 0.0
                if ny < 0:
                    ny += k
                    sy = -box
                elif ny >= k:
                    ny -= k
                    sy = box
                for ox in range(-1, 2):
                    nx = cx + ox
                    sx = 0.0
                    if nx < 0:
                        nx += k
                        sx = -box
                    elif nx >= k:
                        nx -= k
                        sx = box
                    cell = ny * k + nx
                    for j in range(start[cell], start[cell + 1]):
                        dx = xo[j] - xi
                        dy = yo[j] - yi
                        if sx != 0.0:  # across the box's edge: the reference's image, bit for bit
                            dx -= box * math.floor(dx / box + 0.5)
                        if sy != 0.0:
                            dy -= box * math.floor(dy / box + 0.5)
                        if dx * dx + dy * dy <= r2:
                            sc += co[j]
                            ss += so[j]
            i = order[q]
            th = math.atan2(ss, sc) + noise[i]
            if th > math.pi:
                th -= 2.0 * math.pi
            elif th <= -math.pi:
                th += 2.0 * math.pi
            nxp = xi + speed * co[q]
            nyp = yi + speed * so[q]
            nxp -= box * math.floor(nxp / box)
            nyp -= box * math.floor(nyp / box)
            out[i, 0] = nxp if nxp < box else 0.0
            out[i, 1] = nyp if nyp < box else 0.0
            out[i, 2] = th

    @_kernel(_agents)
    def _vicsek_pairs(x, y, c, s, box, radius, out_c, out_s):
        """As :func:`_vicsek_cells` over all pairs (a box under three radii across)."""
        n = x.shape[0]
        r2 = radius * radius
        for i in prange(n):
            sc = 0.0
            ss = 0.0
            for j in range(n):
                dx = x[j] - x[i]
                dy = y[j] - y[i]
                dx -= box * math.floor(dx / box + 0.5)
                dy -= box * math.floor(dy / box + 0.5)
                if dx * dx + dy * dy <= r2:
                    sc += c[j]
                    ss += s[j]
            out_c[i] = sc
            out_s[i] = ss

    @nb.njit(cache=True)
    def _flocking_edges(q, p, edges, d_a, r_a, eps, h, a, b, c):
        """Olfati-Saber's u^α over the given edges (Algorithm 1, eq. 23), serial scatter."""
        n = q.shape[0]
        u = np.zeros((n, 2))
        for e in range(edges.shape[0]):
            i = edges[e, 0]
            j = edges[e, 1]
            zx = q[j, 0] - q[i, 0]
            zy = q[j, 1] - q[i, 1]
            d2 = zx * zx + zy * zy
            root = math.sqrt(1.0 + eps * d2)
            sig = (root - 1.0) / eps  # ||z||_sigma
            # bump rho_h(sig / r_a)
            zz = sig / r_a
            if zz < h:
                rho = 1.0
            elif zz <= 1.0:
                rho = 0.5 * (1.0 + math.cos(math.pi * (zz - h) / (1.0 - h)))
            else:
                rho = 0.0
            t = sig - d_a + c
            phi = 0.5 * ((a + b) * t / math.sqrt(1.0 + t * t) + (a - b))
            g = rho * phi / root  # phi_alpha(sig) times n_ij = z / sqrt(1 + eps |z|^2)
            fx = g * zx + rho * (p[j, 0] - p[i, 0])
            fy = g * zy + rho * (p[j, 1] - p[i, 1])
            u[i, 0] += fx
            u[i, 1] += fy
            u[j, 0] -= fx
            u[j, 1] -= fy
        return u
