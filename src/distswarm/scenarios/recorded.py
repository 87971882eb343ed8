"""A recorded run's title, metrics and claims, from the run (or its file) alone.

``distswarm run <system>`` prints and saves what these functions compute, and
``distswarm plot FILE`` / ``distswarm check FILE`` call them on the loaded
file, so the two agree exactly when the file holds everything the run had.
Every run kind dispatches on its ``system`` (:mod:`distswarm.records`).
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from .claims import Claim, check_claims

__all__ = ["run_claims", "run_metrics_of", "run_title", "scenario_of"]


def scenario_of(res):
    """The :class:`~distswarm.scenarios.Scenario` a swarm run recorded, or None.

    Parameters
    ----------
    res : RecordedRun
        A swarm run; its ``parameters["scenario"]`` is read.

    Returns
    -------
    Scenario or None
        None when the run recorded no scenario table (none, or a bare name as in
        format 1).
    """
    from .registry import Scenario

    d = res.parameters.get("scenario")
    if not isinstance(d, dict):  # none, or a bare name (format 1)
        return None
    return Scenario(**{**d, "claims": tuple(d["claims"])})


def run_title(res) -> str:
    """The one-line title of a run's figure.

    Parameters
    ----------
    res : RecordedRun
        A run, or one loaded from its file; dispatched on ``res.system``.

    Returns
    -------
    str
        The recorded scenario's title, or one made from the system and its
        parameters.

    Raises
    ------
    ParameterError
        If ``res.system`` is none of the known systems (and no scenario is recorded).
    """
    p, system = res.parameters, res.system
    if isinstance(p.get("scenario"), dict):  # a registered scenario's run
        return str(p["scenario"]["title"])
    if system in ("aggregation", "leader-follower", "swarm"):
        return f"{system}, n = {res.n}"
    if system == "consensus":
        return f"consensus ({p.get('graph', 's-disk')} graph), n = {res.n}"
    if system == "vicsek":
        return f"Vicsek, N = {p['n']}, eta = {p['eta']:g}"
    if system == "flocking":
        return f"Olfati-Saber flocking, n = {res.n}" + (", gamma-agent" if p["gamma"] else "")
    if system == "track-guidance":
        return f"guidance from PMAP estimates, N = {p['agents']}, {p['occupancy']} occupancy"
    if system == "guidance":
        return f"probabilistic guidance, N = {p['agents']}, {p['target']} target"
    if system == "localization" and p.get("kind") == "robotarium":
        return f"the Robotarium's bumps, N = {p['agents']}, robot 0"
    if system == "localization":
        return f"{p['measurements']} bumps, N = {p['agents']}"
    if system == "pursuit":
        return f"hijack, {p['method']} MPC"
    if system == "avoidance":
        return f"encounter, seed {res.seed}"
    if system == "navigation":
        return "navigation-function evader (eq. 3.31)" + ("" if p.get("herd", True) else ", alone")
    if system == "large":
        return f"large swarm, n = {p['n']}, s/r = {p['s'] / p['r']:g}"
    raise ParameterError(f"no title for a run of system {system!r}")


def run_metrics_of(res, behavior=None) -> dict:
    """The scalars ``distswarm run`` reports for the run's system.

    ``behavior``: the behaviour of a swarm run, where the caller has it (the
    default rebuilds it from the run's record, :meth:`SimulationResult.behavior`).

    Parameters
    ----------
    res : RecordedRun
        A run, or one loaded from its file; dispatched on ``res.system``.
    behavior : optional
        As above; used only for a leader-follower run's ``leader_metrics``.

    Returns
    -------
    dict
        ``{"metrics": ...}`` (and ``"leader_metrics"`` for a leader-follower
        run); for a large run ``"first"``, ``"last"`` and ``"components"``.

    Raises
    ------
    ParameterError
        If ``res.system`` is none of the known systems.
    """
    system = res.system
    if system in ("vicsek", "flocking", "guidance", "track-guidance"):
        from ..sim.baselines import baseline_metrics

        return {"metrics": baseline_metrics(res)}
    if system in ("aggregation", "leader-follower", "swarm", "consensus"):
        from ..sim.metrics import leader_metrics, run_metrics

        out = {"metrics": run_metrics(res)}
        if system == "leader-follower":
            out["leader_metrics"] = leader_metrics(res, behavior or res.behavior())
        return out
    if system == "localization":
        from ..sim.localization import localization_metrics

        return {"metrics": localization_metrics(res)}
    if system == "pursuit":
        from ..sim.hijack import hijack_metrics

        return {"metrics": hijack_metrics(res)}
    if system == "avoidance":
        from ..sim.encounters import encounter_metrics

        return {"metrics": encounter_metrics(res)}
    if system == "navigation":
        m = {
            "reached_target": res.reached_target,
            "time_in_target": res.time_in_target,
            "min_target_distance": res.min_target_distance,
        }
        if res.baseline is not None:
            m["baseline_min_target_distance"] = res.baseline.min_target_distance
        return {"metrics": m}
    if system == "large":
        m = res.metrics
        return {
            "first": {k: float(v[0]) for k, v in m.items()},
            "last": {k: float(v[-1]) for k, v in m.items()},
            "components": {"first": int(res.components[0]), "last": int(res.components[-1])},
        }
    raise ParameterError(f"no metrics for a run of system {system!r}")


def run_claims(res, behavior=None) -> list[Claim]:
    """The thesis claims that one run can check, evaluated on it.

    ``behavior`` as for :func:`run_metrics_of`.

    A swarm run checks the claims of the scenario it recorded (none when it
    recorded none, as a bare :func:`distswarm.simulate` call); a hijack the
    claims of §3.3 (:func:`distswarm.scenarios.pursuit`); an encounter
    Definition 1; a localization run that the PMAP estimate beats the prior
    alone (the claims over 200 seeds need their 200 runs: ``distswarm
    reproduce``); a navigation run that the evader entered T; a large run none.

    Parameters
    ----------
    res : RecordedRun
        A run, or one loaded from its file; dispatched on ``res.system``.
    behavior : optional
        The behaviour of a swarm run, where the caller has it (default rebuilt
        from the run's record, :meth:`SimulationResult.behavior`).

    Returns
    -------
    list of Claim
        The claims, each with whether it holds on this run.

    Raises
    ------
    ParameterError
        If ``res.system`` is none of the known systems.
    """
    system = res.system
    if system in ("consensus", "vicsek", "flocking", "guidance", "track-guidance"):
        from .baselines import baseline_claims

        recorded = res.parameters.get("scenario")
        name = str(recorded.get("name", "run")) if isinstance(recorded, dict) else "run"
        return baseline_claims(res, name)
    if system in ("aggregation", "leader-follower", "swarm"):
        sc = scenario_of(res)
        return [] if sc is None else check_claims(res, sc, behavior or res.behavior())
    recorded = res.parameters.get("scenario")
    name = str(recorded.get("name", "run")) if isinstance(recorded, dict) else "run"
    if system == "pursuit":
        from .pursuit import PursuitScenario, _hijack_claims

        if isinstance(recorded, dict):
            sc = PursuitScenario(**recorded)
        else:
            sc = PursuitScenario(name, "run", "§3.3, Fig. 3.9", "")
        return _hijack_claims(sc, res)
    if system == "localization":
        from .localization import single_run_claim

        return [single_run_claim(res, name, res.seed)]
    if system == "avoidance":
        m = run_metrics_of(res)["metrics"]  # encounter_metrics
        R = res.parameters["R_pz"]
        return [
            Claim(
                name,
                "Definition 1",
                "the evader keeps its separation R_pz from every intruder",
                f"smallest distance {m['min_distance']:.4f} (R_pz = {R:g})",
                m["separation_kept"],
                m["min_distance"],
            )
        ]
    if system == "navigation":
        if isinstance(recorded, dict) and res.baseline is not None:  # a reproduce scenario's
            from .pursuit import PursuitScenario, _navigation_claims

            return _navigation_claims(PursuitScenario(**recorded), res, res.baseline)
        t = res.time_in_target
        when = "never inside T" if math.isnan(t) else f"inside T at t = {t:.2f} s"
        return [
            Claim(
                name,
                "§3.5",
                "the evader enters the target set T",
                f"{when} (closest {res.min_target_distance:.3f} from its centre, radius "
                f"{res.parameters['target_radius']:g})",
                res.reached_target,
                res.min_target_distance,
            )
        ]
    if system == "large":
        return []
    raise ParameterError(f"no claims for a run of system {system!r}")
