"""The compiled engine's switches: which backend runs, which build of each kernel, how
many threads. The kernels themselves are private (:mod:`distswarm._kernels`): they
import nothing of distswarm above :mod:`distswarm.errors` and :mod:`distswarm._validate`.

``use_backend("reference")`` runs the NumPy/SciPy reference everywhere in a ``with``
block (``DISTSWARM_BACKEND`` sets the default); ``use_parallel`` picks the serial or
parallel build; ``kernel_threads(n)`` and ``limit_blas(n)`` bound the threads.
"""

from ._compat import moved
from ._kernels import (
    BACKENDS,
    PARALLEL_MIN,
    PARALLEL_MODES,
    DenseGraphError,
    GridSpanError,
    backend,
    kernel_threads,
    limit_blas,
    use_backend,
    use_parallel,
)

__all__ = [
    "BACKENDS",
    "PARALLEL_MIN",
    "PARALLEL_MODES",
    "DenseGraphError",
    "GridSpanError",
    "backend",
    "kernel_threads",
    "limit_blas",
    "use_backend",
    "use_parallel",
]

# the kernels 0.1.0 had here: now private, with a DeprecationWarning
__getattr__ = moved(
    __name__,
    {
        k: "distswarm._kernels"
        for k in (
            "CELL_MARGIN",
            "MAX_CELL_SPAN",
            "DEFAULT_MAX_EDGES",
            "CellGrid",
            "CellSwarm",
            "build_grid",
            "cell_edges",
            "cell_field",
            "check_density",
            "custom_field",
            "fused_field",
        )
    },
)
