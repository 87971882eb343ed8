"""Compiled kernels of the Ch. 2 baselines: Vicsek's neighbour mean in a periodic box, and
the flocking force of Olfati-Saber over an edge list.

The kernels themselves live in :mod:`._compiled` (every compiled kernel does); this
module is the Python around them. The NumPy references are in :mod:`distswarm.behaviors.vicsek` and
:mod:`distswarm.behaviors.flocking`; the tests hold these equal to them.
"""

from __future__ import annotations

import math

import numpy as np

from ._core import nb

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
    from ._compiled import (
        _flocking_edges,
        _periodic_sort,
        _vicsek_cells,
        _vicsek_gather,
        _vicsek_pairs,
    )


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
