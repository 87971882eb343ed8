"""The Ch. 2 baselines as scenarios of ``distswarm reproduce``, and their claims.

The claims are the source papers' (and graph theory's), not the thesis': the
thesis names these systems (§2.1-§2.4) and makes no measured statement of them.
Each check measures a number on the run and says whether the statement held.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..params import (
    ConsensusParams,
    FlockingParams,
    GuidanceParams,
    TrackGuidanceParams,
    VicsekParams,
)
from .claims import Claim

__all__ = [
    "BASELINE_SCENARIOS",
    "BaselineScenario",
    "baseline_claims",
    "run_baseline_scenario",
    "vicsek_curve",
    "vicsek_exponent",
]

#: Named tolerances of the baseline claims.
TOLERANCES = {
    "average": 1e-9,  # times r: the consensus average's drift
    "lambda2_rate": 0.05,  # relative: fitted decay rate against λ₂ on a fixed graph
    "footprint": 0.05,  # times r: "collapsed" is every pair of a component closer than this
    "stationary": 1e-12,  # ‖Mπ − π‖∞ and detailed balance
    "chain_rate": 0.2,  # relative: the histogram's decay rate against log|λ₂|
    "floor_factor": 3.0,  # the histogram within this many expected floors of the density
    "healed": 2.0,  # after the removal, back within this many floors
    "level": 0.01,  # relative change of the deviation energy over the last fifth: levelled
    "matched": 1e-6,  # velocity mismatch at the end, relative to its largest over the run
    "no_fix": 1.5,  # PMAP-driven guidance within this factor of the true-cell distance
}

_SYSTEMS = {
    "consensus": ConsensusParams,
    "vicsek": VicsekParams,
    "flocking": FlockingParams,
    "guidance": GuidanceParams,
    "track-guidance": TrackGuidanceParams,
}


@dataclass(frozen=True)
class BaselineScenario:
    """A baseline run of ``distswarm reproduce``: its system's parameters and seed.

    ``params`` overrides the system's defaults (:mod:`distswarm.params`). For
    ``system="vicsek"`` with ``etas`` and ``sizes``, the scenario is the v_a(η)
    curve of Vicsek et al.'s Fig. 2a: one run per (N, η), ``steps`` each, v_a
    averaged over the second half.

    Parameters
    ----------
    name : str
        Registry key, e.g. ``"fig2.2"``.
    group : str
        The figure it belongs to (figures and group claims are per group).
    reference : str
        Thesis section / source paper / figure.
    title : str
        One line for plots and tables.
    system : {"consensus", "vicsek", "flocking", "guidance", "track-guidance"}
        The baseline run.
    params : dict
        Overrides of the system's parameter defaults, by field name (default none).
    seed : int
        The seed of every run (default 0).
    etas : tuple of float
        Vicsek only: the noises η of the v_a(η) curve (default none: one run).
    sizes : tuple of int
        Vicsek only: the swarm sizes N of the curve.
    behavior : str
        The kind of scenario ``distswarm reproduce`` dispatches on (``"baseline"``).
    notes : str
        Choices the sources leave open.
    """

    name: str
    group: str
    reference: str
    title: str
    system: str
    params: dict = field(default_factory=dict)
    seed: int = 0
    etas: tuple = ()
    sizes: tuple = ()
    behavior: str = "baseline"
    notes: str = ""

    def parameters(self):
        """The system's parameter dataclass of this scenario.

        Returns
        -------
        Params
            The system's parameter dataclass (e.g.
            :class:`~distswarm.params.VicsekParams`) with ``params`` applied.
        """
        return _SYSTEMS[self.system](**self.params)

    def as_dict(self) -> dict:
        """The scenario as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name, ``etas`` and ``sizes`` as lists.
        """
        d = asdict(self)
        d["etas"], d["sizes"] = list(self.etas), list(self.sizes)
        return d


def run_baseline_scenario(sc: BaselineScenario):
    """Run a baseline scenario and check its claims.

    Parameters
    ----------
    sc : BaselineScenario
        The scenario.

    Returns
    -------
    run : SimulationResult or BaselineRun
        With the scenario in ``run.parameters["scenario"]``; a Vicsek curve's run is
        its largest N at the smallest η, and the curve is in ``run.parameters["curve"]``.
    claims : list of Claim
        The scenario's checks (:func:`baseline_claims`), each saying whether it holds.
    """
    from ..sim.baselines import run_consensus, run_flocking, run_guidance, run_vicsek

    p = sc.parameters()
    if sc.system == "vicsek" and sc.etas:
        curve = vicsek_curve(p, sc.sizes, sc.etas, seed=sc.seed)
        from dataclasses import replace

        res = run_vicsek(replace(p, n=max(sc.sizes), eta=min(sc.etas)), seed=sc.seed)
        res.parameters["curve"] = curve
    else:
        from ..sim.baselines import run_track_guidance

        run = {
            "consensus": run_consensus,
            "vicsek": run_vicsek,
            "flocking": run_flocking,
            "guidance": run_guidance,
            "track-guidance": run_track_guidance,
        }[sc.system]
        res = run(p, seed=sc.seed)
    res.parameters["scenario"] = sc.as_dict()
    return res, baseline_claims(res, sc.name)


def vicsek_curve(p: VicsekParams, sizes, etas, *, seed: int = 0) -> dict:
    """The order v_a against η for each N (Vicsek et al. 1995, Fig. 2a), one run per point.

    Parameters
    ----------
    p : VicsekParams
        Everything but N and η.
    sizes, etas : sequence
        The N and η of the curve.
    seed : int, keyword-only
        Every run's seed.

    Returns
    -------
    dict
        ``{"eta": [...], "N": {"N": [mean v_a over the second half of each run]}}``.
    """
    from dataclasses import replace

    from ..sim.baselines import run_vicsek

    out = {"eta": [float(e) for e in etas], "N": {}}
    for n in sizes:
        row = []
        for eta in etas:
            res = run_vicsek(replace(p, n=int(n), eta=float(eta), positions_every=0), seed=seed)
            va = res.series["order"]
            row.append(float(va[va.size // 2 :].mean()))
        out["N"][str(int(n))] = row
    return out


def vicsek_exponent(etas, va, *, band=(0.1, 0.95)) -> dict:
    """Fit ``v_a = A (1 − η/η_c)^β`` (Vicsek et al. 1995, eq. 4) to one v_a(η) curve.

    Least squares (:func:`scipy.optimize.curve_fit`) over the points with ``v_a``
    inside ``band``: the scaling region between saturation near 1 and the
    finite-size floor ``≈ 1/√N`` of a disordered swarm; ``A``, ``η_c`` and ``β``
    are free.

    Parameters
    ----------
    etas, va : array_like, shape (k,)
        The curve.
    band : tuple of float, keyword-only
        The v_a range fitted (default 0.1 to 0.95).

    Returns
    -------
    dict
        ``beta`` and its standard error ``beta_se``, ``eta_c``, ``points``.
    """
    from scipy.optimize import curve_fit

    etas = np.asarray(etas, dtype=float)
    va = np.asarray(va, dtype=float)
    sel = (va > band[0]) & (va < band[1])
    nan = {"beta": math.nan, "beta_se": math.nan, "eta_c": math.nan, "points": int(sel.sum())}
    if sel.sum() < 4:
        return nan

    def law(e, a, ec, b):
        return a * np.clip(1.0 - e / ec, 1e-12, None) ** b

    top = float(etas[sel].max())
    try:
        p, cov = curve_fit(
            law,
            etas[sel],
            va[sel],
            p0=(1.0, 1.1 * top, 0.5),
            bounds=([0.0, top + 1e-6, 0.01], [10.0, 20.0 * top, 5.0]),
        )
    except (RuntimeError, ValueError):
        return nan
    se = np.sqrt(np.diag(cov))
    return {
        "beta": float(p[2]),
        "beta_se": float(se[2]),
        "eta_c": float(p[1]),
        "points": int(sel.sum()),
    }


# -- the claims -------------------------------------------------------------------------


def baseline_claims(res, name: str = "run") -> list[Claim]:
    """The claims one baseline run can check (dispatched on ``res.system``).

    Parameters
    ----------
    res : SimulationResult or BaselineRun
        A consensus, Vicsek, flocking or guidance run.
    name : str
        The scenario name the claims carry.

    Returns
    -------
    list of Claim
        Empty for a Vicsek run without a recorded v_a(η) curve.
    """
    system = res.system
    if system == "consensus":
        return _consensus_claims(res, name)
    if system == "guidance":
        return _guidance_claims(res, name)
    if system == "flocking":
        return _flocking_claims(res, name)
    if system == "vicsek":
        return _vicsek_claims(res, name)
    if system == "track-guidance":
        return _track_claims(res, name)
    return []


def _consensus_claims(res, name):
    r = float(res.parameters["r"])
    drift = float(np.linalg.norm(res.centroid - res.centroid[0], axis=1).max())
    out = [
        Claim(
            name,
            "eq. (2.7): 1ᵀL = 0",
            "the average x̄ is invariant",
            f"max drift of the average {drift:.3g} (tolerance {TOLERANCES['average'] * r:.1g})",
            drift <= TOLERANCES["average"] * r,
            drift,
        )
    ]
    x = res.positions
    dev = np.linalg.norm(x - x.mean(axis=1, keepdims=True), axis=(1, 2))
    if res.parameters.get("graph") == "fixed":
        beh = res.behavior()
        lam = np.linalg.eigvalsh(beh.laplacian(x[0]))
        l2 = float(lam[1])
        # the asymptotic part: the disagreement between 1e-3 and 1e-7 of its start
        sel = (dev < 1e-3 * dev[0]) & (dev > 1e-7 * dev[0])
        if sel.sum() >= 3 and l2 > 1e-12:
            rate = -float(np.polyfit(res.times[sel], np.log(dev[sel]), 1)[0])
            err = abs(rate - l2) / l2
            measured = (
                f"fitted decay rate {rate:.5g} over {int(sel.sum())} records against "
                f"λ₂ = {l2:.5g} of L (eigendecomposition): {err:.2%} apart"
            )
            holds = err <= TOLERANCES["lambda2_rate"]
        else:
            rate, holds = math.nan, False
            measured = f"λ₂ = {l2:.3g}: the disagreement never reached 1e-3 of its start"
        out.append(
            Claim(
                name,
                "eq. (2.7), fixed graph",
                "the disagreement ‖x − 1x̄‖ decays as e^(−λ₂ t) on a fixed connected graph",
                measured,
                holds,
                rate,
            )
        )
        return out
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import connected_components

    n = x.shape[1]
    e = res.final_edges
    g = coo_array((np.ones(e.shape[0]), (e[:, 0], e[:, 1])), shape=(n, n))
    k, lab = connected_components(g, directed=False)
    last = x[-1]
    spread = 0.0
    groups = 0  # components of two agents or more: a lone agent collapses vacuously
    for c in range(k):
        pts = last[lab == c]
        if pts.shape[0] > 1:
            groups += 1
            d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
            spread = max(spread, float(d.max()))
    foot = TOLERANCES["footprint"] * r
    coll = len(res.events_of("collision"))
    out.append(
        Claim(
            name,
            "eq. (2.6) on the s-disk graph",
            "the agents collapse: every pair of a component ends closer than the footprint "
            "(the collisions the thesis' protocol avoids)",
            f"{k} component(s) at the end, {groups} of two agents or more; widest pair "
            f"within one {spread:.3g} (footprint {foot:.3g}); {coll} collisions begun; "
            f"smallest distance {float(res.min_distance.min()):.3g}",
            groups > 0 and spread < foot,
            spread,
        )
    )
    lost = len(res.events_of("connectivity_lost"))
    out.append(
        Claim(
            name,
            "§2.4.3 (consensus needs a connected graph)",
            "the s-disk graph stays connected under consensus",
            f"connected at {float(np.mean(res.connected)):.1%} of records; {lost} "
            f"connectivity-loss events; {k} component(s) at the end",
            bool(res.connected.all()) and lost == 0,
            float(k),
        )
    )
    return out


def _guidance_claims(res, name):
    from ..sim.baselines import baseline_metrics

    pi = np.asarray(res.arrays["pi"], dtype=float)
    M = np.asarray(res.arrays["M"], dtype=float)
    stat = float(np.abs(M @ pi - pi).max())
    flow = M * pi[None, :]
    bal = float(np.abs(flow - flow.T).max())
    tol = TOLERANCES["stationary"]
    m = baseline_metrics(res)
    floor = m["floor"]
    lam = m["lambda2"]
    d = res.series["distance"]
    pred = res.series["predicted"]
    out = [
        Claim(
            name,
            "eqs. (2.3)-(2.5), M-H",
            "π is stationary: M π = π",
            f"‖Mπ − π‖∞ = {stat:.2g} (tolerance {tol:g})",
            stat <= tol,
            stat,
        ),
        Claim(
            name,
            "M-H (Açıkmeşe and Bayard)",
            "the chain is in detailed balance: M_ij π_j = M_ji π_i",
            f"max |M_ij π_j − M_ji π_i| = {bal:.2g} (tolerance {tol:g})",
            bal <= tol,
            bal,
        ),
    ]
    p = res.params
    cut = p.remove_at if p.remove_at else d.size
    # the window: past the start's transient (t >= 1/(1 − |λ₂|)) and above the floor
    t = np.arange(d.size)
    t0 = int(min(cut // 3, math.ceil(1.0 / max(1.0 - lam, 1e-9))))
    sel = (t >= t0) & (t < cut) & (pred > 3 * floor)
    if sel.sum() >= 5:
        slope = float(np.polyfit(t[sel], np.log(d[sel]), 1)[0])
        want = math.log(lam)
        err = abs(slope - want) / abs(want)
        out.append(
            Claim(
                name,
                "eq. (2.5)",
                "the swarm's histogram approaches π at the rate of the chain's |λ₂|",
                f"fitted log-rate {slope:.4g} per step over steps {int(t[sel][0])}-"
                f"{int(t[sel][-1])} against log|λ₂| = {want:.4g} ({err:.0%} apart); the "
                f"1/√N floor {floor:.3g}",
                err <= TOLERANCES["chain_rate"],
                slope,
            )
        )
    # else: no steps between the transient and the floor (too few agents): not measured
    gap = float(np.max(np.abs(d[:cut] - pred[:cut])))
    n_before = int(res.series["agents"][0])
    from ..sim.baselines import tv_floor

    f0 = tv_floor(pi, n_before)
    out.append(
        Claim(
            name,
            "§2.4.2 (law of large numbers)",
            "the N agents' histogram follows the density x(t) of eq. (2.5) to its 1/√N floor",
            f"max |TV(h, π) − TV(x, π)| = {gap:.3g} against the floor {f0:.3g} "
            f"(tolerance {TOLERANCES['floor_factor']:g} floors)",
            gap <= TOLERANCES["floor_factor"] * f0,
            gap,
        )
    )
    if p.remove_at:
        end = float(d[-1])
        out.append(
            Claim(
                name,
                "§2.4.2 (self-healing)",
                "after part of the swarm is removed, the rest returns to π",
                f"removed {n_before - m['agents_final']} of {n_before} at step {p.remove_at}: "
                f"distance {float(d[p.remove_at]):.3g} then, {end:.3g} at the end against "
                f"the floor {floor:.3g} of the {m['agents_final']} left",
                end <= TOLERANCES["healed"] * floor,
                end,
            )
        )
    return out


def _flocking_claims(res, name):
    s = res.series
    p = res.params
    d = p.d
    q = res.positions[-1]
    from ..behaviors.flocking import _pairs

    e, dist = _pairs(q, p.r)
    worst = float(np.abs(dist - d).max()) if dist.size else math.nan
    e0, e1 = float(s["deviation_energy"][0]), float(s["deviation_energy"][-1])
    k0, k1 = float(s["velocity_mismatch"][0]), float(s["velocity_mismatch"][-1])
    kmax = float(s["velocity_mismatch"].max())  # from rest, the mismatch starts at 0
    alg = "Algorithm 2" if p.gamma else "Algorithm 1"
    tail = s["deviation_energy"][-max(2, s["deviation_energy"].size // 5) :]
    change = float((tail.max() - tail.min()) / max(tail.mean(), 1e-300))
    out = [
        Claim(
            name,
            f"Olfati-Saber (2006), {alg}, §IV",
            "the deviation energy falls to the floor of a quasi α-lattice (it levels off "
            "below its start)",
            f"deviation energy {e0:.3g} → {e1:.3g} (over d²); over the last fifth of the "
            f"run it changes by {change:.2%}; the worst edge is then |‖q_j − q_i‖ − d| = "
            f"{worst:.3g} = {worst / d:.3g} d over {e.shape[0]} edges (a quasi α-lattice "
            "with that δ)",
            e1 < e0 and change <= TOLERANCES["level"],
            e1,
        ),
        Claim(
            name,
            f"Olfati-Saber (2006), {alg}",
            "the velocities match",
            f"velocity mismatch {k0:.3g} → {k1:.3g}, largest {kmax:.3g} (tolerance "
            f"{TOLERANCES['matched']:g} of the largest)",
            kmax > 0 and k1 <= TOLERANCES["matched"] * kmax,
            k1,
        ),
        Claim(
            name,
            f"Olfati-Saber (2006), {alg}",
            "the flock is connected at the end" + ("" if p.gamma else " (fragmentation)"),
            f"relative connectivity rank L/(n − 1) = {float(s['connectivity'][-1]):.3g}",
            bool(s["connectivity"][-1] == 1.0),
            float(s["connectivity"][-1]),
        ),
    ]
    return out


def _vicsek_claims(res, name):
    curve = res.parameters.get("curve")
    if not curve:
        return []
    etas = np.asarray(curve["eta"])
    out = []
    sizes = sorted(curve["N"], key=int)
    big = curve["N"][sizes[-1]]
    low, high = float(big[0]), float(big[-1])
    n = int(sizes[-1])
    out.append(
        Claim(
            name,
            "Vicsek et al. (1995), Fig. 2a",
            "ordered motion at low noise, none at high noise (v_a ≈ 1 → ≈ 0 as η grows)",
            f"N = {n}: v_a {low:.3f} at η = {etas[0]:g}, {high:.3f} at η = {etas[-1]:g} "
            f"(a disordered swarm has v_a ≈ 1/√N = {1 / math.sqrt(n):.3f})",
            low > 0.9 and high < 3.0 / math.sqrt(n) + 0.05,
            low - high,
        )
    )
    fit = vicsek_exponent(etas, big)
    beta = fit["beta"]
    out.append(
        Claim(
            name,
            "Vicsek et al. (1995), eq. (4)",
            "near the transition v_a ∝ (η_c − η)^β with β = 0.45 ± 0.07",
            f"N = {n}, one run per η: β = {beta:.3f} ± {fit['beta_se']:.3f} (s.e.), η_c = "
            f"{fit['eta_c']:.3f}, from the {fit['points']} points with 0.1 < v_a < 0.95 "
            "(finite size: the paper's N reach 10⁴; docs/baselines.md has N to 4,000)",
            bool(abs(beta - 0.45) <= 0.07),
            beta,
        )
    )
    return out


def _track_claims(res, name):
    from ..sim.baselines import baseline_metrics

    m = baseline_metrics(res)
    p = res.params
    ok = m["distance_final"] <= TOLERANCES["no_fix"] * m["distance_true_cell_final"]
    return [
        Claim(
            name,
            "§2.4.2 and Ch. 6 (ours: not a thesis claim)",
            "guidance on each agent's PMAP estimate from bumps ends as close to π as "
            "guidance on the true cell",
            f"N = {p.agents}, filters expecting the {p.occupancy} occupancy: distance to π "
            f"{m['distance_final']:.3f} (PMAP) against {m['distance_true_cell_final']:.3f} "
            f"(true cell) over the last third; floor {m['floor']:.3f}; PMAP accuracy "
            f"{m['accuracy_final']:.3f} (chance {m['chance']:.2f}); tolerance "
            f"{TOLERANCES['no_fix']:g}x",
            bool(ok),
            m["distance_final"],
        )
    ]


# -- the registry -----------------------------------------------------------------------

_NOTE_C = (
    "The thesis gives Fig. 2.2's caption only: n = 12, s/r = 1.2, the aggregation runs' "
    "random connected start and footprint 0.05 r are ours (the same as Fig. 4.4's)."
)
_NOTE_V = (
    "Vicsek et al.'s Fig. 2a: ρ = 4, v = 0.03, R = 1 as theirs; N = 40, 100, 400 (theirs "
    "to 10⁴), 1,500 steps a run with v_a averaged over the second half and one seed a "
    "point are ours (N = 4,000 and the exponent: docs/baselines.md)."
)
_NOTE_F = (
    "Olfati-Saber's §VIII parameters (d = 7, r = 1.2 d, ε = 0.1, a = b = 5, h = 0.2); n = 50 "
    "(theirs 150), Gaussian start of std 20, c1 = 0.2, c2 = 2√c1, a γ-agent moving at 1 "
    "along x from the start's centroid, dt = 0.01 are ours."
)
_NOTE_G = (
    "The thesis gives Fig. 2.1's caption only (an inhomogeneous chain): a 10 × 10 grid, a "
    "ring target, a wall of keep-out bins, 10⁵ agents from one corner bin and the "
    "homogeneous M-H chain of Açıkmeşe and Bayard are ours; at step 250 the agents in "
    "the top half are removed."
)

_NOTE_T = (
    "Not in the thesis: §2.4.2 says guidance needs each agent to know its bin; here each "
    "robot of the Ch. 6 track acts on its PMAP cell. The target exp(cos(2πj/10)), the "
    "stay/next/previous proposal, 200 robots, slip 0.1, the unknown uniform start and "
    "the filters' expected occupancy are ours."
)

BASELINE_SCENARIOS = {
    sc.name: sc
    for sc in (
        BaselineScenario(
            "fig2.2",
            "fig2.2",
            "§2.4.3, eqs. (2.6)-(2.7), Fig. 2.2",
            "consensus on the switching s-disk graph",
            "consensus",
            notes=_NOTE_C,
        ),
        BaselineScenario(
            "fig2.2-fixed",
            "fig2.2",
            "§2.4.3, eq. (2.7), Fig. 2.2",
            "consensus on the start's graph, fixed",
            "consensus",
            params={"graph": "fixed"},
            notes=_NOTE_C,
        ),
        BaselineScenario(
            "vicsek-fig2a",
            "vicsek",
            "§2.1; Vicsek et al. (1995), Fig. 2a",
            "Vicsek's v_a against the noise η",
            "vicsek",
            params={"steps": 1500, "record_every": 10},
            etas=tuple(0.25 * k for k in range(1, 21)),
            sizes=(40, 100, 400),
            notes=_NOTE_V,
        ),
        BaselineScenario(
            "flocking-alg2",
            "flocking",
            "§2.4.4; Olfati-Saber (2006), Algorithm 2",
            "flocking with a γ-agent",
            "flocking",
            notes=_NOTE_F,
        ),
        BaselineScenario(
            "fig2.1",
            "fig2.1",
            "§2.4.2, eqs. (2.2)-(2.5), Fig. 2.1",
            "probabilistic guidance to a ring around a wall",
            "guidance",
            params={"agents": 100_000, "steps": 500, "remove_at": 250},
            notes=_NOTE_G,
        ),
        BaselineScenario(
            "guidance-pmap",
            "guidance-pmap",
            "§2.4.2 with Ch. 6 (beyond the thesis)",
            "guidance without a position fix: PMAP estimates from bumps",
            "track-guidance",
            params={"agents": 200},
            notes=_NOTE_T,
        ),
        BaselineScenario(
            "guidance-pmap-oracle",
            "guidance-pmap",
            "§2.4.2 with Ch. 6 (beyond the thesis)",
            "the same without slips, filters told the true occupancy (a bound)",
            "track-guidance",
            params={"agents": 200, "occupancy": "swarm", "slip": 0.0},
            notes=_NOTE_T,
        ),
    )
}
