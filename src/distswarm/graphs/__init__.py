"""Graphs over swarms: s-disk proximity graphs, incidence and Laplacian
matrices, connectivity, and rigidity (thesis §4.1)."""

from .connectivity import algebraic_connectivity, connected_components, is_connected
from .matrices import edge_laplacian, incidence_matrix, laplacian, weighted_laplacian
from .proximity import ProximityGraph, proximity_edges, proximity_graph
from .rigidity import (
    PebbleGameResult,
    RankResult,
    edge_vectors,
    is_generically_rigid,
    is_infinitesimally_rigid,
    is_laman,
    is_minimally_rigid,
    normalized_rigidity_matrix,
    numerical_rank,
    pebble_game,
    rigidity_matrix,
    rigidity_rank,
    triangle_composition,
)

__all__ = [
    "PebbleGameResult",
    "ProximityGraph",
    "RankResult",
    "algebraic_connectivity",
    "connected_components",
    "edge_laplacian",
    "edge_vectors",
    "incidence_matrix",
    "is_connected",
    "is_generically_rigid",
    "is_infinitesimally_rigid",
    "is_laman",
    "is_minimally_rigid",
    "laplacian",
    "normalized_rigidity_matrix",
    "numerical_rank",
    "pebble_game",
    "proximity_edges",
    "proximity_graph",
    "rigidity_matrix",
    "rigidity_rank",
    "triangle_composition",
    "weighted_laplacian",
]
