"""distswarm: distance-based behaviours for robot swarms.

Implements P. Pierpaoli, *Distance-Based Behaviors for Low-Complexity Control
in Multiagent Robotics* (PhD thesis, 2017). Positions are ``(n, 2)`` arrays,
one row per agent. Plotting lives in :mod:`distswarm.viz` only, which this
package does not import.
"""

from typing import TYPE_CHECKING as _TYPE_CHECKING

from ._version import __version__

# The public core: the systems, their parameters, the runs, the files, the graph
# essentials and the errors. They load on first use (PEP 562), so that ``import
# distswarm`` and ``distswarm --help`` do not pull in NumPy, SciPy, Numba or the rest.
# Everything else lives in the subpackages, as namespaces (``ds.graphs.laplacian``,
# ``ds.localization.HMMFilter``, ``ds.viz.plot_recorded``), loaded on first use too.
_LAZY = {
    "Aggregation": ".behaviors",
    "Behavior": ".behaviors",
    "LeaderFollower": ".behaviors",
    "DistancePotential": ".potentials",
    "PairPotential": ".potentials",
    "AggregationParams": ".params",
    "LeaderFollowerParams": ".params",
    "LocalizationParams": ".params",
    "HijackParams": ".params",
    "EncounterParams": ".params",
    "LargeSwarmParams": ".params",
    "simulate": ".sim",
    "simulate_large": ".sim.large",
    "run_localization": ".sim.localization",
    "run_hijack": ".sim.hijack",
    "run_encounter": ".sim.encounters",
    "load": ".sim.files",
    "RecordedRun": ".records",
    "SimulationResult": ".sim",
    "Status": ".sim",
    "proximity_graph": ".graphs",
    "is_connected": ".graphs",
    "is_infinitesimally_rigid": ".graphs",
    "rigidity_matrix": ".graphs",
    "random_connected": ".initial",
    "lattice": ".initial",
    "DistswarmError": ".errors",
    "ParameterError": ".errors",
}

# Names the top level held in 0.1.0: still there, with a DeprecationWarning naming
# their home (they go in 0.3).
_MOVED = {
    "collision_headings": "distswarm.avoidance",
    "CoincidentAgentsError": "distswarm.errors",
    "SimulationError": "distswarm.errors",
    "ProximityGraph": "distswarm.graphs",
    "algebraic_connectivity": "distswarm.graphs",
    "connected_components": "distswarm.graphs",
    "edge_laplacian": "distswarm.graphs",
    "incidence_matrix": "distswarm.graphs",
    "is_generically_rigid": "distswarm.graphs",
    "is_laman": "distswarm.graphs",
    "is_minimally_rigid": "distswarm.graphs",
    "laplacian": "distswarm.graphs",
    "normalized_rigidity_matrix": "distswarm.graphs",
    "numerical_rank": "distswarm.graphs",
    "pebble_game": "distswarm.graphs",
    "rigidity_rank": "distswarm.graphs",
    "triangle_composition": "distswarm.graphs",
    "weighted_laplacian": "distswarm.graphs",
    "as_positions": "distswarm.initial",
    "DenseGraphError": "distswarm.kernels",
    "use_backend": "distswarm.kernels",
    "CollisionModel": "distswarm.localization",
    "HMMFilter": "distswarm.localization",
    "forward_backward": "distswarm.localization",
    "forward_filter": "distswarm.localization",
    "viterbi": "distswarm.localization",
    "DisconnectedStartWarning": "distswarm.sim",
    "StepSizeWarning": "distswarm.sim",
    "Event": "distswarm.sim",
    "EventKind": "distswarm.sim",
    "LargeRunResult": "distswarm.sim",
    "load_large": "distswarm.sim",
    "uniform_start": "distswarm.sim.large",
}

if _TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .behaviors import Aggregation, Behavior, LeaderFollower
    from .errors import DistswarmError, ParameterError
    from .graphs import is_connected, is_infinitesimally_rigid, proximity_graph, rigidity_matrix
    from .initial import lattice, random_connected
    from .params import (
        AggregationParams,
        EncounterParams,
        HijackParams,
        LargeSwarmParams,
        LeaderFollowerParams,
        LocalizationParams,
    )
    from .potentials import DistancePotential, PairPotential
    from .records import RecordedRun
    from .sim import SimulationResult, Status, simulate
    from .sim.encounters import run_encounter
    from .sim.files import load
    from .sim.hijack import run_hijack
    from .sim.large import simulate_large
    from .sim.localization import run_localization


def __getattr__(name: str):
    from importlib import import_module
    from importlib.util import find_spec

    module = _LAZY.get(name)
    if module is None and name in _MOVED:
        import warnings

        warnings.warn(
            f"distswarm.{name} moved to {_MOVED[name]}.{name} (the top level keeps a small "
            "core); the old name goes in 0.3",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(import_module(_MOVED[name]), name)
    if module is None:
        if name.startswith("_") or find_spec(f"{__name__}.{name}") is None:
            raise AttributeError(f"module 'distswarm' has no attribute {name!r}")
        return import_module(f".{name}", __name__)  # a subpackage: distswarm.viz, ...
    value = getattr(import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted([*globals(), *_LAZY])


__all__ = [
    "Aggregation",
    "AggregationParams",
    "Behavior",
    "DistancePotential",
    "DistswarmError",
    "EncounterParams",
    "HijackParams",
    "LargeSwarmParams",
    "LeaderFollower",
    "LeaderFollowerParams",
    "LocalizationParams",
    "PairPotential",
    "ParameterError",
    "RecordedRun",
    "SimulationResult",
    "Status",
    "__version__",
    "is_connected",
    "is_infinitesimally_rigid",
    "lattice",
    "load",
    "proximity_graph",
    "random_connected",
    "rigidity_matrix",
    "run_encounter",
    "run_hijack",
    "run_localization",
    "simulate",
    "simulate_large",
]
