"""Collision avoidance for unicycles (thesis Ch. 3): the collision cone and its headings."""

from .cone import (
    ClosestApproach,
    closest_approach,
    collision_cone,
    collision_headings,
    heading_collides,
    in_collision_cone,
)

__all__ = [
    "ClosestApproach",
    "closest_approach",
    "collision_cone",
    "collision_headings",
    "heading_collides",
    "in_collision_cone",
]
