"""Task kinds a sweep can run: a function of (parameters, seed) returning one row.

A task kind declares its parameters with defaults and types; a sweep spec that
names any other parameter is refused with the list of valid names. A task is
pure: the same parameters and seed give the same row on any worker.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validate import check_type
from ..params import (
    AggregationParams,
    ComparisonParams,
    ConsensusParams,
    CriticalSpeedParams,
    EncounterParams,
    FlockingParams,
    GuidanceParams,
    HijackParams,
    LeaderFollowerParams,
    LocalizationParams,
    TrackGuidanceParams,
    VicsekParams,
)

__all__ = [
    "TASKS",
    "TaskKind",
    "aggregation_task",
    "baseline_task",
    "comparison_task",
    "critical_speed_task",
    "encounter_task",
    "feedback_steady_state",
    "hijack_task",
    "leader_step_task",
    "localization_task",
]


@dataclass(frozen=True)
class TaskKind:
    """A runnable task kind: its function, parameter defaults and types.

    Parameters
    ----------
    name : str
        The kind's key in :data:`TASKS`, the ``task`` of a sweep spec.
    func : callable
        ``func(params, seed) -> dict``: runs one task and returns its row.
    defaults : dict
        Every parameter the function takes, with its default value.
    types : dict
        The type (or tuple of types) each parameter's value must have.
    schema : dict
        Metric column -> pandas dtype of the row, in order.
    system : type, optional
        The system's parameter class in :mod:`distswarm.params`, whose fields check the
        task's parameters (default None: the kind checks its own).
    """

    name: str
    func: Callable[[dict, int], dict]
    defaults: dict
    types: dict
    schema: dict  #: metric column -> pandas dtype, in order
    system: type | None = None  #: the system's parameter class (distswarm.params)

    @property
    def columns(self) -> tuple[str, ...]:
        """Metric columns the function returns."""
        return tuple(self.schema)

    @property
    def parameters(self) -> list[str]:
        """The names of the parameters the function takes, in the defaults' order."""
        return list(self.defaults)

    def check(self, name: str, value) -> None:
        """Raise :class:`ParameterError` if ``value`` has the wrong type for ``name``.

        Parameters
        ----------
        name : str
            A parameter of the kind, a key of ``types``.
        value : object
            The value given for it.
        """
        check_type(name, value, self.types[name])


AGGREGATION_SCHEMA = {
    "status": "string",
    "converged": "boolean",
    "connected_kept": "boolean",
    "connectivity_losses": "Int64",
    "final_potential": "Float64",
    "edges": "Int64",
    "edges_minus_2n3": "Int64",
    "min_distance": "Float64",
    "time_to_converge": "Float64",
    "final_time": "Float64",
    "edge_switches": "Int64",
    "rigid": "boolean",
}


def aggregation_task(params: dict, seed: int) -> dict:
    """The aggregation protocol from a random connected start (thesis Ch. 4).

    Parameters: ``n``, ``r``, ``s_over_r``, ``method``, ``dt``, ``t_final``,
    ``tol``. The start is :func:`distswarm.random_connected` with
    ``numpy.random.default_rng(seed)``, the same as
    ``distswarm run aggregation --seed SEED``.

    Returns one row: ``status``, ``converged``, ``connected_kept`` (connected
    at every record), ``connectivity_losses``, ``final_potential`` (eq. 4.8),
    ``edges`` (m*), ``edges_minus_2n3``, ``min_distance`` (over the run),
    ``time_to_converge`` (NaN if it did not), ``final_time``,
    ``edge_switches``, ``rigid`` (rank R(x*) = 2n − 3).

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["aggregation"].defaults``, the sweep's defaults; each that is
        a field of :class:`distswarm.params.AggregationParams` is checked by it, and its
        meaning, unit, bounds and default are that field's (``AggregationParams.info()``,
        or ``distswarm run ... --help``).
    seed : int
        Seeds ``numpy.random.default_rng`` for the start and is passed to
        :func:`distswarm.simulate`.

    Returns
    -------
    dict
        The row above (the columns of ``AGGREGATION_SCHEMA``); ``rigid`` is None
        where the rank was not computed (n > 2000).

    Raises
    ------
    ParameterError
        If a parameter is of the wrong type, out of bounds or not a valid choice.
    """
    from ..behaviors import Aggregation
    from ..initial import random_connected
    from ..sim import Status, simulate
    from ..sim.metrics import run_metrics

    AggregationParams.from_dict(dict(params))  # bounds, choices
    n, r = params["n"], params["r"]
    s = params["s_over_r"] * r
    x0 = random_connected(n, r=r, s=s, rng=np.random.default_rng(seed))
    res = simulate(
        Aggregation(r=r, s=s),
        x0,
        method=params["method"],
        dt=params["dt"],
        t_final=params["t_final"],
        tol=params["tol"],
        seed=seed,
    )
    m = run_metrics(res)
    conv = res.status is Status.CONVERGED
    return {
        "status": res.status.value,
        "converged": conv,
        "connected_kept": m["connected"],
        "connectivity_losses": m["connectivity_losses"],
        "final_potential": m["final_potential"],
        "edges": m["edges"],
        "edges_minus_2n3": m["edges"] - m["two_n_minus_3"],
        "min_distance": m["min_distance"],
        "time_to_converge": m["final_time"] if conv else math.nan,
        "final_time": m["final_time"],
        "edge_switches": m["edge_switches"],
        # run_metrics skips the dense rank above n = 2000: then unknown (NA)
        "rigid": m["rigidity_rank"] == m["two_n_minus_3"] if "rigidity_rank" in m else None,
    }


CENTRALITY_RULES = ("degree", "closeness", "eigenvector")
FEEDBACK_FACTORS = (1, 2, 4)

CRITICAL_SCHEMA = {
    "status": "string",
    "start_connected": "boolean",
    "leader": "Int64",
    "leader_degree": "Int64",
    "critical_speed": "Float64",
    "upper": "Float64",
    "runs": "Int64",
    "steady": "boolean",
    "time_to_disconnect": "Float64",
    "broken_at_leader": "boolean",
    **{f"feedback_kept_{k}x": "boolean" for k in FEEDBACK_FACTORS},
    **{f"critical_speed_{rule}": "Float64" for rule in CENTRALITY_RULES},
    **{f"leader_degree_{rule}": "Int64" for rule in CENTRALITY_RULES},
}


def critical_speed_task(params: dict, seed: int) -> dict:
    """The stubborn leader's critical step speed, and the feedback leader above it (§5.3).

    The start is :func:`distswarm.sim.leader.aggregated_start` (a random
    connected swarm run to rest by the aggregation protocol) with
    ``numpy.random.default_rng(seed)``; the leader is then drawn uniformly from
    the same generator (the thesis' random leader). Parameters: ``n``, ``r``,
    ``s_over_r``, ``t_final`` (horizon of each run), ``tol``, ``rel_tol`` (of
    the bisection), ``compare_centrality``.

    Row: ``critical_speed`` and ``upper`` (:func:`distswarm.sim.leader.critical_speed`,
    heading 0), ``runs``, ``steady``, ``time_to_disconnect`` and
    ``broken_at_leader`` of the slowest failing run; ``feedback_kept_kx``:
    whether the feedback leader (eq. 5.10) keeps connectivity at k times
    ``upper``, a speed where the stubborn leader loses it; with
    ``compare_centrality``, ``critical_speed_<rule>`` for the most central
    leader by degree, closeness and eigenvector centrality on the same start
    (§7.2), else missing.

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["critical_speed"].defaults``, the sweep's defaults; each that is
        a field of :class:`distswarm.params.CriticalSpeedParams` is checked by it, and its
        meaning, unit, bounds and default are that field's (``CriticalSpeedParams.info()``,
        or ``distswarm run ... --help``).
    seed : int
        Seeds the one ``numpy.random.default_rng`` that draws the start, then the
        leader.

    Returns
    -------
    dict
        The row above (the columns of ``CRITICAL_SCHEMA``), with ``status``,
        ``start_connected``, ``leader`` and ``leader_degree`` (and
        ``leader_degree_<rule>``) besides; ``feedback_kept_kx`` (k = 1, 2, 4) is
        None when ``upper`` is not finite.

    Raises
    ------
    ParameterError
        If a parameter is of the wrong type or out of bounds.
    """
    from ..behaviors import choose_leader
    from ..graphs.proximity import proximity_edges
    from ..sim.leader import aggregated_start, critical_speed, keeps_connectivity

    CriticalSpeedParams.from_dict(dict(params))
    n, r = params["n"], params["r"]
    s = params["s_over_r"] * r
    rng = np.random.default_rng(seed)
    x0, agg = aggregated_start(n, r=r, s=s, rng=rng)
    ell = choose_leader(x0, s=s, rule="random", rng=rng)
    edges = proximity_edges(x0, s)
    degree = np.bincount(edges.ravel(), minlength=n)
    opts = dict(r=r, s=s, t_final=params["t_final"], tol=params["tol"], rel_tol=params["rel_tol"])
    row = dict.fromkeys(CRITICAL_SCHEMA)
    row.update(status="ok", start_connected=bool(agg.connected.all()), leader=ell)
    row["leader_degree"] = int(degree[ell])
    c = critical_speed(x0, leader=ell, **opts)
    row.update({k: c[k] for k in ("critical_speed", "upper", "runs", "steady")})
    row["time_to_disconnect"] = c["time_to_disconnect"]
    row["broken_at_leader"] = c["broken_at_leader"]
    if math.isfinite(c["upper"]):
        for k in FEEDBACK_FACTORS:
            kept, _ = keeps_connectivity(
                x0,
                r=r,
                s=s,
                leader=ell,
                mode="feedback",
                speed=k * c["upper"],
                t_final=params["t_final"],
                tol=params["tol"],
            )
            row[f"feedback_kept_{k}x"] = kept
    if params["compare_centrality"]:
        for rule in CENTRALITY_RULES:
            lead = choose_leader(x0, s=s, rule=rule)
            row[f"critical_speed_{rule}"] = critical_speed(x0, leader=lead, **opts)[
                "critical_speed"
            ]
            row[f"leader_degree_{rule}"] = int(degree[lead])
    return row


LEADER_MODES_ORDER = ("stubborn", "feedback", "mixed")
LEADER_STEP_SCHEMA = {
    "status": "string",
    "start_connected": "boolean",
    "leader": "Int64",
    **{f"kept_{m}": "boolean" for m in LEADER_MODES_ORDER},
    **{f"time_to_disconnect_{m}": "Float64" for m in LEADER_MODES_ORDER},
    **{f"velocity_error_{m}": "Float64" for m in LEADER_MODES_ORDER},
    **{f"followers_with_leader_{m}": "Float64" for m in LEADER_MODES_ORDER},
    "feedback_speed_ratio": "Float64",
    "steady_feedback": "boolean",
    "time_to_steady_feedback": "Float64",
    "steady_speed_ratio_feedback": "Float64",
}

#: how long a feedback run of the leader-step study may go on to reach its steady state
STEADY_HORIZON = 3000.0


def feedback_steady_state(behavior, result, *, tol: float, horizon: float = STEADY_HORIZON) -> dict:
    """A leader-follower run continued until it translates rigidly, and its speed there.

    The steady state is the runner's own, status ``converged``: every agent moves with
    the leader, ``max_i ‖u_i − u_ℓ‖ < tol`` (``LeaderFollower.equilibrium_speed``). A
    run that has not reached it is continued from its last positions; the reference
    must be a step from t = 0 (constant from then on), so that this is the same run,
    longer. The swarm's speed there is the centroid's, from the last two records.

    Parameters
    ----------
    behavior : distswarm.behaviors.LeaderFollower
        The behaviour of the run, its reference a :class:`~distswarm.behaviors.Step`
        from t = 0.
    result : SimulationResult
        The run so far (at least two records).
    tol : float, keyword-only
        The steady state's tolerance on ``max_i ‖u_i − u_ℓ‖`` (> 0).
    horizon : float, keyword-only
        The longest continuation, in the law's time units (default
        :data:`STEADY_HORIZON`).

    Returns
    -------
    dict
        ``steady`` (the steady state was reached with the graph connected at the run's
        last record and at every record after it), ``time`` (when, from the run's
        start; NaN where not steady; for a run that ended settled to ``tol`` but not
        declared so, its end, an upper bound) and ``speed_ratio`` (the centroid's speed
        there over ‖u_ref‖, from the last two records; NaN where not steady).

    Raises
    ------
    ParameterError
        If the reference is not a step from t = 0.
    """
    from ..behaviors import Step
    from ..errors import ParameterError
    from ..sim import simulate
    from ..sim.result import Status
    from ..sim.runner import DisconnectedStartWarning

    ref = behavior.reference
    if not isinstance(ref, Step) or ref.t0 != 0.0:
        raise ParameterError(
            f"the steady state is measured under a step from t = 0 only, got {ref!r}"
        )
    res, start, settled = result, 0.0, result.status is Status.CONVERGED
    connected = bool(result.connected[-1])
    if not settled:
        with warnings.catch_warnings():  # a split swarm: ``steady`` is False below
            warnings.simplefilter("ignore", DisconnectedStartWarning)
            more = simulate(behavior, res.final_positions, t_final=horizon, tol=tol, record_dt=10.0)
        settled = more.status is Status.CONVERGED
        connected = connected and bool(more.connected.all())
        if not (settled and more.times.size == 1):  # else settled right at the run's end:
            res, start = more, float(result.times[-1])  # the run's own records give the speed
    steady = settled and connected and res.times.size > 1
    if not steady:
        return {"steady": False, "time": math.nan, "speed_ratio": math.nan}
    v = (res.centroid[-1] - res.centroid[-2]) / (res.times[-1] - res.times[-2])
    return {
        "steady": True,
        "time": start + float(res.times[-1]),
        "speed_ratio": float(np.linalg.norm(v) / np.linalg.norm(ref.v)),
    }


def leader_step_task(params: dict, seed: int) -> dict:
    """The three leader architectures of §5.3 under one step, on the same start.

    Start and leader as in :func:`critical_speed_task`. Each mode runs the
    step ``speed`` (heading 0) for ``t_final`` (stopping early only if the swarm
    settles first). Row per mode:
    ``kept_<mode>`` (connected at every record), ``time_to_disconnect_<mode>``,
    ``velocity_error_<mode>`` (‖ẋ̂ − u_ref‖ at the end), and
    ``followers_with_leader_<mode>`` (fraction of followers in the leader's
    component at the end); ``feedback_speed_ratio``: the feedback *leader's*
    speed at ``t_final`` over ``speed``. Then the feedback run goes on from its end
    to its steady state (:func:`feedback_steady_state`, at most ``STEADY_HORIZON``
    more): ``steady_feedback``, ``time_to_steady_feedback`` (from t = 0; NaN if not
    reached) and
    ``steady_speed_ratio_feedback``, the swarm's centroid speed there over ``speed``.

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["leader_step"].defaults``, the sweep's defaults; each that is
        a field of :class:`distswarm.params.LeaderFollowerParams` is checked by it, and its
        meaning, unit, bounds and default are that field's (``LeaderFollowerParams.info()``,
        or ``distswarm run ... --help``).
    seed : int
        Seeds the one ``numpy.random.default_rng`` that draws the start, then the
        leader.

    Returns
    -------
    dict
        The row above (the columns of ``LEADER_STEP_SCHEMA``), with ``status``,
        ``start_connected`` and ``leader`` besides; ``time_to_disconnect_<mode>``
        is NaN where connectivity was kept.

    Raises
    ------
    ParameterError
        If a parameter is of the wrong type or out of bounds.
    """
    from ..behaviors import LeaderFollower, Step, choose_leader
    from ..sim import simulate
    from ..sim.leader import aggregated_start
    from ..sim.metrics import leader_metrics

    LeaderFollowerParams.from_dict(dict(params))
    n, r = params["n"], params["r"]
    s = params["s_over_r"] * r
    rng = np.random.default_rng(seed)
    x0, agg = aggregated_start(n, r=r, s=s, rng=rng)
    ell = choose_leader(x0, s=s, rule="random", rng=rng)
    row = dict.fromkeys(LEADER_STEP_SCHEMA)
    row.update(status="ok", start_connected=bool(agg.connected.all()), leader=ell)
    for mode in LEADER_MODES_ORDER:
        b = LeaderFollower(r=r, s=s, leader=ell, mode=mode, reference=Step.polar(params["speed"]))
        res = simulate(b, x0, t_final=params["t_final"], tol=params["tol"], record_dt=1.0)
        m = leader_metrics(res, b)
        row[f"kept_{mode}"] = m["connected"]
        row[f"time_to_disconnect_{mode}"] = (
            math.nan if m["time_to_disconnect"] is None else m["time_to_disconnect"]
        )
        row[f"velocity_error_{mode}"] = m["velocity_error"]
        row[f"followers_with_leader_{mode}"] = m["followers_with_leader"]
        if mode == "feedback":
            row["feedback_speed_ratio"] = m["leader_speed_final"] / params["speed"]
            st = feedback_steady_state(b, res, tol=params["tol"])
            row["steady_feedback"] = st["steady"]
            row["time_to_steady_feedback"] = st["time"]
            row["steady_speed_ratio_feedback"] = st["speed_ratio"]
    return row


LOCALIZATION_SCHEMA = {
    "status": "string",
    "accuracy": "Float64",
    "circular_error": "Float64",
    "smoothed_accuracy": "Float64",
    "viterbi_accuracy": "Float64",
    "prior_accuracy": "Float64",
    "prior_circular_error": "Float64",
    "chance": "Float64",
    "bump_rate": "Float64",
    "model_bump_rate": "Float64",
    "gain_over_prior": "Float64",
}


def localization_task(params: dict, seed: int) -> dict:
    """One localization run on the thesis' track (§6.3.1) and its scores.

    Parameters: ``agents``, ``epsilon``, ``steps``, ``robot_radius`` (the
    footprint; the collision area is π(2r)²), ``thickness``, ``measurements``
    (``model`` or ``microscopic``), ``start`` (``known`` or ``unknown``),
    ``filter_agents`` and ``filter_epsilon`` (what the filter believes; 0
    means the truth). Same as ``distswarm run localization --seed SEED``.

    Row: :func:`distswarm.localization.localization_metrics` and
    ``gain_over_prior`` (accuracy − prior-alone accuracy).

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["localization"].defaults``, the sweep's defaults; each that is
        a field of :class:`distswarm.params.LocalizationParams` is checked by it, and its
        meaning, unit, bounds and default are that field's (``LocalizationParams.info()``,
        or ``distswarm run ... --help``).
    seed : int
        Passed to :func:`distswarm.sim.localization.run_localization`, >= 0:
        ``numpy.random.default_rng(seed)`` draws everything.

    Returns
    -------
    dict
        ``status`` (``"ok"``), the metrics and ``gain_over_prior``: the columns of
        ``LOCALIZATION_SCHEMA``.

    Raises
    ------
    ParameterError
        If a parameter is of the wrong type, out of bounds or not a valid choice,
        or ``epsilon`` (or ``filter_epsilon``) exceeds the narrowest width.
    """
    from ..sim.localization import localization_metrics, run_localization

    res = run_localization(LocalizationParams.from_dict(dict(params)), seed=seed)
    m = localization_metrics(res)
    return {"status": "ok", **m, "gain_over_prior": m["accuracy"] - m["prior_accuracy"]}


HIJACK_SCHEMA = {
    "status": "string",
    "guard_distance": "Float64",
    "guard_heading": "Float64",
    "captured": "boolean",
    "final_heading_error": "Float64",
    "mean_heading_error_hold": "Float64",
    "max_heading_error_hold": "Float64",
    "min_distance": "Float64",
    "separation_kept": "boolean",
    "failed_solves": "Int64",
    "backups": "Int64",
    "forcing_fraction": "Float64",
    "lateral_offset": "Float64",
}


def hijack_start(params: dict, seed: int):
    """The run :func:`hijack_task` makes of ``params`` and ``seed``: ``(HijackParams, rng,
    guard_distance, guard_heading)``, for a study that runs the same starts otherwise
    (``studies/side-reading/``). See :func:`hijack_task` for the keys and the draw."""
    from ..errors import ParameterError
    from ..pursuit.guard import guard_pose

    geo_ss, run_ss = np.random.SeedSequence(seed).spawn(2)
    geo = np.random.default_rng(geo_ss)
    v_p = 0.8 * min(1.0, params["v_p_max"])
    defaults = HijackParams()
    R_ev = defaults.R_pz * (1.0 + defaults.margin)
    for _ in range(1000):
        d = float(geo.uniform(params["d_min"], params["d_max"]))
        psi = float(geo.uniform(-math.pi, math.pi))
        rel = guard_pose(d, psi, 1.0, v_p, R_ev)
        w = np.array([1.0 - v_p * math.cos(psi), -v_p * math.sin(psi)])
        if w @ rel[:2] > 0:
            break
    else:
        raise ParameterError(
            f"no closing guard pose drawn for d in [{params['d_min']}, {params['d_max']}]"
        )
    run = HijackParams(
        policy=params["policy"],
        v_p_max=params["v_p_max"],
        v_p=v_p,
        guard_distance=d,
        guard_heading=psi,
        method=params["method"],
        qp_solver=params["qp_solver"],
        horizon=params["horizon"],
        t_final=params["t_final"],
    )
    return run, np.random.default_rng(run_ss), d, psi


def hijack_task(params: dict, seed: int) -> dict:
    """The forcing attack (thesis §3.3-3.4) against one evader policy, from a random guard pose.

    Parameters: ``policy`` (the evader's, :data:`distswarm.avoidance.evader.POLICIES`),
    ``v_p_max`` (the pursuer's top speed over v_e = 1), ``method``, ``qp_solver`` and
    ``horizon`` of the forcing MPC, ``t_final``, ``tolerance`` and ``hold`` (captured: the evader's
    heading within ``tolerance`` of φ_T = 1.25 over the last ``hold`` seconds), and
    the range of the start: a pose of the guard set C at a distance uniform in
    ``[d_min, d_max]`` and a relative heading uniform on the circle, kept only if
    the pair is closing (so the boundary is ahead). The pursuer's model assumes the
    deterministic policy with the 5 % margin: it attacks the policy it expects.
    Solve times are not in the row (a row depends only on parameters and seed);
    they are measured by ``benchmarks/mpc_bench.py``.

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["hijack"].defaults``, the sweep's defaults; each that is
        a field of :class:`distswarm.params.HijackParams` is checked by it, and its
        meaning, unit, bounds and default are that field's (``HijackParams.info()``,
        or ``distswarm run ... --help``).
        Besides, four keys of the task's own, unchecked: ``tolerance`` (heading
        tolerance, rad) and ``hold`` (seconds) of "held at φ_T", and ``d_min``,
        ``d_max``, the range the guard distance is drawn from. The pursuer's
        speed for the run is ``0.8 * min(1, v_p_max)``.
    seed : int
        Spawns two ``numpy.random.SeedSequence`` children: one draws the guard
        pose, the other the run's randomness; also recorded as the run's seed.

    Returns
    -------
    dict
        ``status`` (``"ok"``), ``guard_distance`` and ``guard_heading`` (the
        drawn start) and the metrics of ``HIJACK_SCHEMA`` that
        :func:`distswarm.sim.hijack.hijack_metrics` returns.

    Raises
    ------
    ParameterError
        If no closing guard pose is drawn in 1000 tries, or a parameter of
        :class:`distswarm.params.HijackParams` is invalid.
    """
    from ..sim.hijack import hijack_metrics, run_hijack

    run, run_rng, d, psi = hijack_start(params, seed)
    res = run_hijack(run, rng=run_rng, seed=seed)
    m = hijack_metrics(res, tolerance=params["tolerance"], hold=params["hold"])
    return {
        "status": "ok",
        "guard_distance": d,
        "guard_heading": psi,
        **{k: m[k] for k in HIJACK_SCHEMA if k in m},
    }


ENCOUNTER_SCHEMA = {
    "status": "string",
    "min_distance": "Float64",
    "separation_kept": "boolean",
    "time_avoiding": "Float64",
    "max_heading_excursion": "Float64",
    "path_length": "Float64",
    "path_added": "Float64",
    "time_to_goal": "Float64",
    "blocked_steps": "Int64",
}


def encounter_task(params: dict, seed: int) -> dict:
    """The evader's cost of a defence: one random encounter with non-adversarial traffic.

    Parameters: ``policy``, ``intruders`` (straight-line, each on a collision
    course), ``t_final`` (long enough to reach the goal 40 ahead), ``dt``. Row:
    :func:`distswarm.avoidance.encounters.encounter_metrics` (separation, time
    avoiding, path added, time to goal).

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["encounter"].defaults``, the sweep's defaults; each that is
        a field of :class:`distswarm.params.EncounterParams` is checked by it, and its
        meaning, unit, bounds and default are that field's (``EncounterParams.info()``,
        or ``distswarm run ... --help``).
    seed : int
        Passed to :func:`distswarm.sim.encounters.run_encounter`: it seeds the
        ``numpy.random.default_rng`` that draws the encounter and the policy's
        randomness.

    Returns
    -------
    dict
        ``status`` (``"ok"``) and the metrics of ``ENCOUNTER_SCHEMA`` that the
        run's metrics hold.

    Raises
    ------
    ParameterError
        If a parameter is of the wrong type, out of bounds or not a valid choice.
    """
    from ..sim.encounters import encounter_metrics, run_encounter

    res = run_encounter(EncounterParams.from_dict(dict(params)), seed=seed)
    m = encounter_metrics(res)
    return {"status": "ok", **{k: m[k] for k in ENCOUNTER_SCHEMA if k in m}}


BASELINE_SCHEMAS = {
    "consensus": {
        "status": "string",
        "converged": "boolean",
        "connected_kept": "boolean",
        "min_distance": "Float64",
        "collisions": "Int64",
        "final_spread": "Float64",
        "final_time": "Float64",
    },
    "vicsek": {
        "status": "string",
        "order_final": "Float64",
        "order_mean_second_half": "Float64",
        "order_std_second_half": "Float64",
    },
    "flocking": {
        "status": "string",
        "deviation_energy": "Float64",
        "velocity_mismatch": "Float64",
        "connectivity": "Float64",
        "min_distance_over_run": "Float64",
        "cohesion": "Float64",
        "effort": "Float64",
    },
    "guidance": {
        "status": "string",
        "distance_final": "Float64",
        "predicted_final": "Float64",
        "floor": "Float64",
        "lambda2": "Float64",
    },
    "track-guidance": {
        "status": "string",
        "distance_final": "Float64",
        "distance_true_cell_final": "Float64",
        "accuracy_final": "Float64",
        "floor": "Float64",
    },
}


def baseline_task(system: str):
    """The sweep task of a Ch. 2 baseline ``system`` (consensus, vicsek, flocking, guidance):
    one run of ``distswarm run <system> --seed SEED`` with the row's parameters, and its
    metrics (the columns of ``BASELINE_SCHEMAS[system]``).

    Parameters
    ----------
    system : str
        A key of ``BASELINE_SCHEMAS``.

    Returns
    -------
    callable
        ``task(params, seed) -> dict``: ``params`` every key of the task kind's
        defaults, checked by the system's parameter dataclass; ``seed`` seeds the run.
    """
    from ..params import SYSTEMS

    cls = SYSTEMS[system]
    schema = BASELINE_SCHEMAS[system]

    def task(params: dict, seed: int) -> dict:
        from ..sim import baselines

        p = cls.from_dict(dict(params))
        res = getattr(baselines, "run_" + system.replace("-", "_"))(p, seed=seed)
        if system == "consensus":
            from ..sim.metrics import run_metrics

            m = run_metrics(res)
            x = res.positions[-1]
            return {
                "status": res.status.value,
                "converged": res.status.value == "converged",
                "connected_kept": m["connected"],
                "min_distance": float(res.min_distance.min()),
                "collisions": len(res.events_of("collision")),
                "final_spread": float(np.linalg.norm(x - x.mean(axis=0), axis=1).max()),
                "final_time": float(res.times[-1]),
            }
        m = baselines.baseline_metrics(res)
        return {"status": "ok", **{k: m[k] for k in schema if k in m}}

    task.__name__ = f"{system}_task"
    task.__qualname__ = task.__name__
    return task


COMPARISON_SCHEMA = {
    "status": "string",
    "collisions": "Int64",
    "min_distance": "Float64",
    "connected_kept": "boolean",
    "components_final": "Int64",
    "cohesion": "Float64",
    "deviation": "Float64",
    "effort": "Float64",
    "final_speed": "Float64",
    "sensing": "string",
}


def comparison_task(params: dict, seed: int) -> dict:
    """One run of the comparison study (issue 16, item 6): a law from the aggregation
    runs' random connected start (:func:`distswarm.sim.baselines.comparison_run`).

    Parameters
    ----------
    params : dict
        Every key of ``TASKS["comparison"].defaults``, checked by
        :class:`distswarm.params.ComparisonParams`.
    seed : int
        The start's seed: the same start for every law at one seed.

    Returns
    -------
    dict
        ``status`` (``"ok"``) and the columns of ``COMPARISON_SCHEMA``.
    """
    from ..sim.baselines import comparison_run

    return {"status": "ok", **comparison_run(ComparisonParams.from_dict(dict(params)), seed=seed)}


def _kind(name, func, system, keys, schema, extras=None) -> TaskKind:
    """A task kind whose parameters are ``keys`` of the system's dataclass (their
    defaults and types read from it, so that a sweep row replays with
    ``distswarm run``), plus task-only ``extras`` ``{name: (default, type)}``."""
    info = system.info()
    defaults = {k: info[k].default for k in keys}
    types = {k: info[k].type for k in keys}
    for k, (default, want) in (extras or {}).items():
        defaults[k], types[k] = default, want
    return TaskKind(name, func, defaults, types, schema, system=system)


_RUN = ("n", "r", "s_over_r")
TASKS: dict[str, TaskKind] = {
    "aggregation": _kind(
        "aggregation",
        aggregation_task,
        AggregationParams,
        (*_RUN, "method", "dt", "t_final", "tol"),
        AGGREGATION_SCHEMA,
    ),
    "critical_speed": _kind(
        "critical_speed",
        critical_speed_task,
        CriticalSpeedParams,
        tuple(CriticalSpeedParams.info()),
        CRITICAL_SCHEMA,
    ),
    "leader_step": _kind(
        "leader_step",
        leader_step_task,
        LeaderFollowerParams,
        (*_RUN, "speed", "t_final", "tol"),
        LEADER_STEP_SCHEMA,
    ),
    "localization": _kind(
        "localization",
        localization_task,
        LocalizationParams,
        tuple(LocalizationParams.info()),
        LOCALIZATION_SCHEMA,
    ),
    "hijack": _kind(
        "hijack",
        hijack_task,
        HijackParams,
        ("policy", "v_p_max", "method", "qp_solver", "horizon", "t_final"),
        HIJACK_SCHEMA,
        extras={
            "tolerance": (0.05, float),
            "hold": (5.0, float),
            "d_min": (2.0, float),
            "d_max": (5.0, float),
        },
    ),
    "encounter": _kind(
        "encounter",
        encounter_task,
        EncounterParams,
        ("policy", "intruders", "t_final", "dt"),
        ENCOUNTER_SCHEMA,
    ),
    "comparison": _kind(
        "comparison",
        comparison_task,
        ComparisonParams,
        tuple(ComparisonParams.info()),
        COMPARISON_SCHEMA,
    ),
    **{
        cls.system: _kind(
            cls.system,
            baseline_task(cls.system),
            cls,
            tuple(k for k in cls.info() if k != "backend"),
            BASELINE_SCHEMAS[cls.system],
        )
        for cls in (
            ConsensusParams,
            VicsekParams,
            FlockingParams,
            GuidanceParams,
            TrackGuidanceParams,
        )
    },
}
