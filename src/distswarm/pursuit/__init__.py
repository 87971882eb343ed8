"""The attack of thesis §3.3: the switching guard set, the approaching and forcing MPCs."""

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


def __getattr__(name):  # the run loops moved to distswarm.sim (layers run one way)
    if name in _MOVED:
        import importlib
        import warnings

        warnings.warn(
            f"{__name__}.{name} moved to {_MOVED[name]}.{name}; the old name goes in 0.3",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
