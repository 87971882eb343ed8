"""Summary metrics of a recorded run (JSON-ready scalars)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..graphs.connectivity import algebraic_connectivity
from ..graphs.rigidity import rigidity_rank
from .result import SimulationResult

__all__ = ["run_metrics"]


def run_metrics(result: SimulationResult, *, rigidity: bool = True) -> dict:
    """Scalars describing a run.

    Keys: ``final_potential`` (eq. 4.8 at the end), ``final_continuous_potential``,
    ``min_distance`` (over all pairs and records), ``centroid_drift`` (largest
    distance of the centroid from its start), ``connected`` (at every record),
    ``connected_final``, ``edges`` (final m), ``two_n_minus_3``,
    ``algebraic_connectivity`` (final λ₂), ``rigidity_rank`` (final rank R(x)),
    ``final_time``, ``final_max_speed``, ``records``, ``events`` (count per kind),
    ``edge_switches`` (edges born + lost), ``connectivity_losses``.
    """
    x = result.final_positions
    e = result.final_edges
    n = result.n
    events = Counter(ev.kind.value for ev in result.events)
    out = {
        "n": n,
        "final_potential": float(result.potential[-1]),
        "final_continuous_potential": float(result.continuous_potential[-1]),
        "min_distance": float(result.min_distance.min()),
        "centroid_drift": float(np.linalg.norm(result.centroid - result.centroid[0], axis=1).max()),
        "connected": bool(result.connected.all()),
        "connected_final": bool(result.connected[-1]),
        "edges": int(e.shape[0]),
        "two_n_minus_3": 2 * n - 3,
        "final_time": float(result.times[-1]),
        "final_max_speed": float(result.max_speed[-1]),
        "records": int(result.times.size),
        "events": dict(events),
        "edge_switches": events["edge_born"] + events["edge_lost"],
        "connectivity_losses": events["connectivity_lost"],
    }
    if rigidity and n <= 2000:
        out["algebraic_connectivity"] = algebraic_connectivity(n, e)
        out["rigidity_rank"] = rigidity_rank(x, e).rank if e.shape[0] else 0
    return out
