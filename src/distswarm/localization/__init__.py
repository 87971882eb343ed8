"""Self-localization from collision measurements (thesis Ch. 6)."""

from .hmm import HMMFilter, check_transition, forward_backward, forward_filter, pmap, viterbi
from .localizer import CollisionLocalizer, circular_error
from .model import (
    THESIS_WIDTHS,
    CircularTrack,
    CollisionModel,
    MicroscopicRun,
    simulate_microscopic,
    track_transition,
)

__all__ = [
    "THESIS_WIDTHS",
    "CircularTrack",
    "CollisionLocalizer",
    "CollisionModel",
    "HMMFilter",
    "MicroscopicRun",
    "check_transition",
    "circular_error",
    "forward_backward",
    "forward_filter",
    "pmap",
    "simulate_microscopic",
    "track_transition",
    "viterbi",
]


_MOVED = {
    "LocalizationResult": "distswarm.sim.localization",
    "load_localization": "distswarm.sim.localization",
    "localization_metrics": "distswarm.sim.localization",
    "run_localization": "distswarm.sim.localization",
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
