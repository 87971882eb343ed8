"""The thesis' figures as named, declarative scenarios.

A scenario holds data only: parameters, the initial-condition recipe, the
thesis reference and the names of the claims it checks. :func:`run_scenario`
runs one; :mod:`distswarm.viz` draws it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..behaviors import Aggregation, LeaderFollower, Step, choose_leader
from ..errors import ParameterError
from ..initial import random_connected
from ..sim import SimulationResult, simulate
from .claims import Claim, check_claims

__all__ = [
    "SCENARIOS",
    "Scenario",
    "all_scenarios",
    "get_scenario",
    "make_behavior",
    "run_scenario",
    "scenario_setup",
]

AGGREGATION_CLAIMS = (
    "centroid",
    "continuous_potential",
    "edge_potential",
    "collisions",
    "connectivity",
    "equilibrium",
    "edge_count",
    "theorem4_dynamics",
    "theorem4_spectrum",
)
LEADER_CLAIMS = ("centroid_leader", "collisions")


@dataclass(frozen=True)
class Scenario:
    """A reproducible run of the thesis.

    Parameters
    ----------
    name : str
        Registry key, e.g. ``"fig4.4a"``.
    group : str
        The figure it belongs to (figures and group claims are per group).
    reference : str
        Thesis section / figure / equations.
    title : str
        One line for plots and tables.
    n : int
        Number of agents (a parameter of the aggregation run).
    s_over_r : float
        The sensing radius as a multiple of the desired distance, s/r.
    seed : int
        The seed of the one generator that draws the start (and the leader).
    r : float
        The desired inter-agent distance (default 1.0); ``s = s_over_r · r``.
    behavior : {"aggregation", "leader-follower"}
        The system run (default ``"aggregation"``).
    initial : {"random_connected", "hexagon", "aggregated"}
        Initial-condition recipe, seeded by ``numpy.random.default_rng(seed)``:
        :func:`distswarm.random_connected`; a centred regular hexagon of side
        ``r`` (n = 7) with Gaussian noise of standard deviation
        ``initial_noise · r`` on every coordinate; or ``"aggregated"``, a
        random connected start run to rest by the aggregation protocol
        (:func:`distswarm.sim.leader.aggregated_start`).
    initial_noise : float
        The hexagon's noise: its standard deviation in units of ``r`` (default 0).
    method : {"continuous", "discrete"}
        Passed to :func:`distswarm.simulate`.
    t_final : float
        Passed to :func:`distswarm.simulate`.
    tol : float
        Passed to :func:`distswarm.simulate`.
    claims : tuple of str
        Names of the checks in :mod:`distswarm.scenarios.claims`.
    notes : str
        Choices the thesis leaves open.
    mode : str
        Leader-follower only: the architecture (``mixed``, ``stubborn``, ``feedback``).
    speed : float
        Leader-follower only: the step speed of the reference.
    heading : float
        Leader-follower only: the step heading of the reference (radians).
    leader_rule : str
        Leader-follower only: how the leader is chosen
        (:func:`distswarm.behaviors.choose_leader`; ``"random"`` draws from the
        same generator, after the start).
    """

    name: str
    group: str
    reference: str
    title: str
    n: int
    s_over_r: float
    seed: int
    r: float = 1.0
    behavior: str = "aggregation"
    initial: str = "random_connected"
    initial_noise: float = 0.0
    method: str = "continuous"
    t_final: float = 300.0
    tol: float = 1e-6
    claims: tuple[str, ...] = AGGREGATION_CLAIMS
    notes: str = ""
    mode: str = ""
    speed: float = 0.0
    heading: float = 0.0
    leader_rule: str = "random"

    @property
    def s(self) -> float:
        """The sensing radius ``s = s_over_r · r``."""
        return self.s_over_r * self.r

    def as_dict(self) -> dict:
        """The scenario as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name, ``claims`` as a list.
        """
        d = asdict(self)
        d["claims"] = list(self.claims)
        return d


_N44 = 12
_NOTE44 = (
    "The thesis gives only s/r for Fig. 4.4; n = 12 and random connected initial "
    "conditions (distswarm.random_connected) are our choice."
)
_NOTE47 = "The thesis does not give s/r for Fig. 4.7; s/r = 1.3 is our choice."
_NOTE_HEX = (
    "Not a thesis figure: a test of Corollary 1's reading that equal separation needs "
    "m <= 2n − 3. A hexagon with its centre (a patch of the α-lattice) has n = 7, "
    "m = 12 > 11 edges of length r, all within s = 1.2 r and none of the √3 r "
    "diagonals."
)

_NOTE52 = (
    "The thesis gives no speeds, s/r or start for Fig. 5.2 / 5.4: s/r = 1.5, a start at "
    "rest (random connected, then aggregated), a random leader, heading 0 and the speeds "
    "0.02 r and 0.2 r (per unit time) are our choice; the low-speed run is 500 long because "
    "the swarm's velocity error decays slowly (about e^(-t/100))."
)
_LEADER = dict(
    n=12,
    s_over_r=1.5,
    seed=0,
    behavior="leader-follower",
    initial="aggregated",
    t_final=100.0,
    notes=_NOTE52,
)

SCENARIOS: dict[str, Scenario] = {
    sc.name: sc
    for sc in (
        Scenario(
            "fig4.4a",
            "fig4.4",
            "§4.2.2, Fig. 4.4(a)",
            "aggregation, s/r = 1.14",
            n=_N44,
            s_over_r=1.14,
            seed=0,
            notes=_NOTE44,
        ),
        Scenario(
            "fig4.4b",
            "fig4.4",
            "§4.2.2, Fig. 4.4(b)",
            "aggregation, s/r = 1.2, run 1",
            n=_N44,
            s_over_r=1.2,
            seed=0,
            notes=_NOTE44,
        ),
        Scenario(
            "fig4.4c",
            "fig4.4",
            "§4.2.2, Fig. 4.4(c)",
            "aggregation, s/r = 1.2, run 2",
            n=_N44,
            s_over_r=1.2,
            seed=1,
            notes=_NOTE44,
        ),
        Scenario(
            "fig4.4d",
            "fig4.4",
            "§4.2.2, Fig. 4.4(d)",
            "aggregation, s/r = 1.51",
            n=_N44,
            s_over_r=1.51,
            seed=0,
            notes=_NOTE44,
        ),
        Scenario(
            "fig4.7-n6",
            "fig4.7",
            "§4.4, Fig. 4.7(a),(c)",
            "aggregation, n = 6",
            n=6,
            s_over_r=1.3,
            seed=0,
            notes=_NOTE47,
        ),
        Scenario(
            "fig4.7-n12",
            "fig4.7",
            "§4.4, Fig. 4.7(b),(d)",
            "aggregation, n = 12",
            n=12,
            s_over_r=1.3,
            seed=0,
            notes=_NOTE47,
        ),
        Scenario(
            "cor1-hexagon",
            "cor1",
            "§4.2.3, Corollary 1",
            "aggregation from a perturbed centred hexagon",
            n=7,
            s_over_r=1.2,
            seed=0,
            initial="hexagon",
            initial_noise=0.05,
            notes=_NOTE_HEX,
        ),
        Scenario(
            "fig5.2a",
            "fig5.2",
            "§5.3.1, Fig. 5.2(a),(c)",
            "stubborn leader, low step speed",
            mode="stubborn",
            speed=0.02,
            claims=(*LEADER_CLAIMS, "velocity_tracking", "connectivity", "controllability"),
            **{**_LEADER, "t_final": 500.0},
        ),
        Scenario(
            "fig5.2b",
            "fig5.2",
            "§5.3.1, Fig. 5.2(b),(d)",
            "stubborn leader, high step speed",
            mode="stubborn",
            speed=0.2,
            claims=(*LEADER_CLAIMS, "connectivity_lost"),
            **_LEADER,
        ),
        Scenario(
            "fig5.4",
            "fig5.4",
            "§5.3.2, Fig. 5.4",
            "distance-feedback leader, high step speed",
            mode="feedback",
            speed=0.2,
            claims=(*LEADER_CLAIMS, "connectivity", "speed_adapted"),
            **_LEADER,
        ),
        Scenario(
            "eq5.3-mixed",
            "eq5.3",
            "§5.3.1, eqs. (5.2)-(5.3)",
            "mixed-input leader, high step speed",
            mode="mixed",
            speed=0.2,
            claims=("centroid_mixed", "collisions", "connectivity"),
            **_LEADER,
        ),
    )
}


def all_scenarios() -> dict:
    """Every registered scenario: the swarm runs, the Ch. 6 localization runs, the Ch. 3 runs,
    the Ch. 2 baselines.

    Returns
    -------
    dict
        Scenario name to its scenario (:class:`Scenario`,
        :class:`~distswarm.scenarios.localization.LocalizationScenario`,
        :class:`~distswarm.scenarios.pursuit.PursuitScenario` or
        :class:`~distswarm.scenarios.baselines.BaselineScenario`), in that order.
    """
    from .baselines import BASELINE_SCENARIOS
    from .localization import LOCALIZATION_SCENARIOS
    from .pursuit import PURSUIT_SCENARIOS

    return {**SCENARIOS, **LOCALIZATION_SCENARIOS, **PURSUIT_SCENARIOS, **BASELINE_SCENARIOS}


def get_scenario(name: str):
    """The registered scenario ``name``; a clear error lists the known ones.

    Parameters
    ----------
    name : str
        A key of :func:`all_scenarios`, e.g. ``"fig4.4a"``.

    Returns
    -------
    Scenario
        The registered scenario (the Ch. 6 and Ch. 3 registries' own kinds too).

    Raises
    ------
    ParameterError
        If ``name`` is not registered.
    """
    known = all_scenarios()
    try:
        return known[name]
    except KeyError:
        raise ParameterError(f"unknown scenario {name!r}; known: {', '.join(known)}") from None


def make_behavior(sc: Scenario, *, leader: int | None = None):
    """The behaviour object a scenario describes (``leader`` for leader-follower).

    Parameters
    ----------
    sc : Scenario
        Its ``behavior``, ``r`` and ``s`` (and for leader-follower ``mode``,
        ``speed`` and ``heading``, a step reference from t = 0).
    leader : int, optional, keyword-only
        The leader's agent index; required for ``"leader-follower"``, ignored
        for ``"aggregation"``. Default None.

    Returns
    -------
    Aggregation or LeaderFollower
        A new behaviour with the scenario's ``r`` and ``s``.

    Raises
    ------
    ParameterError
        If a leader-follower scenario gets no ``leader``, or ``sc.behavior`` is unknown.
    """
    if sc.behavior == "aggregation":
        return Aggregation(r=sc.r, s=sc.s)
    if sc.behavior == "leader-follower":
        if leader is None:
            raise ParameterError(f"scenario {sc.name!r} needs a leader index")
        ref = Step.polar(sc.speed, sc.heading)
        return LeaderFollower(r=sc.r, s=sc.s, leader=leader, mode=sc.mode, reference=ref)
    raise ParameterError(f"unknown behavior {sc.behavior!r} in scenario {sc.name!r}")


def scenario_setup(sc: Scenario):
    """The behaviour and initial positions of a scenario (seeded, reproducible).

    Parameters
    ----------
    sc : Scenario
        One generator, ``numpy.random.default_rng(sc.seed)``, draws the initial
        condition and then, for leader-follower, the leader (``sc.leader_rule``).

    Returns
    -------
    behavior : Aggregation or LeaderFollower
        As :func:`make_behavior`.
    x0 : ndarray, shape (n, 2)
        The initial positions.
    """
    rng = np.random.default_rng(sc.seed)
    x0 = initial_positions(sc, rng=rng)
    leader = None
    if sc.behavior == "leader-follower":
        leader = choose_leader(x0, s=sc.s, rule=sc.leader_rule, rng=rng)
    return make_behavior(sc, leader=leader), x0


def initial_positions(sc: Scenario, *, rng=None) -> np.ndarray:
    """The scenario's initial condition (seeded by ``sc.seed`` unless ``rng`` is given)."""
    rng = np.random.default_rng(sc.seed) if rng is None else rng
    if sc.initial == "aggregated":
        from ..sim.leader import aggregated_start

        return aggregated_start(sc.n, r=sc.r, s=sc.s, rng=rng)[0]
    if sc.initial == "random_connected":
        return random_connected(sc.n, r=sc.r, s=sc.s, rng=rng)
    if sc.initial == "hexagon":
        if sc.n != 7:
            raise ParameterError(f"initial='hexagon' needs n=7, got n={sc.n}")
        th = np.arange(6) * np.pi / 3
        x = np.vstack([[0.0, 0.0], sc.r * np.c_[np.cos(th), np.sin(th)]])
        return x + rng.normal(scale=sc.initial_noise * sc.r, size=x.shape)
    raise ParameterError(
        "initial must be 'random_connected', 'hexagon' or 'aggregated', got "
        f"initial={sc.initial!r} "
        f"in scenario {sc.name!r}"
    )


def run_scenario(sc: Scenario, *, progress=None) -> tuple[SimulationResult, list[Claim], object]:
    """Run a scenario and check its claims.

    Parameters
    ----------
    sc : Scenario
        Run with :func:`distswarm.simulate` using its ``method``, ``t_final``,
        ``tol`` and ``seed``, from :func:`scenario_setup`.
    progress : callable, optional, keyword-only
        Passed to :func:`distswarm.simulate`: called with the simulated time
        now and then. Default None.

    Returns
    -------
    result : SimulationResult
        The run; its ``parameters`` hold the scenario (``as_dict()``), ``r``, ``s``
        and ``s_over_r``.
    claims : list of Claim
        The checks ``sc.claims`` names that apply to the run, each saying whether it
        holds (:func:`~distswarm.scenarios.claims.check_claims`).
    behavior : Aggregation or LeaderFollower
        The behaviour object used.
    """
    behavior, x0 = scenario_setup(sc)
    res = simulate(
        behavior,
        x0,
        method=sc.method,
        t_final=sc.t_final,
        tol=sc.tol,
        seed=sc.seed,
        parameters={"scenario": sc.as_dict(), "r": sc.r, "s": sc.s, "s_over_r": sc.s_over_r},
        progress=progress,
    )
    return res, check_claims(res, sc, behavior), behavior
