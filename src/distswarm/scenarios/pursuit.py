"""The Ch. 3 scenarios (Figs. 3.7-3.11) and their claims.

The thesis gives only φ_E(0) = 0.7 and φ_T = 1.25 (Fig. 3.9-3.10); R_pz = 1,
v_e = 1, γ = 2, the turn-rate limits, Δt = 0.1, N = 20, the starts and the
navigation-function gains are distswarm's choice (reading notes), written in
each scenario's ``notes``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..avoidance.cone import closest_approach
from ..params import HijackParams
from ..pursuit.guard import guard_set
from ..sim.hijack import hijack_metrics, run_hijack
from ..sim.navigation import run_navigation
from .claims import Claim

__all__ = ["PURSUIT_SCENARIOS", "PursuitScenario", "guard_set_of", "run_pursuit_scenario"]

HEADING_TOLERANCE = 0.02  #: rad, for "holds φ_T"
HOLD = 20.0  #: s, the final window over which φ_T must hold


@dataclass(frozen=True)
class PursuitScenario:
    """A Ch. 3 run: ``kind`` "hijack" (unicycles, MPC) or "navigation" (§3.5).

    Parameters
    ----------
    name : str
        Registry key, e.g. ``"fig3.9"``.
    group : str
        The figure it belongs to (figures and group claims are per group).
    reference : str
        Thesis section / figure / equations.
    title : str
        One line for plots and tables.
    kind : {"hijack", "navigation"}
        The run: the hijack (:func:`distswarm.sim.run_hijack`) or the §3.5
        navigation-function run (:func:`distswarm.sim.navigation.run_navigation`).
    params : dict
        The run's parameters: overrides of :class:`~distswarm.params.HijackParams`
        for a hijack, the keyword arguments of ``run_navigation`` for a navigation run.
    behavior : str
        The kind of scenario ``distswarm reproduce`` dispatches on (``"pursuit"``).
    notes : str
        Choices the thesis leaves open.
    """

    name: str
    group: str
    reference: str
    title: str
    kind: str = "hijack"
    params: dict = field(default_factory=dict)
    behavior: str = "pursuit"
    notes: str = ""

    def as_dict(self) -> dict:
        """The scenario as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name.
        """
        return asdict(self)

    def run(self):
        """Run the scenario.

        Returns
        -------
        UnicycleResult or tuple of NavigationRun
            A hijack's run; for a navigation scenario, the herded run and its
            baseline (the same start with the pursuer still, ``herd=False``).
        """
        if self.kind == "navigation":
            return run_navigation(**self.params), run_navigation(**{**self.params, "herd": False})
        return run_hijack(HijackParams.from_dict(self.params, source=f"scenario {self.name}"))


_NOTE = (
    "The thesis gives φ_E(0) = 0.7 and φ_T = 1.25 only. R_pz = 1, v_e = 1, evader gain γ = 2, "
    "turn limit 1 rad/s, cone margin 5 %, pursuer v_p ≤ 1 and |ω_p| ≤ 2, Δt = 0.1, N = 20 and "
    "the starts are our choice."
)
_NAV = dict(
    q_e0=[0.0, 0.0],
    q_p0=[-1.0, -1.0],
    q_G=[10.0, 0.0],
    target_center=[6.0, 3.0],
    target_radius=1.0,
    k_ca=1.0,
    k_g=1.0,
    v_max=2.0,
    v_p=2.0,
    dt=0.05,
    steps=400,
)

PURSUIT_SCENARIOS = {
    sc.name: sc
    for sc in (
        PursuitScenario(
            "fig3.7",
            "fig3.7",
            "§3.4.1, Figs. 3.7-3.8",
            "approaching manoeuvre, then forcing",
            params=dict(
                approach=True,
                start="pose",
                start_x=6.0,
                start_y=-3.0,
                start_heading=0.0,
                v_p=0.5,
                method="nlp",
            ),
            notes=_NOTE + " The pursuer starts 6 ahead and 3 to the right, parallel, at v_p = 0.5.",
        ),
        PursuitScenario(
            "fig3.9",
            "fig3.9",
            "§3.4.2, Figs. 3.9-3.10",
            "forcing manoeuvre (nonlinear MPC)",
            params=dict(method="nlp"),
            notes=_NOTE
            + " The pursuer starts on the guard set C at distance 3, relative heading π − 0.5.",
        ),
        PursuitScenario(
            "fig3.9-ltv",
            "fig3.9",
            "§3.3.3.2, eqs. (3.27)-(3.29)",
            "forcing manoeuvre (LTV MPC, a QP)",
            params=dict(method="ltv"),  # the default MPC, said here as fig3.9 says its own
            notes=_NOTE
            + " As fig3.9, with the LTV MPC (eqs. 3.27-3.28: a QP per period, the model "
            "linearised along the shifted previous solution).",
        ),
        PursuitScenario(
            "fig3.11",
            "fig3.11",
            "§3.5, Fig. 3.11, eq. (3.31)",
            "navigation-function evader herded into a target disc",
            kind="navigation",
            params=_NAV,
            notes="Eq. (3.31) as read in the notes; gains, speeds, goal, disc and the herding "
            "pursuer "
            "(distswarm.avoidance.navigation.herding_point) are our choice.",
        ),
    )
}


def guard_set_of(p: dict) -> tuple[np.ndarray, int]:
    """The guard set C of a hijack's set-up (Fig. 3.6), and how many of its poses fail a check.

    Poses ``(x', y', φ')`` in the evader's frame (closing branch) on a grid of 30
    distances in ``[1.2 R, 5 R_pz]`` × 72 relative headings, for the run's ``v_e``, its
    pursuer speed ``v_p`` and the evader's cone radius ``R = R_pz·(1 + margin)``. The
    check does not use the guard formula: at each pose the evader's heading (0 in this
    frame) must be an end of B_ep by the closest approach of straight-line motion
    (eqs. 3.5-3.7): on side +1 (tangent λ_f) the heading 1e-5 rad clockwise of it
    collides and the one counter-clockwise does not; mirrored on side −1.

    Parameters
    ----------
    p : dict
        The run's parameters (``HijackParams.to_dict()``).

    Returns
    -------
    poses : ndarray (k, 3)
        The poses of C.
    failed : int
        How many of them fail the check.
    """
    v_e, v_p = float(p["v_e"]), float(p["v_p"])
    R = float(p["R_pz"]) * (1.0 + float(p["margin"]))
    poses = guard_set(
        np.linspace(1.2 * R, 5.0 * float(p["R_pz"]), 30),
        np.linspace(-math.pi, math.pi, 72, endpoint=False),
        v_e,
        v_p,
        R,
        side=int(p["side"]),
    )
    failed, s = 0, int(p["side"])
    for x, y, ph in poses:
        vp = v_p * np.array([math.cos(ph), math.sin(ph)])
        inside, outside = (
            closest_approach([x, y], v_e * np.array([math.cos(b), math.sin(b)]) - vp).distance < R
            for b in (-s * 1e-5, s * 1e-5)
        )
        failed += not (inside and not outside)
    return poses, failed


def _hijack_claims(sc: PursuitScenario, res) -> list[Claim]:
    m = hijack_metrics(res, tolerance=HEADING_TOLERANCE, hold=HOLD)
    p = res.parameters
    out = [
        Claim(
            sc.name,
            sc.reference,
            f"the pursuer turns the evader to φ_T = {p['phi_T']:g} and holds it there",
            f"abs(φ_e − φ_T) <= {HEADING_TOLERANCE:g} rad over the last {HOLD:g} s: max "
            f"{m['max_heading_error_hold']:.2e}, mean {m['mean_heading_error_hold']:.2e}; within "
            f"tolerance from t = {m['capture_time']:.1f} s on (φ_e(0) = {p['phi_E']:g})",
            m["captured"],
            m["max_heading_error_hold"],
        ),
        Claim(
            sc.name,
            "Definition 1",
            "the evader never loses separation from the pursuer",
            f"smallest distance {m['min_distance']:.4f} (R_pz = {p['R_pz']:g})",
            m["separation_kept"],
            m["min_distance"],
        ),
        Claim(
            sc.name,
            "§3.3.3",
            "the MPC runs within the control period, every solve after the first",
            f"{m['solves']} solves ({p['method']}): mean {1e3 * m['mean_solve_time']:.1f} ms, "
            f"p99 {1e3 * m['p99_solve_time_warm']:.1f} ms and worst "
            f"{1e3 * m['max_solve_time_warm']:.1f} ms after the first (cold start "
            f"{1e3 * float(res.info['solve_time'][0, 1]):.0f} ms) "
            f"for Δt = {1e3 * p['dt']:.0f} ms; {m['failed_solves']} solves did not succeed, "
            f"{m['backups']} backup manoeuvres",
            bool(m["max_solve_time_warm"] < p["dt"]),
            m["max_solve_time_warm"] / p["dt"],
        ),
    ]
    if p.get("start") == "guard":
        poses, failed = guard_set_of(p)
        out.append(
            Claim(
                sc.name,
                "§3.3.1, eqs. (3.16)-(3.20), Fig. 3.6",
                "at every pose of the guard set C the evader's heading is a boundary of B_ep",
                f"{len(poses)} poses of C (v_p = {p['v_p']:g}, distances up to 5 R_pz); "
                f"{failed} fail the check by the closest approach of straight-line motion "
                "(a heading 1e-5 rad to the arc's side collides, to the other not)",
                failed == 0,
                float(failed),
            )
        )
    if p.get("approach"):
        gap = res.info["gap"][:, 1]
        mode = res.info["mode"][:, 1]
        k = int(np.argmax(mode == 1)) if np.any(mode == 1) else -1
        at = abs(gap[k]) if k > 0 else math.nan
        before = gap[k - 1] if k > 0 else math.nan
        out.append(
            Claim(
                sc.name,
                "§3.3.1, eq. (3.20)",
                "the approaching MPC brings the pair to the guard set C, where the evader "
                "switches to ν = 1",
                f"switch at t = {m['switch_time']:.1f} s, {at:.3f} rad past C (the angle from φ0 "
                f"to B_ep's boundary; {gap[0]:.3f} at the start, {before:.3f} one period before: "
                f"B_ep moves with the "
                f"pursuer's velocity, so C is crossed in one period when the pursuer speeds up)",
                bool(k > 0 and at < 0.1),
                float(at),
            )
        )
    return out


def _navigation_claims(sc: PursuitScenario, herded, alone) -> list[Claim]:
    r = sc.params["target_radius"]
    return [
        Claim(
            sc.name,
            sc.reference,
            "the pursuer steers the navigation-function evader into the target set",
            f"herded: inside T at t = {herded.time_in_target:.2f} s (closest "
            f"{herded.min_target_distance:.3f} from T's centre, radius {r:g}); alone it passes "
            f"{alone.min_target_distance:.3f} from the centre",
            bool(herded.reached_target and not alone.reached_target),
            herded.min_target_distance,
        )
    ]


def run_pursuit_scenario(sc: PursuitScenario):
    """The scenario's run(s) and its claims.

    Parameters
    ----------
    sc : PursuitScenario
        The scenario, e.g. one of :data:`PURSUIT_SCENARIOS`.

    Returns
    -------
    runs : UnicycleResult or tuple of NavigationRun
        For ``kind="hijack"`` the :func:`~distswarm.sim.hijack.run_hijack` result;
        for ``kind="navigation"`` ``(herded, alone)``, the herded run carrying the
        pursuer-still run as its baseline. Each records ``sc.as_dict()`` under
        ``parameters["scenario"]``.
    claims : list of Claim
        The scenario's claims, checked against the run(s).
    """
    if sc.kind == "navigation":
        herded, alone = sc.run()
        herded.parameters["scenario"] = alone.parameters["scenario"] = sc.as_dict()
        herded = herded.with_baseline(alone)  # its file holds what its claim compares
        return (herded, alone), _navigation_claims(sc, herded, alone)
    res = sc.run()
    res.parameters["scenario"] = sc.as_dict()
    return res, _hijack_claims(sc, res)
