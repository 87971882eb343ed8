"""Self-localization from collision measurements (thesis Ch. 6)."""

from .._compat import moved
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

__getattr__ = moved(__name__, _MOVED)  # the old names, with a DeprecationWarning
