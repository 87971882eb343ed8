"""Self-localization from collision measurements (thesis Ch. 6)."""

from .hmm import HMMFilter, check_transition, forward_backward, forward_filter, pmap, viterbi
from .model import (
    THESIS_WIDTHS,
    CircularTrack,
    CollisionModel,
    MicroscopicRun,
    simulate_microscopic,
    track_transition,
)
from .run import (
    CollisionLocalizer,
    LocalizationResult,
    circular_error,
    load_localization,
    localization_metrics,
    run_localization,
)

__all__ = [
    "THESIS_WIDTHS",
    "CircularTrack",
    "CollisionLocalizer",
    "CollisionModel",
    "HMMFilter",
    "LocalizationResult",
    "MicroscopicRun",
    "check_transition",
    "circular_error",
    "forward_backward",
    "forward_filter",
    "load_localization",
    "localization_metrics",
    "pmap",
    "run_localization",
    "simulate_microscopic",
    "track_transition",
    "viterbi",
]
