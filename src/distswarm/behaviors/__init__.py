"""Distance-based behaviours built on :mod:`distswarm.potentials`."""

from .aggregation import Aggregation, Behavior

__all__ = ["Aggregation", "Behavior"]
