"""Pair potentials and their three lifts (DESIGN: one behaviour, three uses).

A distance-based behaviour is a pair potential ``φ(d)`` acting on every edge of
the proximity graph (pairs at distance ``<= cutoff``). From that one definition
come

* :func:`swarm_control` — ``u = −∇Φ(x)`` for all agents at once,
* :func:`agent_control` — the control of one agent from **only** the relative
  positions ``x_j − x_i`` it senses,
* :func:`edge_energy` and :func:`saturated_energy` — the total potential over
  the current edges (thesis eq. 4.8) and its continuous all-pairs version.
"""

from __future__ import annotations

import threading
import weakref
from abc import ABC, abstractmethod

import numpy as np

from ._serial import Serialisable
from ._validate import check_radii
from .errors import CoincidentAgentsError
from .graphs.rigidity import edge_lengths

__all__ = [
    "CompiledPathWarning",
    "DistancePotential",
    "PairPotential",
    "agent_control",
    "edge_energy",
    "saturated_energy",
    "swarm_control",
    "swarm_hessian",
]


class PairPotential(ABC, Serialisable):
    """A pair potential ``φ(d)`` acting between agents within ``cutoff``.

    Subclasses define :meth:`energy` and :meth:`derivative` as vectorised
    functions of the distance ``d``; everything else derives from them. Keep
    each ``__init__`` argument as the attribute of the same name, and runs
    with the potential record it so that it rebuilds from the file
    (:meth:`to_dict`).

    The field runs compiled (Numba) when the class gives its gain as a scalar
    function: ``compiled_gain = staticmethod(f)`` with ``f(d, p) -> k(d)`` for a
    float ``d`` and the tuple ``p = self.gain_parameters()``, written in what
    Numba compiles (``math``, arithmetic). Before first use it is compiled and
    checked against :meth:`gain` on distances across ``(0, cutoff]``; a gain
    that does not compile or disagrees falls back to the NumPy path with a
    warning that says why, as does a potential with no compiled gain.

    Examples
    --------
    A spring ``φ(d) = ½ d²`` between agents within ``s``:

    >>> import numpy as np, distswarm as ds
    >>> class Spring(ds.PairPotential):
    ...     def __init__(self, s):
    ...         self.s = s
    ...         self.cutoff = s
    ...
    ...     def energy(self, d):
    ...         return 0.5 * np.asarray(d, dtype=float) ** 2
    ...
    ...     def derivative(self, d):
    ...         return np.asarray(d, dtype=float)
    >>> Spring(1.5).gain(np.array([0.5, 1.0]))
    array([1., 1.])
    """

    cutoff: float
    compiled_gain = None  #: scalar ``k(d, p)`` for the compiled field, or None

    def gain_parameters(self) -> tuple:
        """The tuple ``p`` passed to :attr:`compiled_gain` (floats).

        Returns
        -------
        tuple of float
            The gain's parameters; empty here (a subclass with a compiled gain
            overrides it).
        """
        return ()

    @abstractmethod
    def energy(self, d: np.ndarray) -> np.ndarray:
        """``φ(d)`` elementwise.

        Parameters
        ----------
        d : ndarray
            Distances, > 0 (at most the cutoff where the runner calls it).

        Returns
        -------
        ndarray
            The pair potential at each distance, the shape of ``d``.
        """

    @abstractmethod
    def derivative(self, d: np.ndarray) -> np.ndarray:
        """``φ'(d)`` elementwise.

        Parameters
        ----------
        d : ndarray
            Distances, > 0.

        Returns
        -------
        ndarray
            The derivative of the pair potential at each distance, the shape of ``d``.
        """

    def second_derivative(self, d: np.ndarray) -> np.ndarray:
        """``φ''(d)`` elementwise (needed only by :func:`swarm_hessian`).

        Parameters
        ----------
        d : ndarray
            Distances, > 0.

        Returns
        -------
        ndarray
            The second derivative of the pair potential at each distance, the
            shape of ``d``.

        Raises
        ------
        NotImplementedError
            Here: a subclass that needs :func:`swarm_hessian` defines it.
        """
        raise NotImplementedError(f"{type(self).__name__} does not define φ''")

    def gain(self, d: np.ndarray) -> np.ndarray:
        """Radial gain ``k(d) = φ'(d)/d`` (the weight ``w_ij`` of thesis eq. 4.6).

        Parameters
        ----------
        d : ndarray
            Distances, > 0.

        Returns
        -------
        ndarray
            The gain at each distance, the shape of ``d``: the pair's force on
            agent i is ``k(d) (x_j − x_i)``.
        """
        return self.derivative(d) / d


class DistancePotential(PairPotential):
    """The aggregation pair potential ``φ(d) = ½(d − r)²`` (thesis eq. 4.5).

    Parameters
    ----------
    r : float
        Desired inter-agent distance, > 0.
    s : float
        Sensing radius (the cutoff), > r.

    Notes
    -----
    ``φ'(d) = d − r`` and ``k(d) = (d − r)/d``, so the pair force has magnitude
    ``|d − r| <= r`` for ``d < r``: bounded repulsion (thesis eq. 4.12).

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> p = ds.DistancePotential(1.0, 1.5)
    >>> p.energy(np.array([0.5, 1.0, 1.5]))
    array([0.125, 0.   , 0.125])
    >>> p.gain(np.array([0.5, 2.0]))
    array([-1. ,  0.5])
    """

    compiled_gain = "aggregation"  #: the kernels' own distance_gain, cached on disk

    def __init__(self, r: float, s: float):
        self.r, self.s = check_radii(r, s)
        self.cutoff = self.s

    def gain_parameters(self) -> tuple:
        """The compiled gain's parameters: ``(r,)``.

        Returns
        -------
        tuple of float
            The desired distance ``r``, the one parameter of ``k(d) = (d − r)/d``.
        """
        return (float(self.r),)

    def energy(self, d):
        """``φ(d) = ½(d − r)²`` elementwise (eq. 4.5).

        Parameters
        ----------
        d : ndarray
            Distances, > 0.

        Returns
        -------
        ndarray
            ``½(d − r)²``, the shape of ``d``.
        """
        return 0.5 * (d - self.r) ** 2

    def derivative(self, d):
        """``φ'(d) = d − r`` elementwise.

        Parameters
        ----------
        d : ndarray
            Distances, > 0.

        Returns
        -------
        ndarray
            ``d − r``, the shape of ``d``: negative (repulsion) below r.
        """
        return d - self.r

    def second_derivative(self, d):
        """``φ''(d) = 1`` elementwise.

        Parameters
        ----------
        d : ndarray
            Distances, > 0.

        Returns
        -------
        ndarray
            Ones, the shape of ``d``.
        """
        return np.ones_like(d)

    def __repr__(self) -> str:
        return f"DistancePotential(r={self.r!r}, s={self.s!r})"


class CompiledPathWarning(UserWarning):
    """A potential's field runs on the NumPy reference path (the message says why)."""


_KERNELS: dict = {}  # compiled_gain -> its field kernel: compiled once, p given at run time
_CHECKED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # potential -> (state, field)
_WARNED: set = set()  # (class, reason): each fallback is said once
_GRID_WORK = threading.local()  # grid_field's scratch arrays, one set per thread
_GAINS: dict = {}  # compiled_gain -> its Numba build
_SEGMENTS: dict = {}  # compiled_gain -> the continuous runner's segment kernel with it
_CELLS: dict = {}  # compiled_gain -> the cell kernel built with it (control(x))
#: from this many agents a user's compiled gain runs on the cell kernel rebuilt with it;
#: below, over an edge list. The rebuild compiles once per gain and process, not cached on
#: disk (8 s serial, 31-36 s parallel here); it pays back after ~1,000 calls at 10^5
#: agents (38 -> 6 ms a call) and ~60 at 10^6 (650 -> 65 ms): benchmarks/README.md
CUSTOM_CELLS_MIN = 100_000


def _compiled_path(potential: PairPotential):
    """The compiled ``field(x, edges)`` of ``potential``, or None (the reference, and a
    :class:`CompiledPathWarning` once per class and reason).

    Checked for each potential object, again whenever its gain parameters or cutoff
    change; the kernel of a class's gain compiles once.
    """
    cls = type(potential)
    try:
        p = tuple(float(v) for v in potential.gain_parameters())
        state = (repr(p), float(potential.cutoff))
    except Exception as exc:  # a user's gain_parameters(): report, never crash
        return _fallback(cls, f"its gain_parameters() is not a tuple of floats ({exc})")
    try:
        cached = _CHECKED.get(potential)
    except TypeError:  # not weakly referenceable: checked on each call
        cached = None
    if cached is not None and cached[0] == state:
        return cached[1]
    field, why = _build(potential, cls, p)
    if why is not None:
        field = _fallback(cls, why)
    try:
        _CHECKED[potential] = (state, field)
    except TypeError:
        pass
    return field


def _fallback(cls, why: str):
    if (cls, why) not in _WARNED:
        import warnings

        _WARNED.add((cls, why))
        warnings.warn(
            f"{cls.__qualname__}: the NumPy reference path runs its field, since {why}",
            CompiledPathWarning,
            stacklevel=4,
        )
    return None


def _build(potential: PairPotential, cls, p: tuple):
    """``(field, None)`` for a compiled field that is the potential's own, else ``(None, why)``."""
    from . import _kernels as kernels

    fn = cls.compiled_gain
    if fn is None:
        return None, "it has no compiled_gain (a scalar k(d, p) that Numba compiles)"
    try:
        if isinstance(fn, str) and fn == "aggregation":  # the kernels' own, cached on disk
            r = p[0]

            def field(x, edges):
                return kernels.cell_field(x, edges, r)

        else:
            kernel = _KERNELS.get(fn)
            if kernel is None:
                import numba

                jitted = fn if isinstance(fn, numba.core.dispatcher.Dispatcher) else numba.njit(fn)
                kernel = _KERNELS[fn] = kernels.custom_field(jitted)
                _GAINS[fn] = jitted

            def field(x, edges):
                return kernels.cell_field(x, edges, 0.0, gain=(kernel, p))

        return field, _disagreement(potential, field)
    except Exception as exc:  # whatever Numba raises: report it, run the reference
        return None, f"its compiled_gain does not compile or run ({_reason(exc)})"


def _reason(exc: Exception) -> str:
    """The informative line of an exception (Numba's first lines name only the pipeline stage)."""
    import re

    text = re.sub(r"\x1b\[[0-9;]*m", "", str(exc))
    skip = ("Failed in ", "During:", "File ", "^", "-", "Resolution failure")
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    useful = [ln for ln in lines if not ln.startswith(skip)]
    return f"{type(exc).__name__}: {(useful or lines or [''])[0][:300]}"


def _disagreement(potential: PairPotential, field) -> str | None:
    """Why ``field`` is not the potential's own (None: it is), on 112 pairs across
    ``(0, cutoff]`` (geometric from 10⁻⁶·cutoff, where repulsion lives, and uniform)."""
    c = float(potential.cutoff)
    d = np.unique(np.concatenate([np.geomspace(1e-6 * c, c, 48), np.linspace(c / 64, c, 64)]))
    k = d.size
    x = np.zeros((2 * k, 2))
    x[0::2, 1] = x[1::2, 1] = np.arange(k) * 10.0 * c  # pairs far apart
    x[1::2, 0] = d
    edges = np.column_stack([np.arange(0, 2 * k, 2), np.arange(1, 2 * k, 2)]).astype(np.int64)
    with np.errstate(all="ignore"):  # a steep law may overflow at 10⁻⁶·cutoff: both paths alike
        ref = _reference_field(potential, x, edges)
        got = field(x, edges)
    finite = np.abs(ref[np.isfinite(ref)])
    atol = 1e-15 * float(finite.max()) if finite.size else 0.0  # relative to the field's scale
    bad = ~np.isclose(got, ref, rtol=1e-9, atol=atol, equal_nan=True).all(axis=1)
    if not bad.any():
        return None
    i = int(np.argmax(bad[0::2] | bad[1::2]))
    return (
        f"its compiled gain disagrees with gain() (k({d[i]:.6g}) = {-got[2 * i, 0] / d[i]:.10g}"
        f" compiled, {-ref[2 * i, 0] / d[i]:.10g} by gain())"
    )


def _reference_field(potential: PairPotential, x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """:func:`swarm_control` in NumPy: the reference every compiled field is checked against."""
    n = x.shape[0]
    u = np.zeros_like(x)
    if edges.shape[0] == 0:
        return u
    z, d = edge_lengths(x, edges)
    f = z * potential.gain(d)[:, None]  # force pulling the head towards the tail
    i, j = edges[:, 0], edges[:, 1]
    for c in range(2):
        u[:, c] = np.bincount(j, weights=f[:, c], minlength=n) - np.bincount(
            i, weights=f[:, c], minlength=n
        )
    return u


def swarm_control(potential: PairPotential, x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Gradient control ``u = −∇_x Σ_k φ(‖z_k‖)`` over the given edges (thesis eq. 4.6).

    Parameters
    ----------
    potential : PairPotential
        The pair potential ``φ``: its gain weights each edge.
    x : ndarray, shape (n, 2)
        Positions (trusted).
    edges : ndarray, shape (m, 2)
        Edge list (trusted).

    Returns
    -------
    ndarray, shape (n, 2)
        ``u_i = −Σ_{j∈N_i} k(‖x_i − x_j‖)(x_i − x_j)``; equals ``−A(x)ᵀ φ'(F(x))``,
        which for the aggregation potential is ``−A(x)ᵀδ`` (eq. 4.15). Cost O(n + m).
        Compiled (:func:`distswarm._kernels.cell_field`) where the potential has a
        :attr:`~PairPotential.compiled_gain` that compiles and agrees with its
        :meth:`~PairPotential.gain` (the aggregation potential's does), unless the
        reference backend is selected; otherwise NumPy, with a
        :class:`CompiledPathWarning` once per potential class and parameters.
    """
    from . import _kernels as kernels

    if kernels._compiled():
        field = _compiled_path(potential)
        if field is not None:
            return field(x, edges)
    return _reference_field(potential, x, edges)


def grid_field(potential: PairPotential, x: np.ndarray, *, around: int | None = None):
    """The field of :func:`swarm_control` over the s-disk graph of ``x`` without an edge list,
    in the caller's order, or None where there is no such path.

    The aggregation potential's (eq. 4.6), or any potential whose compiled gain compiles
    and agrees with :meth:`~PairPotential.gain` (the kernel rebuilt with it,
    :func:`distswarm._kernels.custom_cells`), on the compiled backend: the agents sorted
    into cells, one kernel, the result back in the caller's order
    (:func:`distswarm._kernels.ordered_field`); None for the reference backend, a
    potential without a compiled gain (its field goes over edges), agents spread too far
    for a grid, or a user's gain on a hashed grid or below :data:`CUSTOM_CELLS_MIN`
    agents.
    ``around``: also the neighbours of that agent, ``(u, neighbours)`` (see
    :func:`~distswarm._kernels.ordered_field`). The scratch arrays are kept for the
    next call, one set per thread (about 80 bytes an agent of the largest swarm the
    thread has seen).
    """
    from . import _kernels as kernels

    if not kernels._compiled() or _compiled_path(potential) is None:
        return None
    work = getattr(_GRID_WORK, "work", None)
    if work is None:
        work = _GRID_WORK.work = {}
    fn = type(potential).compiled_gain
    p = tuple(float(v) for v in potential.gain_parameters())
    gain = None
    if not isinstance(fn, str):  # a user's gain: the cell kernel built with it
        if x.shape[0] < CUSTOM_CELLS_MIN:
            return None
        kernel = _CELLS.get(fn)
        if kernel is None:
            kernel = _CELLS[fn] = kernels.custom_cells(_GAINS[fn])
        gain = (kernel, p)
    s = float(potential.cutoff)
    return kernels.ordered_field(x, s, p[0], work, around=around, gain=gain)


def segment_kernel(potential: PairPotential):
    """``(kernel, p)``: the continuous runner's compiled segment integrator
    (:func:`distswarm._kernels.custom_ode`) with this potential's gain and its parameters,
    or None where its field has no compiled path (the reference backend, a gain that
    does not compile or disagrees with :meth:`~PairPotential.gain`: then with
    :func:`swarm_control`'s warning)."""
    from . import _kernels as kernels

    if not kernels._compiled() or _compiled_path(potential) is None:
        return None
    fn = type(potential).compiled_gain
    p = tuple(float(v) for v in potential.gain_parameters())
    if isinstance(fn, str):  # "aggregation": the kernels' own, cached on disk
        return kernels._ode_run, p
    kernel = _SEGMENTS.get(fn)
    if kernel is None:
        kernel = _SEGMENTS[fn] = kernels.custom_ode(_GAINS[fn])
    return kernel, p


def swarm_hessian(potential: PairPotential, x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Hessian of ``Φ(x) = Σ_k φ(‖z_k‖)`` over fixed edges, dense, shape (2n, 2n).

    Coordinates are ordered ``(x_0, y_0, x_1, y_1, …)``. Edge k = (i, j) with
    ``z = x_i − x_j``, ``d = ‖z‖``, ``ẑ = z/d`` adds the block
    ``M_k = φ''(d) ẑẑᵀ + (φ'(d)/d)(I − ẑẑᵀ)`` at (i, i) and (j, j) and ``−M_k`` at
    (i, j) and (j, i). The Jacobian of :func:`swarm_control` is ``−H``; at a
    zero-potential equilibrium of the aggregation potential ``H = A(x)ᵀA(x)``
    (the normalized rigidity matrix of eq. 4.15). Meant for small n (dense).

    Parameters
    ----------
    potential : PairPotential
        The pair potential ``φ``.
    x : ndarray, shape (n, 2)
        Positions (trusted: not validated).
    edges : ndarray, shape (m, 2)
        The fixed edge list (trusted).

    Returns
    -------
    ndarray, shape (2n, 2n)
        The symmetric Hessian ``H``.

    Raises
    ------
    CoincidentAgentsError
        If an edge has zero length.
    NotImplementedError
        If the potential does not define :meth:`~PairPotential.second_derivative`
        (and there is at least one edge).
    """
    n = x.shape[0]
    H = np.zeros((n, 2, n, 2))
    if edges.shape[0]:
        z, d = edge_lengths(x, edges)
        zh = z / d[:, None]
        P = np.einsum("ka,kb->kab", zh, zh)
        M = potential.second_derivative(d)[:, None, None] * P + potential.gain(d)[:, None, None] * (
            np.eye(2) - P
        )
        i, j = edges[:, 0], edges[:, 1]
        np.add.at(H, (i, slice(None), i), M)
        np.add.at(H, (j, slice(None), j), M)
        np.add.at(H, (i, slice(None), j), -M)
        np.add.at(H, (j, slice(None), i), -M)
    return H.reshape(2 * n, 2 * n)


def agent_control(potential: PairPotential, relative_positions) -> np.ndarray:
    """Control of one agent from the relative positions it senses (thesis eq. 4.6).

    Parameters
    ----------
    potential : PairPotential
        The pair potential ``φ``; its cutoff is the sensor's range.
    relative_positions : array_like, shape (k, 2)
        ``x_j − x_i`` for the agents the sensor returns. Only those within the
        potential's cutoff act (the sensor's range); no identities, no global
        position, no communication (thesis §4.2.1).

    Returns
    -------
    ndarray, shape (2,)
        ``u_i = Σ_j k(‖x_j − x_i‖)(x_j − x_i)``.

    Raises
    ------
    CoincidentAgentsError
        If a sensed neighbour is at distance 0 (the direction to it is undefined).
    """
    rel = np.asarray(relative_positions, dtype=np.float64).reshape(-1, 2)
    d = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    sensed = d <= potential.cutoff
    rel, d = rel[sensed], d[sensed]
    if d.size and not d.min() > 0.0:
        raise CoincidentAgentsError(
            "a sensed neighbour is at distance 0: the direction to it is undefined "
            "(thesis eq. 4.12)"
        )
    return (potential.gain(d)[:, None] * rel).sum(axis=0)


def edge_energy(potential: PairPotential, x: np.ndarray, edges: np.ndarray) -> float:
    """Total potential over the given edges, ``Σ_k φ(‖z_k‖)`` (thesis eq. 4.8).

    Parameters
    ----------
    potential : PairPotential
        The pair potential ``φ``.
    x : ndarray, shape (n, 2)
        Positions (trusted: not validated).
    edges : ndarray, shape (m, 2)
        Edge list (trusted); each edge counts once per row.

    Returns
    -------
    float
        The sum; 0.0 with no edges.
    """
    if edges.shape[0] == 0:
        return 0.0
    z = x[edges[:, 0]] - x[edges[:, 1]]
    return float(potential.energy(np.sqrt(np.einsum("ij,ij->i", z, z))).sum())


def saturated_energy(potential: PairPotential, x: np.ndarray, edges: np.ndarray) -> float:
    """Continuous total potential over **all** pairs (reading notes on Lemma 2).

    Each pair contributes ``φ(d)`` when ``d <= cutoff`` and ``φ(cutoff)``
    beyond, so the sum is continuous when edges switch and the protocol is its
    (almost everywhere) gradient flow. ``edges`` must be the pairs within the
    cutoff; the far pairs are counted, not enumerated: O(m).

    Parameters
    ----------
    potential : PairPotential
        The pair potential ``φ``.
    x : ndarray, shape (n, 2)
        Positions (trusted: not validated).
    edges : ndarray, shape (m, 2)
        Every pair within the cutoff, each once (trusted); the other
        ``n(n − 1)/2 − m`` pairs count ``φ(cutoff)`` each.

    Returns
    -------
    float
        :func:`edge_energy` over ``edges`` plus ``φ(cutoff)`` per far pair.
    """
    n = x.shape[0]
    far = n * (n - 1) // 2 - edges.shape[0]
    return edge_energy(potential, x, edges) + far * float(potential.energy(potential.cutoff))
