"""The attack of thesis §3.3: the switching guard set, the approaching and forcing MPCs."""

from .guard import guard_bearing, guard_pose, guard_residual, guard_set, to_global, to_relative
from .mpc import ApproachMPC, ForcingMPC, MPCStep, check_weight
from .pursuer import HijackingPursuer, heading_gap
from .run import HIJACK_DEFAULTS, approach_target, hijack_metrics, run_hijack

__all__ = [
    "HIJACK_DEFAULTS",
    "ApproachMPC",
    "ForcingMPC",
    "HijackingPursuer",
    "MPCStep",
    "approach_target",
    "check_weight",
    "guard_bearing",
    "guard_pose",
    "guard_residual",
    "guard_set",
    "heading_gap",
    "hijack_metrics",
    "run_hijack",
    "to_global",
    "to_relative",
]
