"""Summary metrics of a recorded run (JSON-ready scalars)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..graphs.connectivity import algebraic_connectivity
from ..graphs.rigidity import rigidity_rank
from .result import SimulationResult

__all__ = ["leader_metrics", "leader_reference", "leader_series", "run_metrics"]


def run_metrics(result: SimulationResult, *, rigidity: bool = True) -> dict:
    """Scalars describing a run.

    Keys: ``final_potential`` (eq. 4.8 at the end), ``final_continuous_potential``,
    ``min_distance`` (over all pairs and records), ``centroid_drift`` (largest
    distance of the centroid from its start), ``connected`` (at every record),
    ``connected_final``, ``edges`` (final m), ``two_n_minus_3``,
    ``algebraic_connectivity`` (final λ₂), ``rigidity_rank`` (final rank R(x)),
    ``final_time``, ``final_max_speed``, ``records``, ``events`` (count per kind),
    ``edge_switches`` (edges born + lost), ``connectivity_losses``.

    Parameters
    ----------
    result : SimulationResult
        The run.
    rigidity : bool, keyword-only
        Add ``algebraic_connectivity`` and ``rigidity_rank`` (dense: computed
        only when n <= 2000; otherwise, or if False, these keys are absent);
        default True.

    Returns
    -------
    dict
        The keys above and ``n``, JSON-ready.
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
        "edge_switches": result.edge_switches,
        "connectivity_losses": events["connectivity_lost"],
    }
    if rigidity and n <= 2000:
        out["algebraic_connectivity"] = algebraic_connectivity(n, e)
        out["rigidity_rank"] = rigidity_rank(x, e).rank if e.shape[0] else 0
    return out


def leader_series(result: SimulationResult, behavior) -> dict:
    """Per-record leader-follower quantities (thesis §5.3), recomputed from the positions.

    Parameters
    ----------
    result : SimulationResult
        A run of ``behavior``.
    behavior : distswarm.behaviors.LeaderFollower
        The leader-follower behaviour the run was made with (its leader, reference
        and field are evaluated at every record).

    Returns
    -------
    dict of ndarrays, T records
        ``velocities`` (T, n, 2) every agent's velocity from the field;
        ``centroid_velocity`` (T, 2); ``reference_velocity`` (T, 2) ``u_ref(t)``;
        ``leader_velocity`` (T, 2); ``spread`` (T,) ``sqrt(mean_i ‖u_i − ū‖²)``;
        ``reference_displacement`` (T, 2) ``∫₀ᵗ u_ref``; ``psi`` (T,) the loss of
        eq. (5.11) (whatever the mode); ``leader_degree`` (T,) ``|N_ℓ|``.
    """
    from ..graphs.proximity import proximity_edges

    ell, ref = behavior.leader, behavior.reference
    T, n = result.times.size, result.n
    vel = np.empty((T, n, 2))
    psi = np.empty(T)
    deg = np.empty(T, dtype=np.int64)
    for k, (t, x) in enumerate(zip(result.times, result.positions, strict=True)):
        e = proximity_edges(x, behavior.s)
        vel[k] = behavior.field(x, e, float(t))
        psi[k] = behavior._psi(x, e)
        deg[k] = behavior.neighbors(e).size
    cv = vel.mean(axis=1)
    dev = vel - cv[:, None, :]
    return {
        "velocities": vel,
        "centroid_velocity": cv,
        "reference_velocity": np.array([ref.velocity(float(t)) for t in result.times]),
        "reference_displacement": np.array([ref.displacement(float(t)) for t in result.times]),
        "leader_velocity": vel[:, ell],
        "spread": np.sqrt(np.einsum("tij,tij->t", dev, dev) / n),
        "psi": psi,
        "leader_degree": deg,
    }


def leader_metrics(result: SimulationResult, behavior) -> dict:
    """Scalars of a leader-follower run (issue: tracking, spread, connectivity).

    Keys: ``mode``, ``leader``, ``reference_speed`` (‖u_ref‖ at the end),
    ``centroid_speed`` (‖ẋ̂‖ at the end), ``velocity_error`` (‖ẋ̂ − u_ref‖ at the
    end) and ``velocity_error_rms`` (over records), ``displacement_error``
    (‖(x̂(t) − x̂(0)) − ∫u_ref‖ at the end) and its max, ``spread_final`` and
    ``spread_max`` (velocity spread), ``leader_speed_min`` / ``_final``,
    ``psi_min`` / ``psi_max``, ``connected`` (at every record),
    ``time_to_disconnect`` (first connectivity loss, or None), ``broken_edges``
    (the edges lost at that instant, ``[[i, j], …]``), ``broken_at_leader``
    (one of them touches the leader), ``followers_with_leader`` (fraction of
    followers in the leader's component at the end).

    Parameters
    ----------
    result : SimulationResult
        A run of ``behavior``.
    behavior : distswarm.behaviors.LeaderFollower
        The behaviour the run used (its ``leader``, ``mode``, ``reference``).

    Returns
    -------
    dict
        The keys above, plus ``reference`` (``behavior.reference.as_dict()``) and
        ``displacement_error_max``; JSON-ready.
    """
    from ..graphs.connectivity import connected_components
    from .result import EventKind

    s = leader_series(result, behavior)
    ell, n = behavior.leader, result.n
    cv, rv = s["centroid_velocity"], s["reference_velocity"]
    verr = np.linalg.norm(cv - rv, axis=1)
    derr = np.linalg.norm(
        (result.centroid - result.centroid[0]) - s["reference_displacement"], axis=1
    )
    lost = result.events_of(EventKind.CONNECTIVITY_LOST)
    t_lost = lost[0].time if lost else None
    broken = (
        [[e.i, e.j] for e in result.events_of(EventKind.EDGE_LOST) if e.time == t_lost]
        if lost
        else []
    )
    _, labels = connected_components(n, result.final_edges)
    with_leader = int(np.sum(labels == labels[ell])) - 1
    lspeed = np.linalg.norm(s["leader_velocity"], axis=1)
    return {
        "mode": behavior.mode,
        "leader": ell,
        "reference": behavior.reference.as_dict(),
        "reference_speed": float(np.linalg.norm(rv[-1])),
        "centroid_speed": float(np.linalg.norm(cv[-1])),
        "velocity_error": float(verr[-1]),
        "velocity_error_rms": float(np.sqrt(np.mean(verr**2))),
        "displacement_error": float(derr[-1]),
        "displacement_error_max": float(derr.max()),
        "spread_final": float(s["spread"][-1]),
        "spread_max": float(s["spread"].max()),
        "leader_speed_min": float(lspeed.min()),
        "leader_speed_final": float(lspeed[-1]),
        "psi_min": float(s["psi"].min()),
        "psi_max": float(s["psi"].max()),
        "connected": bool(result.connected.all()),
        "time_to_disconnect": t_lost,
        "broken_edges": broken,
        "broken_at_leader": any(ell in e for e in broken),
        "followers_with_leader": with_leader / (n - 1),
    }


def leader_reference(res, behavior=None):
    """The leader and its reference points at the run's records, or None (thesis §5.3).

    The reference is a velocity ``u_ref(t)`` and its path is relative: the leader is asked
    to move by ``∫₀ᵗ u_ref`` from wherever it starts, so the reference point at time t is
    ``x_ℓ(0) + displacement(t)``: a leader that tracked ``u_ref`` exactly would be there.

    Parameters
    ----------
    res : SimulationResult
        A swarm run.
    behavior : Behavior, optional
        The run's behaviour (default ``res.behavior()``).

    Returns
    -------
    (int, ndarray (T, 2)) or None
        The leader's index and ``x_ℓ(0) + ∫₀^{t_k} u_ref`` at each record; None for a
        run without a leader with a reference (or whose behaviour does not rebuild).
    """
    if behavior is None:
        try:
            behavior = res.behavior()
        except Exception:  # a user's behaviour that does not rebuild
            return None
    leader, ref = getattr(behavior, "leader", None), getattr(behavior, "reference", None)
    if leader is None or ref is None:
        return None
    x0 = np.asarray(res.positions[0, int(leader)], dtype=float)
    return int(leader), np.array([x0 + ref.displacement(float(t)) for t in res.times])
