"""Compiled neighbour search and pair interactions: a cell list in Numba.

The s-disk graph (thesis §4.1.1) and the pair-potential field (eq. 4.6) are the
hot loop of every distance-based behaviour. This module does both in O(n + m)
time and memory with a uniform grid of cells of side ``s``: agents within ``s``
of each other lie in the same or adjacent cells, so each agent looks at its 3 × 3
block of cells only.

* The grid is a counting sort of the agents by cell (no per-cell lists), in a
  dense table when the bounding box has at most ``2n + 64`` cells and in a hash
  table of ``2^k >= 2n`` buckets otherwise, so clusters far apart and empty space
  cost no memory. Buckets that collide only add candidates (every candidate's
  distance is checked), never lose a pair.
* :func:`cell_edges` returns exactly the edges of :func:`scipy.spatial.cKDTree`'s
  ``query_pairs`` (``i < j``, sorted), after counting them: a graph too dense for
  ``max_edges`` is refused with the count and the memory it would need, never
  truncated.
* :func:`cell_field` is the aggregation field ``u_i = −Σ_j (d_ij − r)/d_ij (x_i −
  x_j)`` (eq. 4.6) over given edges; :func:`fused_field` computes it straight from
  the grid (no edge list), with per-agent degree, energy and closest neighbour.
* :class:`CellSwarm` is the large-swarm runner's state
  (:func:`distswarm.sim.large.simulate_large`): coordinates kept in cell order,
  re-sorted and advanced by an Euler step ``x + dt·u`` (eq. 1.2) in two passes
  and one vectorised kernel (AVX2 here) per step.

The NumPy/SciPy implementations in :mod:`distswarm.graphs.proximity` and
:mod:`distswarm.potentials` are the reference: the tests hold these kernels equal
to them. :func:`use_backend` switches every caller between the two.

The package: :mod:`._core` (the switches, the serial/parallel kernel wrapper,
the constants), :mod:`._compiled` (every Numba kernel, in one file so that
Numba's disk cache never loads a stale build of a kernel that inlines
another), :mod:`.grid` (the counting sort by cell, the edges, the density
check), :mod:`.fields` (the fields over edges and over the grid, a custom
gain's field), :mod:`.swarm` (:class:`CellSwarm`).
It imports nothing of distswarm above :mod:`distswarm.errors` and
:mod:`distswarm._validate`.
"""

from ._compiled import (
    _CAP,
    _bounds,
    _cells,
    _component_total,
    _edge_field,
    _edge_lengths,
    _in_sorted,
    _ode_run,
    _ode_terms,
    distance_energy,
    distance_gain,
)
from ._core import (
    _BACKEND,
    _PARALLEL,
    BACKENDS,
    CELL_MARGIN,
    DEFAULT_MAX_EDGES,
    MAX_CELL_SPAN,
    PAIRS_MAX,
    PARALLEL_MIN,
    PARALLEL_MODES,
    DenseGraphError,
    GridSpanError,
    _compiled,
    _Kernel,
    backend,
    kernel_threads,
    limit_blas,
    nb,
    use_backend,
    use_parallel,
)
from .fields import cell_field, custom_cells, custom_field, custom_ode, fused_field, zero_edge
from .grid import CellGrid, build_grid, cell_edges, check_density
from .swarm import CellSwarm, _every_kernel_call, ordered_field

__all__ = [
    "BACKENDS",
    "CELL_MARGIN",
    "DEFAULT_MAX_EDGES",
    "MAX_CELL_SPAN",
    "PAIRS_MAX",
    "PARALLEL_MIN",
    "PARALLEL_MODES",
    "CellGrid",
    "CellSwarm",
    "DenseGraphError",
    "GridSpanError",
    "backend",
    "build_grid",
    "cell_edges",
    "cell_field",
    "check_density",
    "custom_cells",
    "custom_field",
    "distance_energy",
    "distance_gain",
    "fused_field",
    "kernel_threads",
    "limit_blas",
    "ordered_field",
    "use_backend",
    "use_parallel",
]
