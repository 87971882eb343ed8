"""distswarm: distance-based behaviours for robot swarms.

Implements P. Pierpaoli, *Distance-Based Behaviors for Low-Complexity Control
in Multiagent Robotics* (PhD thesis, 2017). Positions are ``(n, 2)`` arrays,
one row per agent. Plotting lives in :mod:`distswarm.viz` only, which this
package does not import.
"""

from ._version import __version__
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
    run_localization,
    viterbi,
)
from .potentials import DistancePotential, PairPotential
from .sim import (
    DisconnectedStartWarning,
    Event,
    EventKind,
    SimulationResult,
    Status,
    StepSizeWarning,
    load,
    simulate,
)
from .sim.large import LargeRunResult, load_large, simulate_large, uniform_start

__all__ = [
    "Aggregation",
    "Behavior",
    "CoincidentAgentsError",
    "CollisionModel",
    "DenseGraphError",
    "DisconnectedStartWarning",
    "DistancePotential",
    "DistswarmError",
    "Event",
    "EventKind",
    "HMMFilter",
    "LargeRunResult",
    "PairPotential",
    "ParameterError",
    "ProximityGraph",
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
