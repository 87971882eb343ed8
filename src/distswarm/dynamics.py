"""Agent kinematics: the unicycle of thesis eq. (3.1), with speed and turn-rate limits.

Poses are ``(n, 3)`` arrays ``[x, y, heading]``; headings are kept wrapped to
(−π, π]. Inputs are held constant over a step (zero-order hold) and the
unicycle is integrated exactly over it, so a straight or circular arc is
followed without discretisation error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._validate import check_positive
from .errors import ParameterError
from .geometry import wrap_angle

__all__ = ["UnicycleLimits", "heading_vectors", "unicycle_step"]


@dataclass(frozen=True)
class UnicycleLimits:
    """Input bounds of a unicycle: ``v_min <= v <= v_max``, ``|ω| <= omega_max``.

    The thesis' avoidance changes heading only, at constant speed (§3.2.1);
    ``v_min = v_max`` expresses that.

    Parameters
    ----------
    v_min : float, default 0.0
        Smallest speed, finite and >= 0.
    v_max : float, default inf
        Largest speed, >= ``v_min`` (``inf``: unbounded).
    omega_max : float, default inf
        Largest turn rate ``|ω|`` in rad per unit time, > 0 (``inf``: unbounded).
    """

    v_min: float = 0.0
    v_max: float = math.inf
    omega_max: float = math.inf

    def __post_init__(self):
        if not (math.isfinite(self.v_min) and self.v_min >= 0):
            raise ParameterError(f"v_min must be finite and >= 0, got v_min={self.v_min!r}")
        if not self.v_max >= self.v_min:
            raise ParameterError(
                f"v_max must be >= v_min, got v_max={self.v_max!r}, v_min={self.v_min!r}"
            )
        check_positive("omega_max", self.omega_max, allow_inf=True)

    def clip(self, v, omega):
        """The inputs saturated to the limits.

        Parameters
        ----------
        v : float or array_like
            Speeds.
        omega : float or array_like
            Turn rates, rad per unit time.

        Returns
        -------
        v : float or ndarray
            ``v`` clipped to ``[v_min, v_max]``.
        omega : float or ndarray
            ``omega`` clipped to ``[−omega_max, omega_max]``.
        """
        return (
            np.clip(v, self.v_min, self.v_max),
            np.clip(omega, -self.omega_max, self.omega_max),
        )


def heading_vectors(headings) -> np.ndarray:
    """Unit vectors ``(cos φ, sin φ)``, shape ``(..., 2)``.

    Parameters
    ----------
    headings : float or array_like (...)
        Headings φ in radians, any shape.

    Returns
    -------
    ndarray (..., 2)
        ``(cos φ, sin φ)`` along a new last axis (float64).
    """
    h = np.asarray(headings, dtype=np.float64)
    return np.stack([np.cos(h), np.sin(h)], axis=-1)


def unicycle_step(poses, v, omega, dt: float) -> np.ndarray:
    """Advance unicycles by ``dt`` with constant inputs (thesis eq. 3.1, exact).

    ``x += v dt sinc(ω dt/2) cos(φ + ω dt/2)``, the same for y with sin, and
    ``φ += ω dt``: the chord of the circular arc, exact for any ω (straight
    line at ω = 0).

    Parameters
    ----------
    poses : ndarray (n, 3)
        Poses ``[x, y, heading]``, one row per unicycle (heading in radians).
    v, omega : float or ndarray (n,)
        Speed and turn rate, held over the step.
    dt : float or ndarray (n,)
        Step length, > 0 (one per agent allowed).

    Returns
    -------
    ndarray (n, 3)
        The poses after the step, headings wrapped to (−π, π] (a new array).
    """
    p = np.asarray(poses, dtype=np.float64)
    v = np.broadcast_to(np.asarray(v, dtype=np.float64), p.shape[:1])
    w = np.broadcast_to(np.asarray(omega, dtype=np.float64), p.shape[:1])
    half = 0.5 * w * dt
    chord = v * dt * np.sinc(half / math.pi)  # numpy's sinc is sin(πx)/(πx)
    mid = p[:, 2] + half
    out = np.empty_like(p)
    out[:, 0] = p[:, 0] + chord * np.cos(mid)
    out[:, 1] = p[:, 1] + chord * np.sin(mid)
    out[:, 2] = wrap_angle(p[:, 2] + w * dt)
    return out
