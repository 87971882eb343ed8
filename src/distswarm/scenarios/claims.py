"""Checks of the thesis' claims on recorded runs.

Each check measures a number on a run and compares it with what the thesis
states; the :class:`Claim` it returns says whether the statement held *in that
run*, with the number. Nothing is assumed: a claim that fails is reported as
failing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..graphs.rigidity import normalized_rigidity_matrix, rigidity_rank
from ..sim.result import EventKind, SimulationResult, Status

__all__ = ["TOLERANCES", "Claim", "check_claims", "group_claims"]

#: Named tolerances for the claim checks (relative to r, or to the potential scale).
TOLERANCES = {
    "centroid_drift": 1e-9,  # times r
    "potential_increase": 1e-9,  # times max(1, initial continuous potential)
    "zero_potential": 1e-8,  # times r**2: below this the equilibrium potential counts as 0
    "equilibrium_factor": 10.0,  # ‖A(x*)ᵀδ*‖ must be below this times the run's tol
    "shape_difference": 1e-3,  # times r: equilibria farther apart than this differ
    "centroid_velocity": 1e-9,  # times max(1, ‖u_ref‖): eqs. (5.3), (5.7) at every record
    "velocity_tracking": 1e-2,  # times ‖u_ref‖: the swarm moves at u_ℓ (Fig. 5.2a)
    "speed_adapted": 1e-3,  # the feedback leader is slower than u_ref by this fraction
}


@dataclass(frozen=True)
class Claim:
    """A thesis statement checked on a run."""

    scenario: str
    reference: str
    claim: str
    measured: str
    holds: bool
    value: float | None = None

    def as_dict(self) -> dict:
        d = asdict(self)
        d["holds"] = bool(self.holds)
        return d


def _centroid(res, sc, agg):
    drift = float(np.linalg.norm(res.centroid - res.centroid[0], axis=1).max())
    tol = TOLERANCES["centroid_drift"] * agg.r
    return Claim(
        sc.name,
        "Lemma 3",
        "the centroid is stationary",
        f"max centroid drift {drift:.3g} (tolerance {tol:.1g})",
        drift <= tol,
        drift,
    )


def _continuous_potential(res, sc, agg):
    inc = float(np.max(np.diff(res.continuous_potential), initial=0.0))
    tol = TOLERANCES["potential_increase"] * max(1.0, float(res.continuous_potential[0]))
    return Claim(
        sc.name,
        "Lemma 2 (all-pairs potential)",
        "the continuous all-pairs potential is non-increasing",
        f"largest increase between records {inc:.3g} (tolerance {tol:.1g})",
        inc <= tol,
        inc,
    )


def _edge_potential(res, sc, agg):
    d = np.diff(res.potential)
    tol = TOLERANCES["potential_increase"] * max(1.0, float(res.potential[0]))
    ups = int(np.sum(d > tol))
    inc = float(np.max(d, initial=0.0))
    switches = res.edge_switches
    return Claim(
        sc.name,
        "Lemma 2 (as printed, current edges)",
        "the potential over the current edges (eq. 4.8) is non-increasing",
        f"{ups} increases, largest {inc:.3g}; {switches} edge switches "
        f"(each jumps by ½(s−r)² = {0.5 * (agg.s - agg.r) ** 2:.3g})",
        ups == 0,
        inc,
    )


def _collisions(res, sc, agg):
    dmin = float(res.min_distance.min())
    cd = float(res.parameters.get("collision_distance", 0.0))
    n_coll = len(res.events_of(EventKind.COLLISION))
    return Claim(
        sc.name,
        "Theorem 3",
        "no collisions occur",
        f"minimum distance {dmin:.4g} (= {dmin / agg.r:.3g} r); "
        f"{n_coll} pairs closer than the footprint {cd:.3g}",
        dmin > 0 and n_coll == 0,
        dmin,
    )


def _connectivity(res, sc, agg):
    lost = len(res.events_of(EventKind.CONNECTIVITY_LOST))
    frac = float(np.mean(res.connected))
    ref = "§5.3" if getattr(sc, "behavior", "") == "leader-follower" else "§4.3 (after eq. 4.18)"
    return Claim(
        sc.name,
        ref,
        "connectivity of the s-disk graph is kept",
        f"connected at {frac:.1%} of records; {lost} connectivity-loss events",
        bool(res.connected.all()) and lost == 0,
        frac,
    )


def _equilibrium(res, sc, agg):
    x = res.final_positions
    e = res.final_edges
    delta = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) - agg.r
    resid = (normalized_rigidity_matrix(x, e).T @ delta).reshape(-1, 2)
    worst = float(np.linalg.norm(resid, axis=1).max())
    tol = TOLERANCES["equilibrium_factor"] * float(res.parameters.get("tol", 1e-6))
    ok = res.status is Status.CONVERGED and worst <= tol
    return Claim(
        sc.name,
        "eq. (4.16)",
        "the swarm reaches an equilibrium A(x*)ᵀδ* = 0",
        f"status {res.status.value} at t={res.times[-1]:.4g}; max_i ‖(A(x*)ᵀδ*)_i‖ = {worst:.3g}",
        ok,
        worst,
    )


def _edge_count(res, sc, agg):
    n, m = res.n, int(res.final_edges.shape[0])
    x = res.final_positions
    phi = float(res.potential[-1])
    zero = phi <= TOLERANCES["zero_potential"] * agg.r**2
    rk = rigidity_rank(x, res.final_edges).rank if m else 0
    rigid = rk == 2 * n - 3
    # Corollary 1 as the thesis uses it: equal separation (φ* = 0) is possible only
    # when m <= 2n − 3. Measured directly; the rank of R(x*) is reported alongside.
    ok = (not zero) or m <= 2 * n - 3
    return Claim(
        sc.name,
        "Corollary 1",
        "a zero-potential equilibrium has m <= 2n − 3 edges",
        f"m* = {m}, 2n − 3 = {2 * n - 3}, φ* = {phi:.3g}, rank R(x*) = {rk} "
        f"({'rigid' if rigid else 'flexible'})",
        ok,
        float(m),
    )


_SERIES: dict[int, tuple] = {}  # id(result) -> (result, series), for one check_claims call


def _leader_records(res, agg):
    """Per-record leader series (:func:`distswarm.sim.metrics.leader_series`), computed once."""
    from ..sim.metrics import leader_series

    hit = _SERIES.get(id(res))
    if hit is None or hit[0] is not res:
        hit = _SERIES[id(res)] = (res, leader_series(res, agg))
    return hit[1]


def _centroid_mixed(res, sc, agg):
    ser = _leader_records(res, agg)
    err = np.linalg.norm(ser["centroid_velocity"] - ser["reference_velocity"] / res.n, axis=1)
    worst = float(err.max())
    tol = TOLERANCES["centroid_velocity"] * max(1.0, agg.reference.peak_speed)
    return Claim(
        sc.name,
        "eq. (5.3)",
        "with a mixed-input leader the centroid moves at u_ℓ/n",
        f"max over {res.times.size} records of ‖ẋ̂ − u_ℓ/n‖ = {worst:.3g} (tolerance {tol:.1g})",
        worst <= tol,
        worst,
    )


def _centroid_leader(res, sc, agg):
    from ..graphs.proximity import proximity_edges

    ser = _leader_records(res, agg)
    ell, worst = agg.leader, 0.0
    for k, x in enumerate(res.positions):
        e = proximity_edges(x, agg.s)
        if e.shape[0] == 0:
            continue
        delta = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) - agg.r
        a_l = (normalized_rigidity_matrix(x, e).T @ delta)[2 * ell : 2 * ell + 2]
        want = (a_l + ser["leader_velocity"][k]) / res.n
        worst = max(worst, float(np.linalg.norm(ser["centroid_velocity"][k] - want)))
    tol = TOLERANCES["centroid_velocity"] * max(1.0, agg.reference.peak_speed)
    return Claim(
        sc.name,
        "eq. (5.7)",
        f"with a {agg.mode} leader"
        + (" (stubborn, with input u_ℓ = u_ref(1 − ψ))" if agg.mode == "feedback" else "")
        + " the centroid moves at (A_ℓ(x)ᵀδ + u_ℓ)/n",
        f"max over {res.times.size} records of the difference {worst:.3g} (tolerance {tol:.1g})",
        worst <= tol,
        worst,
    )


def _velocity_tracking(res, sc, agg):
    ser = _leader_records(res, agg)
    ref = ser["reference_velocity"][-1]
    err = float(np.linalg.norm(ser["centroid_velocity"][-1] - ref))
    spread = float(ser["spread"][-1])
    tol = TOLERANCES["velocity_tracking"] * float(np.linalg.norm(ref))
    return Claim(
        sc.name,
        "§5.3.1, Fig. 5.2(a)",
        "at low speed the swarm's velocity converges to the leader's u_ℓ",
        f"at t={res.times[-1]:.4g} ({res.status.value}): ‖ẋ̂ − u_ℓ‖ = {err:.3g} "
        f"(‖u_ℓ‖ = {np.linalg.norm(ref):.3g}), velocity spread {spread:.3g}",
        err <= tol and spread <= tol,
        err,
    )


def _connectivity_lost(res, sc, agg):
    lost = res.events_of(EventKind.CONNECTIVITY_LOST)
    if lost:
        t = lost[0].time
        broken = [(e.i, e.j) for e in res.events_of(EventKind.EDGE_LOST) if e.time == t]
        ell = getattr(agg, "leader", -1)
        where = ", ".join(
            f"({i}, {j}){' at the leader' if ell in (i, j) else ''}" for i, j in broken
        )
        measured = f"first lost at t={t:.4g} when edge {where} broke"
    else:
        measured = f"connected at every record up to t={res.times[-1]:.4g}"
    return Claim(
        sc.name,
        "§5.3.1, Fig. 5.2(b)",
        "at high speed the stubborn leader's swarm loses connectivity",
        measured,
        bool(lost),
        lost[0].time if lost else None,
    )


def _speed_adapted(res, sc, agg):
    ser = _leader_records(res, agg)
    ref = np.linalg.norm(ser["reference_velocity"], axis=1)
    lead = np.linalg.norm(ser["leader_velocity"], axis=1)
    ratio = lead / np.where(ref > 0, ref, np.nan)
    lo, hi = float(np.nanmin(ratio)), float(np.nanmax(ratio))
    final = float(np.linalg.norm(ser["centroid_velocity"][-1]))
    ok = lo < 1.0 - TOLERANCES["speed_adapted"] and bool(res.connected.all())
    return Claim(
        sc.name,
        "§5.3.2, Fig. 5.4",
        "the feedback leader adapts its speed to its neighbours and keeps connectivity",
        f"leader speed / ‖u_ref‖ in [{lo:.3g}, {hi:.3g}]; final swarm speed {final:.3g} "
        f"of {ref[-1]:.3g}; connected at every record: {bool(res.connected.all())}",
        ok,
        lo,
    )


def _psi_range(res, sc, agg):
    ser = _leader_records(res, agg)
    lo, hi = float(ser["psi"].min()), float(ser["psi"].max())
    bound = -agg.r / (agg.s - agg.r)
    return Claim(
        sc.name,
        "eq. (5.11)",
        "ψ stays in [−r/(s−r), 1]: the leader never moves against the reference",
        f"ψ in [{lo:.3g}, {hi:.3g}] (bounds [{bound:.3g}, 1])",
        bound - 1e-12 <= lo and hi <= 1.0 + 1e-12,
        hi,
    )


def _controllability(res, sc, agg):
    from ..behaviors import controllability

    c = controllability(agg, res.positions[0])
    N = c["dimension"]
    return Claim(
        sc.name,
        "§5.2, refs. [52], [53]",
        "linearised at the start, the network is controllable from the leader except for "
        "the rotation about it (rank 2n − 1)",
        f"controllable subspace {c['rank']} of {N} (Kalman matrix rank {c['kalman_rank']}); "
        f"rotation about the leader uncontrollable: {c['rotation_uncontrollable']}; "
        f"equilibrium residual {c['equilibrium_residual']:.2g}",
        c["rank"] == N - 1 and c["rotation_uncontrollable"],
        float(c["rank"]),
    )


CHECKS = {
    "centroid": _centroid,
    "continuous_potential": _continuous_potential,
    "edge_potential": _edge_potential,
    "collisions": _collisions,
    "connectivity": _connectivity,
    "equilibrium": _equilibrium,
    "edge_count": _edge_count,
    "centroid_mixed": _centroid_mixed,
    "centroid_leader": _centroid_leader,
    "velocity_tracking": _velocity_tracking,
    "connectivity_lost": _connectivity_lost,
    "speed_adapted": _speed_adapted,
    "psi_range": _psi_range,
    "controllability": _controllability,
}


def check_claims(result: SimulationResult, scenario, behavior) -> list[Claim]:
    """Run every check a scenario names on its result.

    Parameters
    ----------
    result : SimulationResult
        The scenario's run.
    scenario : Scenario
        Its ``claims`` name the checks (keys of ``CHECKS``), in order; its
        ``name`` labels each :class:`Claim`.
    behavior : Aggregation or LeaderFollower
        The behaviour the run used; the checks read its ``r`` and ``s`` (and,
        for leader checks, ``leader``, ``mode`` and ``reference``).

    Returns
    -------
    list of Claim
        One per name in ``scenario.claims``, in that order.
    """
    try:
        return [CHECKS[name](result, scenario, behavior) for name in scenario.claims]
    finally:
        _SERIES.pop(id(result), None)


def _shape_signature(x: np.ndarray) -> np.ndarray:
    """Sorted pairwise distances: invariant to rigid motions and relabelling."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    return np.sort(d[np.triu_indices(x.shape[0], 1)])


def group_claims(group: str, runs: list) -> list[Claim]:
    """Claims that compare several runs of one figure.

    ``runs`` holds ``(scenario, behavior, result)`` triples in registry order.

    Parameters
    ----------
    group : str
        The figure group (:attr:`Scenario.group`); only ``"fig4.4"`` has group
        claims, any other gives an empty list.
    runs : list of tuple
        ``(scenario, behavior, result)`` triples of the group's runs; for
        ``"fig4.4"`` the first two runs at each ``s_over_r`` are compared, with
        the tolerance scaled by the first run's ``behavior.r``.

    Returns
    -------
    list of Claim
        For ``"fig4.4"``: the degree claim, then one per ``s/r`` with at least two runs.
    """
    out: list[Claim] = []
    if group == "fig4.4":
        by_ratio: dict[float, list] = {}
        for sc, _, res in runs:
            by_ratio.setdefault(sc.s_over_r, []).append((sc, res))
        ratios = sorted(by_ratio)
        deg = [np.mean([2 * r.final_edges.shape[0] / r.n for _, r in by_ratio[q]]) for q in ratios]
        out.append(
            Claim(
                "fig4.4",
                "§4.2.2, Fig. 4.4",
                "a larger sensing radius s/r gives a higher vertex degree at equilibrium",
                ", ".join(
                    f"s/r={q:g}: mean degree {d:.3g}" for q, d in zip(ratios, deg, strict=True)
                ),
                bool(np.all(np.diff(deg) > 0)),
                None,
            )
        )
        for q in ratios:
            pair = by_ratio[q]
            if len(pair) < 2:
                continue
            (sa, ra), (sb, rb) = pair[:2]
            same_n = ra.n == rb.n
            if same_n:
                diff = float(
                    np.abs(
                        _shape_signature(ra.final_positions) - _shape_signature(rb.final_positions)
                    ).max()
                )
            else:
                diff = float("inf")
            tol = TOLERANCES["shape_difference"] * runs[0][1].r
            out.append(
                Claim(
                    "fig4.4",
                    "§4.2.2, Fig. 4.4(b)-(c)",
                    f"the same dynamics at s/r={q:g} reach different equilibria",
                    f"seeds {sa.seed} and {sb.seed}: m* = {ra.final_edges.shape[0]} vs "
                    f"{rb.final_edges.shape[0]}, φ* = {ra.potential[-1]:.4g} vs "
                    f"{rb.potential[-1]:.4g}, max sorted-distance difference {diff:.3g}",
                    diff > tol,
                    diff,
                )
            )
    return out
