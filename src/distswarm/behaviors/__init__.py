"""Distance-based behaviours built on :mod:`distswarm.potentials`."""

from .aggregation import Aggregation, Behavior
from .leader import (
    LEADER_MODES,
    LEADER_RULES,
    LeaderFollower,
    Ramp,
    Reference,
    Step,
    Waypoints,
    choose_leader,
    controllability,
    controllable_subspace,
    kalman_rank,
    linearize,
    symmetric_controllable_rank,
)

__all__ = [
    "LEADER_MODES",
    "LEADER_RULES",
    "Aggregation",
    "Behavior",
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
    "symmetric_controllable_rank",
]
