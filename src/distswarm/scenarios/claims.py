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
    # eq. (5.3): the centroid's displacement against ∫u_ref / n, times max(1, ‖∫u_ref‖ / n)
    "centroid_displacement": 1e-7,
    "velocity_tracking": 1e-2,  # times ‖u_ref‖: the swarm moves at u_ℓ (Fig. 5.2a)
    # eq. (5.7) and Theorem 4 along runs: an increment between records against the
    # trapezoid of its rate, within trapezoid_factor × the trapezoid's error estimate plus
    # residual_noise (rtol max|x| + atol) √(its size), the recorded positions' own error
    # (the dense output's, about 100 rtol |x|). Correct runs stay below 0.33 of it; for
    # Theorem 4, records with time scaled 1 % off (a gain error) exceed it 3 to 10 times,
    # and for (5.7) a follower drifting at 1e-3 r per unit time 7 to 14 times.
    "trapezoid_factor": 10.0,
    "residual_noise": 100.0,
    "gradient_step": 1e-6,  # times r: the central-difference step of the potential's gradient
    "lattice": 1e-4,  # times r, and rad: edge lengths and directions of a lattice patch
}


@dataclass(frozen=True)
class Claim:
    """A thesis statement checked on a run.

    Parameters
    ----------
    scenario : str
        The name of the scenario whose run was checked.
    reference : str
        Where the thesis states it, e.g. ``"Lemma 3"``.
    claim : str
        The statement, in words (e.g. ``"the centroid is stationary"``).
    measured : str
        What the run measured, in words, with the tolerance used.
    holds : bool
        Whether the run bears the statement out.
    value : float, optional
        The measured number the check compared (default None: none).
    """

    scenario: str
    reference: str
    claim: str
    measured: str
    holds: bool
    value: float | None = None

    def as_dict(self) -> dict:
        """The claim as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name, ``holds`` as a Python bool.
        """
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


def _all_pairs_potential(x: np.ndarray, r: float, s_: float) -> float:
    """The continuous all-pairs potential, written out here (not the library's): ½(d − r)²
    for each pair within s, ½(s − r)² for each beyond."""
    i, j = np.triu_indices(x.shape[0], 1)
    d = np.hypot(*(x[i] - x[j]).T)
    return float(0.5 * np.sum((np.minimum(d, s_) - r) ** 2))


def _potential_gradient(x: np.ndarray, r: float, s_: float, h: float) -> np.ndarray:
    """Central differences of :func:`_all_pairs_potential` with step h, (n, 2)."""
    g = np.empty_like(x, dtype=float)
    for idx in np.ndindex(*x.shape):
        up, down = x.astype(float), x.astype(float)
        up[idx] += h
        down[idx] -= h
        g[idx] = (_all_pairs_potential(up, r, s_) - _all_pairs_potential(down, r, s_)) / (2 * h)
    return g


def _equilibrium(res, sc, agg):
    """eq. (4.16) at x*: the gradient of the potential by central differences of its
    closed form, not the field the runner stopped on. For a law whose field is that
    gradient this is the runner's own stopping rule; it fails for a field that is not
    (it stops elsewhere) and for a run stopped before it settled. R(x*)'s rank is
    reported."""
    x = res.final_positions
    e = res.final_edges
    g = _potential_gradient(x, agg.r, agg.s, TOLERANCES["gradient_step"] * agg.r)
    worst = float(np.linalg.norm(g, axis=1).max())
    tol = TOLERANCES["equilibrium_factor"] * float(res.parameters.get("tol", 1e-6))
    m = int(e.shape[0])
    rk = rigidity_rank(x, e).rank if m else 0
    stressed = float(res.potential[-1]) > TOLERANCES["zero_potential"] * agg.r**2
    ok = worst <= tol
    return Claim(
        sc.name,
        "eq. (4.16)",
        "the swarm reaches an equilibrium A(x*)ᵀδ* = 0",
        f"max_i ‖∇_i Φ(x*)‖ = {worst:.3g} by central differences of the all-pairs potential "
        f"(tolerance {tol:.1g}); rank R(x*) = {rk} of m* = {m} edges"
        + (" (δ* ≠ 0: a self-stress)" if stressed else "")
        + f"; status {res.status.value} at t={res.times[-1]:.4g}",
        ok,
        worst,
    )


def _lattice_patch(x: np.ndarray, e: np.ndarray, r: float) -> bool:
    """Whether the framework is a patch of the triangular lattice of side r: every edge
    at length r and at one of three directions 60° apart (a non-generic framework)."""
    tol = TOLERANCES["lattice"]
    z = x[e[:, 0]] - x[e[:, 1]]
    if not np.allclose(np.hypot(z[:, 0], z[:, 1]), r, atol=tol * r, rtol=0):
        return False
    a = np.mod(np.arctan2(z[:, 1], z[:, 0]) - np.arctan2(z[0, 1], z[0, 0]), np.pi / 3)
    return bool(np.all(np.minimum(a, np.pi / 3 - a) <= tol))


def _edge_count(res, sc, agg):
    """Corollary 1, on runs that reach φ* ≈ 0 only (None otherwise: it says nothing of
    them): m* <= 2n − 3. A zero-potential framework with more edges must be non-generic
    (its edge lengths satisfy more than 2n − 3 independent equations); a patch of the
    triangular lattice is one, and is named."""
    n, m = res.n, int(res.final_edges.shape[0])
    x = res.final_positions
    phi = float(res.potential[-1])
    if phi > TOLERANCES["zero_potential"] * agg.r**2:
        return None
    rk = rigidity_rank(x, res.final_edges).rank if m else 0
    ok = m <= 2 * n - 3
    why = ""
    if not ok:
        why = (
            "; non-generic: a patch of the triangular lattice (every edge at r, three directions)"
            if _lattice_patch(x, res.final_edges, agg.r)
            else "; so the framework is non-generic (not a lattice patch)"
        )
    return Claim(
        sc.name,
        "Corollary 1",
        "a zero-potential equilibrium has m <= 2n − 3 edges",
        f"m* = {m}, 2n − 3 = {2 * n - 3}, φ* = {phi:.3g}, rank R(x*) = {rk}{why}",
        ok,
        float(m),
    )


def _residual_rates(x, e, r):
    """δ and the two rates of Theorem 4's proof at positions x over edges e: corrected,
    ``−A(z)A(z)ᵀδ`` (reading notes), and as printed (4.23), ``−diag(‖z_k‖)A(z)A(z)ᵀδ``."""
    z = x[e[:, 0]] - x[e[:, 1]]
    d = np.hypot(z[:, 0], z[:, 1])
    delta = d - r
    A = normalized_rigidity_matrix(x, e)
    g = -(A @ (A.T @ delta))
    return delta, g, d * g


def _theorem4_dynamics(res, sc, agg):
    """Theorem 4's edge-residual dynamics along the run: Δδ between records (the recorded
    positions) against the trapezoid of −A Aᵀδ, on intervals where neither they nor their
    neighbours see an edge switch. The tolerance is the trapezoid's own error,
    ``TOLERANCES["trapezoid_factor"]`` × Δt ‖Δ²g‖ / 12 (g the rate, Δ² its second
    difference over the neighbouring records), plus the recorded positions' noise. The
    printed form (4.23) is measured against the same tolerance."""
    from ..graphs.proximity import proximity_edges

    rtol = float(res.parameters.get("rtol", 1e-9))
    atol = float(res.parameters.get("atol", 1e-12))
    noise = TOLERANCES["residual_noise"] * (rtol * float(np.abs(res.positions).max()) + atol)
    E, D, G, Gp = [], [], [], []
    for x in res.positions:
        e = proximity_edges(x, agg.s)
        d, g, gp = _residual_rates(x, e, agg.r) if e.shape[0] else (np.zeros(0),) * 3
        E.append(e)
        D.append(d)
        G.append(g)
        Gp.append(gp)
    same = [np.array_equal(E[k], E[k + 1]) for k in range(len(E) - 1)]
    worst = {"corrected": 0.0, "printed": 0.0}
    used = 0
    c = TOLERANCES["trapezoid_factor"]
    for k in range(1, len(E) - 2):
        if not (same[k - 1] and same[k] and same[k + 1]) or E[k].shape[0] == 0:
            continue
        dt = float(res.times[k + 1] - res.times[k])
        for name, R in (("corrected", G), ("printed", Gp)):
            err = float(np.linalg.norm(D[k + 1] - D[k] - 0.5 * (R[k + 1] + R[k]) * dt))
            d2 = max(
                float(np.linalg.norm(R[k + 1] - 2 * R[k] + R[k - 1])),
                float(np.linalg.norm(R[k + 2] - 2 * R[k + 1] + R[k])),
            )
            tol = c * dt * d2 / 12 + noise * np.sqrt(E[k].shape[0])
            worst[name] = max(worst[name], err / tol)
        used += 1
    return Claim(
        sc.name,
        "Theorem 4, eqs. (4.19)-(4.23) as corrected",
        "along the run the edge residuals evolve by δ̇ = −A(z)A(z)ᵀδ",
        f"over {used} intervals away from edge switches, Δδ from the recorded positions "
        f"against the trapezoid of −A Aᵀδ: {worst['corrected']:.3g} of the tolerance "
        f"({c:g} × the trapezoid's error, Δt ‖Δ²g‖ / 12, plus the positions' noise); the "
        f"printed (4.23), −diag(‖z_k‖) A Aᵀδ: {worst['printed']:.3g} of it",
        used > 0 and worst["corrected"] <= 1.0,
        worst["corrected"],
    )


def _potential_hessian(x: np.ndarray, e: np.ndarray, r: float) -> np.ndarray:
    """The Hessian (2n × 2n) of ½ Σ_edges (‖z_k‖ − r)², in closed form: per edge,
    ``b bᵀ + (δ / d)(I − b bᵀ)`` on (x_i, x_j) with signs ``[[H, −H], [−H, H]]``."""
    n = x.shape[0]
    H = np.zeros((2 * n, 2 * n))
    for i, j in e:
        z = x[i] - x[j]
        d = float(np.hypot(*z))
        b = z / d
        h = np.outer(b, b) + (d - r) / d * (np.eye(2) - np.outer(b, b))
        for a, c, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
            H[2 * a : 2 * a + 2, 2 * c : 2 * c + 2] += sign * h
    return H


def _theorem4_spectrum(res, sc, agg):
    """Theorem 4 at x*: the linearisation of eq. (4.6) is −H, H the potential's Hessian
    (closed form, over the s-disk edges at x*); stable when H ⪰ 0 (to the run's
    tolerance), with at least the three rigid motions at 0. A compressed edge (δ_k < 0)
    adds a negative term. A gradient flow that converged rarely stops at a saddle, so this
    holds on most correct runs; it fails at a saddle or a run not yet at rest."""
    x, e = res.final_positions, res.final_edges
    ev = np.linalg.eigvalsh(_potential_hessian(x, e, agg.r)) if e.shape[0] else np.zeros(1)
    tol = TOLERANCES["equilibrium_factor"] * float(res.parameters.get("tol", 1e-6))
    zero = int(np.sum(np.abs(ev) <= tol))
    lo = float(ev.min())
    flex = f", {zero - 3} more: flexes" if zero > 3 else ""
    return Claim(
        sc.name,
        "Theorem 4",
        "the equilibrium is stable: the linearisation −H(x*) has no positive eigenvalue",
        f"eigenvalues of H(x*) in [{lo:.3g}, {float(ev.max()):.3g}], {zero} within {tol:.1g} "
        f"of 0 (3 rigid motions{flex}); compressed edges at x*: "
        f"{int(np.sum(np.hypot(*(x[e[:, 0]] - x[e[:, 1]]).T) < agg.r - tol)) if e.shape[0] else 0}",
        lo >= -tol and zero >= 3,
        lo,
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
    """eq. (5.3) integrated: the recorded centroid has moved by ∫u_ref / n (the
    reference's own closed form), never the field."""
    disp = np.array([agg.reference.displacement(float(t)) for t in res.times])
    c = res.positions.mean(axis=1)  # from the recorded positions
    err = np.linalg.norm((c - c[0]) - disp / res.n, axis=1)
    worst = float(err.max())
    scale = max(1.0, float(np.linalg.norm(disp, axis=1).max()) / res.n)
    tol = TOLERANCES["centroid_displacement"] * scale
    return Claim(
        sc.name,
        "eq. (5.3)",
        "with a mixed-input leader the centroid moves at u_ℓ/n",
        f"max over {res.times.size} records of ‖(x̂(t) − x̂(0)) − ∫u_ref/n‖ = {worst:.3g} "
        f"(tolerance {tol:.1g}; the recorded positions against the reference's integral)",
        worst <= tol,
        worst,
    )


def _centroid_leader(res, sc, agg):
    """eq. (5.7) between records: n (x̂(t_{k+1}) − x̂(t_k)) from the recorded positions
    against the trapezoid of the leader's own terms ``f = A_ℓ(x)ᵀδ + u_ℓ``; what the
    followers do enters only through the positions (their forces must cancel). On the
    intervals where neither they nor their neighbours see an edge switch or a change of
    ``u_ref`` (f jumps there), within ``TOLERANCES["trapezoid_factor"]`` × the trapezoid's
    error Δt ‖Δ²f‖ / 12 plus the recorded positions' noise."""
    from ..graphs.proximity import proximity_edges

    ser = _leader_records(res, agg)
    ell, n = agg.leader, res.n
    f = np.empty((res.times.size, 2))
    E = []
    for k, x in enumerate(res.positions):
        e = proximity_edges(x, agg.s)
        E.append(e)
        a_l = np.zeros(2)
        if e.shape[0]:
            delta = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) - agg.r
            a_l = (normalized_rigidity_matrix(x, e).T @ delta)[2 * ell : 2 * ell + 2]
        f[k] = a_l + ser["leader_velocity"][k]
    ref = ser["reference_velocity"]
    same = [
        np.array_equal(E[k], E[k + 1]) and np.array_equal(ref[k], ref[k + 1])
        for k in range(len(E) - 1)
    ]
    rtol = float(res.parameters.get("rtol", 1e-9))
    atol = float(res.parameters.get("atol", 1e-12))
    noise = (
        TOLERANCES["residual_noise"]
        * (rtol * float(np.abs(res.positions).max()) + atol)
        * np.sqrt(n)
    )
    c = res.positions.mean(axis=1)  # the recorded positions
    worst, used = 0.0, 0
    for k in range(1, len(E) - 2):
        if not (same[k - 1] and same[k] and same[k + 1]):
            continue
        dt = float(res.times[k + 1] - res.times[k])
        err = float(np.linalg.norm(n * (c[k + 1] - c[k]) - 0.5 * (f[k + 1] + f[k]) * dt))
        d2 = max(
            float(np.linalg.norm(f[k + 1] - 2 * f[k] + f[k - 1])),
            float(np.linalg.norm(f[k + 2] - 2 * f[k + 1] + f[k])),
        )
        worst = max(worst, err / (TOLERANCES["trapezoid_factor"] * dt * d2 / 12 + noise))
        used += 1
    return Claim(
        sc.name,
        "eq. (5.7)",
        f"with a {agg.mode} leader"
        + (" (stubborn, with input u_ℓ = u_ref(1 − ψ))" if agg.mode == "feedback" else "")
        + " the centroid moves at (A_ℓ(x)ᵀδ + u_ℓ)/n",
        f"over {used} intervals away from edge switches and steps of u_ref, n Δx̂ from the "
        f"recorded positions against the trapezoid of A_ℓᵀδ + u_ℓ: {worst:.3g} of the "
        f"tolerance ({TOLERANCES['trapezoid_factor']:g} × the trapezoid's error, plus the "
        "positions' noise)",
        used > 0 and worst <= 1.0,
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


#: The feedback leader's speed at the end over ‖u_ref‖, at most this, by the step's speed:
#: just above the largest of the leader-step study's 100 starts at that speed (n = 12,
#: s/r = 1.5, t = 100: 0.19-0.71 at 0.2). Speeds the study did not bound: no claim.
SPEED_BOUNDS = {0.2: 0.75}


def _speed_adapted(res, sc, agg):
    """§5.3.2 on the recorded positions: the leader's speed over its last record interval
    against ‖u_ref‖, below the study's bound at this speed; connectivity kept."""
    ser = _leader_records(res, agg)
    ref = float(np.linalg.norm(ser["reference_velocity"][-1]))
    bound = SPEED_BOUNDS.get(round(ref, 9))
    if bound is None:
        return None
    x = res.positions[-2:, agg.leader]
    end = float(np.linalg.norm(x[1] - x[0]) / (res.times[-1] - res.times[-2])) / ref
    ok = end <= bound and bool(res.connected.all())
    return Claim(
        sc.name,
        "§5.3.2, Fig. 5.4",
        "the feedback leader adapts its speed to its neighbours and keeps connectivity",
        f"the leader's speed at the end, from its recorded positions, {end:.3g} of ‖u_ref‖ "
        f"(at most {bound:g}: the leader-step study's 100 starts end at 0.19-0.71 at speed "
        f"{ref:g}; a leader that ignores its neighbours ends at 1); connected at every "
        f"record: {bool(res.connected.all())}",
        ok,
        end,
    )


def _controllability(res, sc, agg):
    from ..behaviors import controllability

    c = controllability(agg, res.positions[0])
    N = c["dimension"]
    return Claim(
        sc.name,
        "distswarm's extension (the thesis' §5.2 makes no such claim; refs. [52], [53])",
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
    "theorem4_dynamics": _theorem4_dynamics,
    "theorem4_spectrum": _theorem4_spectrum,
    "centroid_mixed": _centroid_mixed,
    "centroid_leader": _centroid_leader,
    "velocity_tracking": _velocity_tracking,
    "connectivity_lost": _connectivity_lost,
    "speed_adapted": _speed_adapted,
    "controllability": _controllability,
}


#: Checks that older run files name and this version no longer makes, with why.
RETIRED = {
    "psi_range": "ψ in [−r/(s − r), 1] (eq. 5.11) holds by geometry for any positions",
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
        One per name in ``scenario.claims``, in that order, but those in :data:`RETIRED`
        and those that do not apply to the run (Corollary 1 on a run whose φ* is not 0).
    """
    try:
        out = [
            CHECKS[name](result, scenario, behavior)
            for name in scenario.claims
            if name not in RETIRED
        ]
        return [c for c in out if c is not None]  # (a claim that does not apply: None)
    finally:
        _SERIES.pop(id(result), None)


def _shape_signature(x: np.ndarray) -> np.ndarray:
    """Sorted pairwise distances: invariant to rigid motions and relabelling."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    return np.sort(d[np.triu_indices(x.shape[0], 1)])


def _degree_claim(scenarios, seeds: int) -> Claim | None:
    """§4.2.2's degree claim over ``seeds`` starts per s/r (one run per s/r says little:
    the degree at equilibrium varies from start to start), on the runs that converged:
    the least-squares slope of the degree on s/r above twice its standard error. None
    with fewer than two s/r (nothing to compare)."""
    import dataclasses

    from ..sim.runner import simulate
    from .registry import scenario_setup

    if len({sc.s_over_r for sc in scenarios}) < 2:
        return None
    q, deg, dropped = [], [], 0
    for sc in scenarios:
        for seed in range(seeds):
            one = dataclasses.replace(sc, seed=seed)
            behavior, x0 = scenario_setup(one)
            res = simulate(behavior, x0, method=sc.method, t_final=sc.t_final, tol=sc.tol)
            if res.status is not Status.CONVERGED:  # not at an equilibrium
                dropped += 1
                continue
            q.append(sc.s_over_r)
            deg.append(2 * res.final_edges.shape[0] / res.n)
    q, deg = np.array(q), np.array(deg)
    X = np.column_stack([np.ones_like(q), q])
    coef, *_ = np.linalg.lstsq(X, deg, rcond=None)
    resid = deg - X @ coef
    cov = resid @ resid / max(deg.size - 2, 1) * np.linalg.inv(X.T @ X)
    slope, se = float(coef[1]), float(np.sqrt(cov[1, 1]))
    means = ", ".join(
        f"s/r={v:g}: mean degree {deg[q == v].mean():.3g} ± "
        f"{deg[q == v].std(ddof=1) / np.sqrt((q == v).sum()):.2g}"
        for v in sorted(set(q.tolist()))
    )
    return Claim(
        "fig4.4",
        "§4.2.2, Fig. 4.4",
        "a larger sensing radius s/r gives a higher vertex degree at equilibrium",
        f"over {seeds} starts per s/r ({dropped} not converged, left out): {means} (mean ± "
        f"s.e.); the degree's slope on s/r {slope:.3g} ± {se:.2g} (fails if not above 2 s.e.)",
        slope > 2 * se,
        slope,
    )


def group_claims(group: str, runs: list, *, seeds: int = 30) -> list[Claim]:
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
    seeds : int, keyword-only
        Starts per ``s/r`` the degree claim runs (default 30), the scenario's set-up with
        seeds ``0 .. seeds − 1``.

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
        degree = _degree_claim([by_ratio[q][0][0] for q in ratios], seeds)
        if degree is not None:
            out.append(degree)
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
