"""Input validation shared by every public entry point.

Public functions validate where input enters; inner kernels trust their input.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from .errors import ParameterError

__all__ = [
    "check_edges",
    "check_int",
    "check_positions",
    "check_positive",
    "check_radii",
    "check_rng",
]


def check_positive(name: str, value, *, allow_zero: bool = False, allow_inf: bool = False) -> float:
    """``value`` as a float, checked finite (or +inf if allowed) and > 0 (or >= 0)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(f"{name} must be a real number, got {name}={value!r}")
    v = float(value)
    if not (math.isfinite(v) or (allow_inf and v == math.inf)):
        raise ParameterError(f"{name} must be finite, got {name}={v!r}")
    if allow_zero:
        if v < 0:
            raise ParameterError(f"{name} must be >= 0, got {name}={v!r}")
    elif v <= 0:
        raise ParameterError(f"{name} must be > 0, got {name}={v!r}")
    return v


def check_vector(name: str, v) -> np.ndarray:
    """``v`` as a finite float64 2-vector, or a clear error naming it."""
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be a finite 2-vector, got {name}={v!r}")
    return a


def check_int(name: str, value, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """Return ``value`` as an int after checking its type and bounds."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ParameterError(f"{name} must be an integer, got {name}={value!r}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ParameterError(f"{name} must be >= {minimum}, got {name}={v}")
    if maximum is not None and v > maximum:
        raise ParameterError(f"{name} must be <= {maximum}, got {name}={v}")
    return v


#: A seed is a non-negative int64: what NumPy's generators take and a run file stores.
SEED_MAX = 2**63 - 1


def check_seed(seed) -> int | None:
    """``seed`` (None, or an int in ``[0, 2**63 − 1]``), checked."""
    return None if seed is None else check_int("seed", seed, minimum=0, maximum=SEED_MAX)


def check_radii(r, s) -> tuple[float, float]:
    """Validate the desired distance ``r`` and sensing radius ``s`` (need 0 < r < s)."""
    r = check_positive("r", r)
    s = check_positive("s", s)
    if not s > r:
        raise ParameterError(f"s must be > r, got s={s!r}, r={r!r}")
    return r, s


def check_positions(x, *, name: str = "x", min_agents: int = 1) -> np.ndarray:
    """Return positions as a C-contiguous ``(n, 2)`` float64 array.

    Raises
    ------
    ParameterError
        If the array is not two-dimensional with two columns (agents are rows),
        has fewer than ``min_agents`` rows, or holds a non-finite value.
    """
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        hint = ""
        if arr.ndim == 2 and arr.shape[0] == 2:
            hint = " (agents must be rows: pass x.T?)"
        raise ParameterError(
            f"{name} must have shape (n, 2) with one row per agent, got shape {arr.shape}{hint}"
        )
    if arr.shape[0] < min_agents:
        raise ParameterError(f"{name} must hold at least {min_agents} agents, got n={arr.shape[0]}")
    # a non-finite entry makes the sum non-finite (a sum that overflows is checked in full)
    with np.errstate(over="ignore", invalid="ignore"):
        total = arr.sum()
    if not np.isfinite(total):
        bad = ~np.isfinite(arr)
        if bad.any():
            i, c = np.argwhere(bad)[0]
            raise ParameterError(
                f"{name} must be finite, got {name}[{i}, {c}]={float(arr[i, c])!r}"
            )
    return np.ascontiguousarray(arr)


def check_edges(edges, n: int, *, name: str = "edges") -> np.ndarray:
    """Return edges as an ``(m, 2)`` int64 array of node indices in ``[0, n)``."""
    arr = np.asarray(edges)
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f"{name} must have shape (m, 2), got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        raise ParameterError(f"{name} must hold integer node indices, got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    lo, hi = int(arr.min()), int(arr.max())
    if lo < 0 or hi >= n:
        bad = lo if lo < 0 else hi
        raise ParameterError(f"{name} must index nodes in [0, {n}), got node {bad}")
    loops = arr[:, 0] == arr[:, 1]
    if loops.any():
        k = int(np.flatnonzero(loops)[0])
        raise ParameterError(
            f"{name} must not contain self-loops, got {name}[{k}]={arr[k].tolist()}"
        )
    return arr


def check_rng(rng) -> np.random.Generator:
    """The one randomness convention of distswarm: ``rng`` is a
    :class:`numpy.random.Generator` (used as it is), an int seed in ``[0, 2**63 − 1]``
    or a :class:`numpy.random.SeedSequence` (a fresh ``default_rng`` of it), or None
    (fresh entropy: not reproducible). Anything else is refused."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng)
    if isinstance(rng, Integral) and not isinstance(rng, bool):
        return np.random.default_rng(check_seed(rng))
    raise ParameterError(
        "rng must be a numpy.random.Generator, an int seed or None, got "
        f"{type(rng).__name__} {rng!r}"
    )


def check_type(name: str, value, want: type) -> None:
    """Check a value read from a file against ``int``, ``float``, ``str`` or ``bool``.

    Booleans are not numbers here, and an ``int`` is accepted for a ``float``.
    """
    is_bool = isinstance(value, bool)
    ok = is_bool if want is bool else isinstance(value, want) and not is_bool
    if want is float and isinstance(value, int) and not is_bool:
        ok = True
    if not ok:
        raise ParameterError(f"{name} must be {want.__name__}, got {name}={value!r}")


def read_toml(path, *, what: str = "file") -> dict:
    """Parse a TOML file; a missing or malformed file is a :class:`ParameterError`."""
    import tomllib
    from pathlib import Path

    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{what} not found: {path}")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"{what} {path} is not valid TOML: {err}") from None
