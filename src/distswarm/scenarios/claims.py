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
    switches = len(res.events_of(EventKind.EDGE_BORN)) + len(res.events_of(EventKind.EDGE_LOST))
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
    return Claim(
        sc.name,
        "§4.3 (after eq. 4.18)",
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


CHECKS = {
    "centroid": _centroid,
    "continuous_potential": _continuous_potential,
    "edge_potential": _edge_potential,
    "collisions": _collisions,
    "connectivity": _connectivity,
    "equilibrium": _equilibrium,
    "edge_count": _edge_count,
}


def check_claims(result: SimulationResult, scenario, behavior) -> list[Claim]:
    """Run every check a scenario names on its result."""
    return [CHECKS[name](result, scenario, behavior) for name in scenario.claims]


def _shape_signature(x: np.ndarray) -> np.ndarray:
    """Sorted pairwise distances: invariant to rigid motions and relabelling."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    return np.sort(d[np.triu_indices(x.shape[0], 1)])


def group_claims(group: str, runs: list) -> list[Claim]:
    """Claims that compare several runs of one figure.

    ``runs`` holds ``(scenario, behavior, result)`` triples in registry order.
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
