"""Initial conditions: random connected swarms, lattices, user arrays.

The thesis' "random initial conditions" (§4.4) presuppose a connected s-disk
graph; :func:`random_connected` guarantees one by construction.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ._validate import check_int, check_positions, check_positive, check_radii, check_rng
from .errors import CoincidentAgentsError, ParameterError

__all__ = ["as_positions", "lattice", "random_connected"]


def random_connected(
    n,
    *,
    r,
    s,
    rng: np.random.Generator,
    min_separation: float | None = None,
    min_link: float | None = None,
    max_link: float | None = None,
    max_tries: int = 10_000,
) -> np.ndarray:
    """Random positions whose s-disk graph is connected.

    Agents are added one at a time: each new agent is placed at a uniformly
    random direction and a distance uniform in ``[min_link, max_link]``
    from a uniformly chosen earlier agent, and the draw is rejected when it
    lands closer than ``min_separation`` to any agent. The link to its parent
    keeps the graph connected; the swarm is then centred on the origin.

    Parameters
    ----------
    n : int
        Number of agents, >= 2.
    r, s : float, keyword-only
        Desired distance and sensing radius, ``0 < r < s``.
    rng : numpy.random.Generator, int, numpy.random.SeedSequence or None, keyword-only
        Source of every draw (the parents, distances and directions): a Generator
        is used as it is, an int seed or a SeedSequence seeds a fresh one, None is
        fresh entropy (not reproducible).
    min_separation : float, optional
        Smallest distance between any two agents; default ``0.2 r``.
    min_link : float, optional
        Smallest parent distance; default ``max(min_separation, 0.5 s)``, which
        spreads the swarm out like a random tree of links.
    max_link : float, optional
        Largest parent distance, ``<= s``; default ``s``.
    max_tries : int
        Rejections allowed per agent before giving up.

    Returns
    -------
    ndarray, shape (n, 2)
        The positions, centred on the origin (mean zero), every pair at least
        ``min_separation`` apart and the s-disk graph connected.

    Raises
    ------
    ParameterError
        For an invalid argument, or when an agent cannot be placed within
        ``max_tries`` draws.

    Examples
    --------
    >>> import numpy as np, distswarm as ds
    >>> x = ds.random_connected(10, r=1.0, s=1.5, rng=np.random.default_rng(0))
    >>> x.shape
    (10, 2)
    >>> ds.is_connected(10, ds.proximity_graph(x, 1.5).edges)
    True
    """
    n = check_int("n", n, minimum=2)
    r, s = check_radii(r, s)
    rng = check_rng(rng)
    lo = 0.2 * r if min_separation is None else check_positive("min_separation", min_separation)
    hi = s if max_link is None else check_positive("max_link", max_link)
    if hi > s:
        raise ParameterError(f"max_link must be <= s={s!r}, got max_link={hi!r}")
    link_lo = max(lo, 0.5 * s) if min_link is None else check_positive("min_link", min_link)
    if not lo < hi:
        raise ParameterError(f"min_separation must be < max_link={hi!r}, got min_separation={lo!r}")
    if not link_lo <= hi:
        raise ParameterError(f"min_link must be <= max_link={hi!r}, got min_link={link_lo!r}")
    x = np.zeros((n, 2))
    for k in range(1, n):
        for _ in range(max_tries):
            parent = x[rng.integers(k)]
            rho = rng.uniform(link_lo, hi)
            th = rng.uniform(-np.pi, np.pi)
            cand = parent + rho * np.array([np.cos(th), np.sin(th)])
            if np.min(np.linalg.norm(x[:k] - cand, axis=1)) >= lo:
                x[k] = cand
                break
        else:
            raise ParameterError(
                f"could not place agent {k} at separation >= min_separation={lo!r} "
                f"after max_tries={max_tries} draws"
            )
    return x - x.mean(axis=0)


def lattice(n, *, spacing, kind: str = "triangular") -> np.ndarray:
    """The first ``n`` sites of a lattice, filled row by row in a near-square patch.

    Parameters
    ----------
    n : int
        Number of agents, >= 1.
    spacing : float, keyword-only
        Nearest-neighbour distance, > 0.
    kind : {"triangular", "square"}, keyword-only
        A triangular lattice is the α-lattice of equal-distance neighbours
        (thesis §4.2.3).

    Returns
    -------
    ndarray, shape (n, 2)
        The sites, ``ceil(√n)`` to a row, centred on the origin (mean zero).

    Examples
    --------
    >>> import distswarm as ds
    >>> ds.lattice(4, spacing=1.0, kind="square")
    array([[-0.5, -0.5],
           [ 0.5, -0.5],
           [-0.5,  0.5],
           [ 0.5,  0.5]])
    """
    n = check_int("n", n, minimum=1)
    a = check_positive("spacing", spacing)
    if kind not in ("triangular", "square"):
        raise ParameterError(f"kind must be 'triangular' or 'square', got kind={kind!r}")
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    row, col = divmod(k, cols)
    if kind == "square":
        x = np.stack([col * a, row * a], axis=1).astype(float)
    else:
        x = np.stack([(col + 0.5 * (row % 2)) * a, row * a * np.sqrt(3) / 2], axis=1)
    return x - x.mean(axis=0)


def as_positions(x, *, name: str = "x0", min_agents: int = 2) -> np.ndarray:
    """Validate a user-given initial configuration.

    Returns a fresh ``(n, 2)`` float64 array; raises :class:`ParameterError`
    for a wrong shape (e.g. agents as columns), too few agents or a non-finite
    value, and :class:`CoincidentAgentsError` when two agents share a position.

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Positions, one row per agent.
    name : str, keyword-only
        The name the error messages give ``x``; default ``"x0"``.
    min_agents : int, keyword-only
        Fewest agents accepted; default 2.

    Returns
    -------
    ndarray, shape (n, 2)
        A C-contiguous float64 copy of ``x``.

    Raises
    ------
    ParameterError
        For a wrong shape, fewer than ``min_agents`` rows or a non-finite value.
    CoincidentAgentsError
        When two agents share a position.
    """
    x = check_positions(x, name=name, min_agents=min_agents).copy()
    same = cKDTree(x).query_pairs(0.0, output_type="ndarray")
    if same.shape[0]:
        i, j = sorted(int(v) for v in same[0])
        raise CoincidentAgentsError(
            f"{name} has coincident agents {i} and {j} at {x[i].tolist()}: the direction "
            "between them is undefined (thesis eq. 4.12)",
            i,
            j,
        )
    return x
