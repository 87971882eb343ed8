"""Compiled kernels of the Ch. 2 baselines: Vicsek's neighbour mean in a periodic box, and
the flocking force of Olfati-Saber over an edge list.

In their own file (Numba's disk cache is per file: an edit here recompiles these only).
The NumPy references are in :mod:`distswarm.behaviors.vicsek` and
:mod:`distswarm.behaviors.flocking`; the tests hold these equal to them.
"""

from __future__ import annotations

import math

import numpy as np

from ._core import _agents, _kernel, nb, prange

__all__ = ["flocking_edges", "periodic_cells", "vicsek_mean", "vicsek_step"]


def periodic_cells(box: float, radius: float, n: int) -> int:
    """Cells across a periodic box of side ``box`` whose side is at least ``radius``, at most
    about ``2√n`` (a sparse box needs no more cells than points); 0: fewer than 3, where
    the 3 × 3 block would wrap onto itself (all pairs instead)."""
    k = min(math.floor(box / radius), 2 * math.isqrt(n) + 3) if radius > 0 else 0
    while k > 0 and box / k < radius:  # rounding: never a cell narrower than the radius
        k -= 1
    return k if k >= 3 else 0


if nb is not None:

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
                        dx = xo[j] + sx - xi
                        dy = yo[j] + sy - yi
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


def vicsek_mean(x: np.ndarray, theta: np.ndarray, box: float, radius: float) -> np.ndarray:
    """The mean heading ``atan2(Σ sin θ_j, Σ cos θ_j)`` over the points within ``radius``
    of each (itself included), in a periodic box of side ``box``; shape (n,).

    ``x`` (n, 2) in ``[0, box)``, trusted. A cell list of cells at least ``radius``
    wide (all pairs where fewer than 3 fit across). O(n) at fixed density.
    """
    n = x.shape[0]
    out = vicsek_step(x, theta, box, radius, 0.0, np.zeros(n))
    return out[:, 2]


def vicsek_step(x, theta, box, radius, speed, noise) -> np.ndarray:
    """One step of Vicsek's model from positions ``x`` (n, 2) in ``[0, box)`` and headings
    ``theta`` (n,), with the heading noise ``noise`` (n,) given; trusted input.

    Returns ``(n, 3)``: the positions ``x + speed (cos θ, sin θ)`` wrapped into the box
    and the headings ``⟨θ⟩_R + noise`` wrapped to (−π, π].
    """
    xs = np.ascontiguousarray(x[:, 0], dtype=np.float64)
    ys = np.ascontiguousarray(x[:, 1], dtype=np.float64)
    theta = np.ascontiguousarray(theta, dtype=np.float64)
    noise = np.ascontiguousarray(noise, dtype=np.float64)
    n = xs.shape[0]
    k = periodic_cells(box, radius, n)
    if k == 0:  # all pairs: the reference's minimum image
        c, s = np.cos(theta), np.sin(theta)
        out_c, out_s = np.empty(n), np.empty(n)
        _vicsek_pairs(xs, ys, c, s, float(box), float(radius), out_c, out_s)
        out = np.empty((n, 3))
        out[:, :2] = (np.column_stack([xs, ys]) + speed * np.column_stack([c, s])) % box
        out[:, :2][out[:, :2] >= box] = 0.0
        out[:, 2] = np.angle(np.exp(1j * (np.arctan2(out_s, out_c) + noise)))
        return out
    order, start = _periodic_sort(xs, ys, float(box), k)
    xo, yo, co, so = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    _vicsek_gather(order, xs, ys, theta, xo, yo, co, so)
    out = np.empty((n, 3))
    _vicsek_cells(
        xo, yo, co, so, float(box), float(radius), k, start, order, noise, float(speed), out
    )
    return out


def flocking_edges(q, p, edges, d_a, r_a, eps, h, a, b, c) -> np.ndarray:
    """Olfati-Saber's gradient and consensus terms over ``edges`` (trusted), shape (n, 2)."""
    return _flocking_edges(q, p, edges, d_a, r_a, eps, h, a, b, c)
