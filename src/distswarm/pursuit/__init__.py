"""The attack of thesis §3.3: the switching guard set, the approaching and forcing MPCs."""

from .._compat import moved
from .guard import (
    approach_target,
    guard_bearing,
    guard_pose,
    guard_residual,
    guard_set,
    to_global,
    to_relative,
)
from .mpc import ApproachMPC, ForcingMPC, MPCStep, check_weight
from .pursuer import HijackingPursuer, heading_gap

__all__ = [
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
    "to_global",
    "to_relative",
]


_MOVED = {
    "HIJACK_DEFAULTS": "distswarm.sim.hijack",
    "hijack_metrics": "distswarm.sim.hijack",
    "run_hijack": "distswarm.sim.hijack",
}

__getattr__ = moved(__name__, _MOVED)  # the old names, with a DeprecationWarning
