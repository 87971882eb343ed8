"""The Robotarium's arena and robots, and the limits a law must keep there (issue 19).

The numbers are the simulator's (``rps.robotarium_abc.RobotariumABC``, package
``robotarium-python-simulator``), repeated here so that the checks run before the
simulator is imported; ``tests/test_robotarium.py`` compares them with the simulator's
own attributes. Pure NumPy: this module is also copied into a testbed submission.

The GRITSbots are differential-drive unicycles. The simulator's ``_validate`` counts an
actuator error whenever a wheel would turn faster than ``v_max / wheel_radius``; with
wheel speeds ``(v ∓ (l/2) ω) / r_w`` that is ``|v| + (l/2)|ω| > v_max``, and
``set_velocities`` separately clips ``|ω|`` to ``omega_max``. :func:`saturate` scales
``(v, ω)`` by one factor into both sets, so the law's direction in the input space is
kept.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ARENA", "Arena", "Ring", "saturate", "wheel_speeds"]


class Arena:
    """The Robotarium's geometry and limits (SI units: m, s, rad)."""

    #: lower-left corner and size of the arena, m (``boundaries``)
    x0, y0, width, height = -1.6, -1.0, 3.2, 2.0
    robot_diameter = 0.11  #: m; two robots closer than this collide (``_validate``)
    wheel_radius = 0.016  #: m
    base_length = 0.105  #: m, between the wheels
    max_linear_velocity = 0.2  #: m/s
    time_step = 0.033  #: s per ``step()``
    #: rad/s, the simulator's clip on ω: 2 (r_w / d)(v_max / r_w)
    max_angular_velocity = 2 * (0.016 / 0.11) * (0.2 / 0.016)
    #: rad/s at a wheel: v_max / r_w
    max_wheel_velocity = 0.2 / 0.016
    max_robots = 50  #: the simulator's bound on number_of_robots

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)``."""
        return (self.x0, self.x0 + self.width, self.y0, self.y0 + self.height)


ARENA = Arena()


def wheel_speeds(v, omega, arena: Arena = ARENA) -> np.ndarray:
    """The wheels' angular speeds ``(v ∓ (l/2) ω) / r_w`` of unicycle inputs (the
    simulator's ``_uni_to_diff``).

    Parameters
    ----------
    v, omega : array_like (N,)
        Linear (m/s) and angular (rad/s) velocities.
    arena : Arena, optional
        The robots' geometry (default the Robotarium's).

    Returns
    -------
    ndarray (2, N)
        Left and right wheel speeds, rad/s.
    """
    v = np.asarray(v, dtype=float)
    omega = np.asarray(omega, dtype=float)
    half = 0.5 * arena.base_length * omega
    return np.stack([(v - half) / arena.wheel_radius, (v + half) / arena.wheel_radius])


def saturate(v, omega, arena: Arena = ARENA, *, margin: float = 0.01):
    """Scale each robot's ``(v, ω)`` by one factor ``c ∈ (0, 1]`` so that its wheels stay
    within ``(1 − margin)`` of their limit and ``|ω|`` within the simulator's clip.

    Parameters
    ----------
    v, omega : array_like (N,)
        Linear (m/s) and angular (rad/s) velocities.
    arena : Arena, optional
        The limits (default the Robotarium's).
    margin : float, keyword-only
        Relative room kept below each limit (default 1 %), in [0, 1).

    Returns
    -------
    (ndarray, ndarray, ndarray)
        ``v``, ``ω`` saturated and the factor ``c`` applied to each robot (1: unchanged).
    """
    v = np.asarray(v, dtype=float)
    omega = np.asarray(omega, dtype=float)
    keep = 1.0 - margin
    wheel = np.abs(v) + 0.5 * arena.base_length * np.abs(omega)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.minimum.reduce(
            [
                np.ones_like(v),
                np.where(wheel > 0, keep * arena.max_linear_velocity / wheel, 1.0),
                np.where(np.abs(omega) > 0, keep * arena.max_angular_velocity / np.abs(omega), 1.0),
            ]
        )
    return c * v, c * omega, c


def fits(points, arena: Arena = ARENA, *, margin: float = 0.0) -> bool:
    """Whether every point lies in the arena, ``margin`` metres inside its walls."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    x_min, x_max, y_min, y_max = arena.bounds
    return bool(
        np.all(p[:, 0] >= x_min + margin)
        and np.all(p[:, 0] <= x_max - margin)
        and np.all(p[:, 1] >= y_min + margin)
        and np.all(p[:, 1] <= y_max - margin)
    )


def lattice_start(n: int, spacing: float, arena: Arena = ARENA, *, rng=None):
    """``n`` poses on a centred square lattice of the given spacing, headings drawn from
    ``rng`` (uniform; 0 without one), as the simulator's (3, n) initial conditions.

    Returns
    -------
    ndarray (3, n) or None
        None when the lattice does not fit in the arena (a robot's diameter inside the
        walls).
    """
    cols = math.ceil(math.sqrt(n * arena.width / arena.height))
    rows = math.ceil(n / cols)
    k = np.arange(n)
    xy = np.column_stack([k % cols, k // cols]).astype(float) * spacing
    xy -= 0.5 * np.array([(cols - 1) * spacing, (rows - 1) * spacing])
    xy += np.array([arena.x0 + 0.5 * arena.width, arena.y0 + 0.5 * arena.height])
    if not fits(xy, arena, margin=arena.robot_diameter):
        return None
    heading = np.zeros(n) if rng is None else rng.uniform(-math.pi, math.pi, n)
    return np.vstack([xy.T, heading])


class Ring:
    """The Ch. 6 track on the arena: an annulus about the arena's centre cut into M cells,
    cell j spanning the angle ``2π w_j / Σ w`` (counter-clockwise from the +x axis), so
    that its share of the ring is its width's share of the thesis' track (§6.3.1).

    Parameters
    ----------
    widths : array_like (M,)
        The track's cell widths ``w`` (only their ratios matter here).
    radius, thickness : float
        The annulus' middle radius and width, m.
    arena : Arena, optional
        Its centre is the ring's (default the Robotarium's).
    """

    def __init__(self, widths, radius: float, thickness: float, arena: Arena = ARENA):
        w = np.asarray(widths, dtype=float)
        self.widths = w
        self.radius, self.thickness = float(radius), float(thickness)
        self.centre = np.array([arena.x0 + 0.5 * arena.width, arena.y0 + 0.5 * arena.height])
        self.angles = 2 * math.pi * w / w.sum()  #: each cell's angle, rad
        self.starts = np.concatenate([[0.0], np.cumsum(self.angles)[:-1]])
        self.r_in = self.radius - 0.5 * self.thickness
        self.r_out = self.radius + 0.5 * self.thickness

    @property
    def M(self) -> int:
        """The number of cells ``M``, the length of ``widths``."""
        return self.widths.size

    @property
    def areas(self) -> np.ndarray:
        """The cells' areas ``D_j`` (eq. 6.1), m²: ``angle_j · radius · thickness``."""
        return self.angles * self.radius * self.thickness

    @property
    def lengths(self) -> np.ndarray:
        """The cells' lengths along the middle circle, m (the unrolled track's widths)."""
        return self.angles * self.radius

    def cell_of(self, xy) -> np.ndarray:
        """The cell of each point (2, N) by its angle about the centre (wherever its
        radius).

        Parameters
        ----------
        xy : array_like (2, N)
            Points in the arena's frame, m.

        Returns
        -------
        ndarray (N,) of int
            Each point's cell index, in ``[0, M)``.
        """
        d = np.asarray(xy, dtype=float) - self.centre[:, None]
        a = np.mod(np.arctan2(d[1], d[0]), 2 * math.pi)
        return np.clip(np.searchsorted(self.starts, a, side="right") - 1, 0, self.M - 1)

    def sample(self, cells, *, rng) -> np.ndarray:
        """A point uniform in the area of each cell of ``cells``, (2, len(cells)).

        Parameters
        ----------
        cells : array_like (K,) of int
            Cell indices, in ``[0, M)``; one may repeat.
        rng : numpy.random.Generator, keyword-only
            The source of the random angles and radii.

        Returns
        -------
        ndarray (2, K)
            One point a cell of ``cells``, in the arena's frame, m.
        """
        c = np.asarray(cells, dtype=int)
        a = self.starts[c] + self.angles[c] * rng.random(c.size)
        rho = np.sqrt(self.r_in**2 + rng.random(c.size) * (self.r_out**2 - self.r_in**2))
        return self.centre[:, None] + rho * np.vstack([np.cos(a), np.sin(a)])
