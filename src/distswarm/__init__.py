"""distswarm: distance-based behaviours for robot swarms.

Implements P. Pierpaoli, *Distance-Based Behaviors for Low-Complexity Control
in Multiagent Robotics* (PhD thesis, 2017). Positions are ``(n, 2)`` arrays,
one row per agent. Plotting lives in :mod:`distswarm.viz` only, which this
package does not import.
"""

from typing import TYPE_CHECKING

from ._version import __version__

# The names below load on first use (PEP 562), so that ``import distswarm`` and
# ``distswarm --help`` do not pull in NumPy, SciPy, Numba or the rest.
_LAZY = {
    "collision_headings": ".avoidance",
    "Aggregation": ".behaviors",
    "Behavior": ".behaviors",
    "CoincidentAgentsError": ".errors",
    "DistswarmError": ".errors",
    "ParameterError": ".errors",
    "SimulationError": ".errors",
    "ProximityGraph": ".graphs",
    "algebraic_connectivity": ".graphs",
    "connected_components": ".graphs",
    "edge_laplacian": ".graphs",
    "incidence_matrix": ".graphs",
    "is_connected": ".graphs",
    "is_generically_rigid": ".graphs",
    "is_infinitesimally_rigid": ".graphs",
    "is_laman": ".graphs",
    "is_minimally_rigid": ".graphs",
    "laplacian": ".graphs",
    "normalized_rigidity_matrix": ".graphs",
    "numerical_rank": ".graphs",
    "pebble_game": ".graphs",
    "proximity_graph": ".graphs",
    "rigidity_matrix": ".graphs",
    "rigidity_rank": ".graphs",
    "triangle_composition": ".graphs",
    "weighted_laplacian": ".graphs",
    "as_positions": ".initial",
    "lattice": ".initial",
    "random_connected": ".initial",
    "DenseGraphError": ".kernels",
    "use_backend": ".kernels",
    "CollisionModel": ".localization",
    "HMMFilter": ".localization",
    "forward_backward": ".localization",
    "forward_filter": ".localization",
    "run_localization": ".sim.localization",
    "viterbi": ".localization",
    "AggregationParams": ".params",
    "EncounterParams": ".params",
    "HijackParams": ".params",
    "LargeSwarmParams": ".params",
    "LeaderFollowerParams": ".params",
    "LocalizationParams": ".params",
    "DistancePotential": ".potentials",
    "PairPotential": ".potentials",
    "DisconnectedStartWarning": ".sim",
    "Event": ".sim",
    "EventKind": ".sim",
    "SimulationResult": ".sim",
    "Status": ".sim",
    "StepSizeWarning": ".sim",
    "load": ".sim.files",
    "RecordedRun": ".records",
    "simulate": ".sim",
    "LargeRunResult": ".sim.large",
    "load_large": ".sim.large",
    "simulate_large": ".sim.large",
    "uniform_start": ".sim.large",
}

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .avoidance import collision_headings
    from .behaviors import Aggregation, Behavior
    from .errors import CoincidentAgentsError, DistswarmError, ParameterError, SimulationError
    from .graphs import (
        ProximityGraph,
        algebraic_connectivity,
        connected_components,
        edge_laplacian,
        incidence_matrix,
        is_connected,
        is_generically_rigid,
        is_infinitesimally_rigid,
        is_laman,
        is_minimally_rigid,
        laplacian,
        normalized_rigidity_matrix,
        numerical_rank,
        pebble_game,
        proximity_graph,
        rigidity_matrix,
        rigidity_rank,
        triangle_composition,
        weighted_laplacian,
    )
    from .initial import as_positions, lattice, random_connected
    from .kernels import DenseGraphError, use_backend
    from .localization import (
        CollisionModel,
        HMMFilter,
        forward_backward,
        forward_filter,
        viterbi,
    )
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
    from .sim import (
        DisconnectedStartWarning,
        Event,
        EventKind,
        SimulationResult,
        Status,
        StepSizeWarning,
        simulate,
    )
    from .sim.files import load
    from .sim.large import LargeRunResult, load_large, simulate_large, uniform_start
    from .sim.localization import run_localization


def __getattr__(name: str):
    from importlib import import_module
    from importlib.util import find_spec

    module = _LAZY.get(name)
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
    "CoincidentAgentsError",
    "CollisionModel",
    "DenseGraphError",
    "DisconnectedStartWarning",
    "DistancePotential",
    "DistswarmError",
    "EncounterParams",
    "Event",
    "EventKind",
    "HMMFilter",
    "HijackParams",
    "LargeRunResult",
    "LargeSwarmParams",
    "LeaderFollowerParams",
    "LocalizationParams",
    "PairPotential",
    "ParameterError",
    "ProximityGraph",
    "RecordedRun",
    "SimulationError",
    "SimulationResult",
    "Status",
    "StepSizeWarning",
    "__version__",
    "algebraic_connectivity",
    "as_positions",
    "collision_headings",
    "connected_components",
    "edge_laplacian",
    "forward_backward",
    "forward_filter",
    "incidence_matrix",
    "is_connected",
    "is_generically_rigid",
    "is_infinitesimally_rigid",
    "is_laman",
    "is_minimally_rigid",
    "laplacian",
    "lattice",
    "load",
    "load_large",
    "normalized_rigidity_matrix",
    "numerical_rank",
    "pebble_game",
    "proximity_graph",
    "random_connected",
    "rigidity_matrix",
    "rigidity_rank",
    "run_localization",
    "simulate",
    "simulate_large",
    "triangle_composition",
    "uniform_start",
    "use_backend",
    "viterbi",
    "weighted_laplacian",
]
