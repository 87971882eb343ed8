"""Distance-based behaviours built on :mod:`distswarm.potentials`."""

from .aggregation import Aggregation, Behavior
from .consensus import Consensus, ConsensusPotential, FixedGraphConsensus
from .controllability import (
    controllability,
    controllable_subspace,
    kalman_rank,
    linearize,
    symmetric_controllable_rank,
)
from .leader import LEADER_MODES, LEADER_RULES, LeaderFollower, choose_leader
from .references import Ramp, Reference, Step, Waypoints, reference_from_params

__all__ = [
    "LEADER_MODES",
    "LEADER_RULES",
    "Aggregation",
    "Behavior",
    "Consensus",
    "ConsensusPotential",
    "FixedGraphConsensus",
    "LeaderFollower",
    "Ramp",
    "Reference",
    "Step",
    "Waypoints",
    "choose_leader",
    "controllability",
    "controllable_subspace",
    "kalman_rank",
    "linearize",
    "reference_from_params",
    "symmetric_controllable_rank",
]
