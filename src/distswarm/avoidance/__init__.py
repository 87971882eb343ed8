"""Collision avoidance for unicycles (thesis Ch. 3): collision cone, headings, deconfliction."""

from .cone import (
    ClosestApproach,
    closest_approach,
    collision_cone,
    collision_headings,
    heading_collides,
    in_collision_cone,
)
from .deconfliction import least_bad_heading, safe_heading, turn_crosses

__all__ = [
    "ClosestApproach",
    "closest_approach",
    "collision_cone",
    "collision_headings",
    "heading_collides",
    "in_collision_cone",
    "least_bad_heading",
    "safe_heading",
    "turn_crosses",
]
