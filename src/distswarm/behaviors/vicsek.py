"""Vicsek et al. (1995): self-driven particles with noisy alignment, a baseline of Ch. 2.

Not the thesis' law: the thesis cites it (§2.1) as the physicists' model of
collective motion. The model, as in T. Vicsek, A. Czirók, E. Ben-Jacob, I.
Cohen and O. Shochet, "Novel type of phase transition in a system of
self-driven particles", Phys. Rev. Lett. 75 (1995), eq. (1)-(2):

* N particles in a periodic square box of side L, speed v, time step Δt = 1;
* ``x_i(t+1) = x_i(t) + v (cos θ_i(t), sin θ_i(t))`` (their eq. 1);
* ``θ_i(t+1) = ⟨θ(t)⟩_R + Δθ`` (their eq. 2): the direction of the mean of the
  unit velocities of the particles within R of i (i included), plus noise
  uniform in ``[−η/2, η/2]``;
* order parameter ``v_a = |Σ_i v_i| / (N v)`` (their eq. 3).

Both updates read the state at t (their eqs. 1-2 as printed). Each particle
senses its neighbours' headings, not only distances: more than the thesis'
protocol needs.
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import check_positive, check_rng
from ..errors import ParameterError

__all__ = ["order_parameter", "vicsek_mean_reference", "vicsek_step"]


def _check_eta(eta) -> float:
    eta = float(eta)
    if not (0.0 <= eta <= 2 * math.pi):
        raise ParameterError(f"eta must be in [0, 2 pi] (noise width), got eta={eta!r}")
    return eta


def vicsek_mean_reference(x, theta, box: float, radius: float) -> np.ndarray:
    """⟨θ⟩_R of every particle by the naive O(N²) loop over all pairs (the reference).

    Parameters
    ----------
    x : ndarray, shape (N, 2)
        Positions in the periodic box ``[0, box)²``.
    theta : ndarray, shape (N,)
        Headings, radians.
    box, radius : float
        Box side L and interaction radius R (distance ``<= R`` by the minimum image).

    Returns
    -------
    ndarray, shape (N,)
        ``atan2(Σ_j sin θ_j, Σ_j cos θ_j)`` over the j within R of i, i included.
    """
    x = np.asarray(x, dtype=float)
    out = np.empty(x.shape[0])
    c, s = np.cos(theta), np.sin(theta)
    r2 = radius * radius
    for i in range(x.shape[0]):
        dx = x[:, 0] - x[i, 0]
        dy = x[:, 1] - x[i, 1]
        dx = dx - box * np.floor(dx / box + 0.5)
        dy = dy - box * np.floor(dy / box + 0.5)
        near = dx * dx + dy * dy <= r2
        out[i] = math.atan2(s[near].sum(), c[near].sum())
    return out


def vicsek_step(x, theta, *, box, radius, speed, eta, rng, backend: str = "auto"):
    """One step of Vicsek's model (their eqs. 1-2), in a periodic box.

    Parameters
    ----------
    x : ndarray, shape (N, 2)
        Positions in ``[0, box)²``.
    theta : ndarray, shape (N,)
        Headings.
    box, radius, speed : float, keyword-only
        L, R and v.
    eta : float, keyword-only
        Noise width in ``[0, 2π]``.
    rng : numpy.random.Generator, keyword-only
        Draws the N noise terms (one ``uniform`` call per step).
    backend : {"auto", "numba", "reference"}, keyword-only
        The compiled cell list (:func:`distswarm._kernels.baselines.vicsek_mean`) or
        the naive loop; ``"auto"``: compiled where Numba is available.

    Returns
    -------
    x_next : ndarray, shape (N, 2)
        ``x + v (cos θ, sin θ)`` wrapped into the box.
    theta_next : ndarray, shape (N,)
        ``⟨θ⟩_R + Δθ``, wrapped to (−π, π].
    """
    box = check_positive("box", box)
    radius = check_positive("radius", radius)
    speed = check_positive("speed", speed, allow_zero=True)
    eta = _check_eta(eta)
    rng = check_rng(rng)
    x = np.asarray(x, dtype=np.float64)
    theta = np.asarray(theta, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 2 or theta.shape != (x.shape[0],):
        raise ParameterError(
            f"x must be (N, 2) and theta (N,), got shapes {x.shape} and {theta.shape}"
        )
    if x.size and not (np.isfinite(x).all() and x.min() >= 0.0 and x.max() < box):
        raise ParameterError(
            f"positions must lie in the box [0, {box:g}), got x in [{float(np.nanmin(x)):g}, "
            f"{float(np.nanmax(x)):g}]"
        )
    if not np.isfinite(theta).all():
        raise ParameterError("theta must be finite")
    noise = rng.uniform(-0.5 * eta, 0.5 * eta, size=theta.shape[0])
    if _compiled(backend):
        from .._kernels.baselines import vicsek_step as step

        out = step(x, theta, box, radius, speed, noise)
        return out[:, :2], out[:, 2]
    mean = vicsek_mean_reference(x, theta, box, radius)
    x_next = x + speed * np.column_stack([np.cos(theta), np.sin(theta)])
    x_next %= box
    x_next[x_next >= box] = 0.0  # -tiny % box rounds to box
    return x_next, np.angle(np.exp(1j * (mean + noise)))


def _compiled(backend: str) -> bool:
    from .. import _kernels

    if backend not in ("auto", "numba", "reference"):
        raise ParameterError(
            f"backend must be one of auto, numba, reference, got backend={backend!r}"
        )
    if backend == "numba" and _kernels.nb is None:
        raise ParameterError("backend='numba' needs Numba, which is not installed")
    return _kernels.nb is not None and backend != "reference"


def order_parameter(theta) -> float:
    """Vicsek's ``v_a = |Σ_i (cos θ_i, sin θ_i)| / N`` (their eq. 3).

    Parameters
    ----------
    theta : array_like, shape (N,)
        Headings.

    Returns
    -------
    float
        In [0, 1]: 1 when all move alike, about 1/√N for random headings.
    """
    theta = np.asarray(theta, dtype=float)
    return float(np.hypot(np.cos(theta).sum(), np.sin(theta).sum()) / theta.size)
