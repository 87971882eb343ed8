"""The claims on the Robotarium (issue 19, item 4), measured on the simulator's run and
on distswarm's own simulation of the same scenario beside it: what unicycle dynamics,
the si-to-uni mapping and the wheels' limits change.

Each claim says how it could fail: a number measured on the run against a bound that a
wrong law, a lost robot or a saturation that broke the law would exceed.
"""

from __future__ import annotations

import numpy as np

from .arena import ARENA

__all__ = ["claims", "ideal_run", "table"]

#: Equilibrium: every robot slower than this at the end (m/s; 1 % of the robots' limit).
SETTLED = 0.01 * ARENA.max_linear_velocity
#: The centroid of the steered points may drift by this much (m): exact in the law (eq.
#: 4.7's terms cancel in pairs), broken only by the unicycles' lag and the saturation
#: (measured 0.3-1.1 mm over seeds 0-2).
DRIFT = 0.005
#: A leader's steered point may lag its reference by this much (m).
LAG = 0.05


def _sig(x: float) -> float:
    """Three significant digits (a value near zero stays visible: 5.5e-11, not 0.0)."""
    return float(f"{x:.3g}")


def _row(claim, value, holds, how):
    return {"claim": claim, "value": value, "holds": bool(holds), "fails_if": how}


def _turns_through_b_ep(res, R, speed0) -> tuple[int, int, int]:
    """(turns that entered B_ep from outside, steps that began inside it, steps checked):
    each moving, turning robot at each record, B_ep at R_pz of what it sensed there (the
    others' positions, and their speeds of the step before along their headings)."""
    from ..avoidance.cone import collision_headings
    from ..avoidance.deconfliction import turn_crosses
    from ..geometry import arc_contains

    P, V, W = res.poses, res.speed, res.turn_rate
    entered = inside = checked = 0
    sensed = np.full(res.n, float(speed0))
    for k in range(len(res.times) - 1):
        vel = sensed[:, None] * np.column_stack([np.cos(P[k, :, 2]), np.sin(P[k, :, 2])])
        for i in range(res.n):
            if not V[k, i] > 0 or W[k, i] == 0:
                continue
            others = np.arange(res.n) != i
            d = np.hypot(*(P[k, others, :2] - P[k, i, :2]).T)
            if np.any(d <= R):
                continue
            arcs = collision_headings(P[k, i, :2], V[k, i], P[k, others, :2], vel[others], R)
            checked += 1
            if arc_contains(arcs, P[k, i, 2]):
                inside += 1
                continue
            entered += turn_crosses(arcs, P[k, i, 2], P[k + 1, i, 2], int(np.sign(W[k, i])))
        sensed = V[k].copy()
    return entered, inside, checked


#: The robots keep to the chain when at least this share of step ends find each in the
#: cell the chain gave it.
ON_CHAIN = 0.9


def _localization_claims(res) -> list[dict]:
    """PMAP against the prior alone (§6.3.1, Fig. 6.3) over every robot's filter; the
    bump rate against the mean-field model (eqs. 6.1-6.2); the chain kept (eq. 6.4)."""
    rb = res.robots
    q = rb["cells"][1:]  # (T, N) true cells
    T, n = q.shape
    acc = (rb["beliefs"].argmax(axis=2) == q).mean(axis=0)
    pri = (rb["prior_only"].argmax(axis=2) == q).mean(axis=0)
    phi = res.collision_probability[np.arange(1, T + 1)[:, None], q]
    seen, expected = float(rb["observations"].mean()), float(phi.mean())
    # bumps are mutual (i bumps j: j bumps i): the s.e. of the step means, not of the bumps
    diff = rb["observations"].mean(axis=1) - phi.mean(axis=1)
    se = float(diff.std(ddof=1) / np.sqrt(T)) if T > 1 else float("inf")
    kept = float((rb["cells"][1:] == rb["assigned"][1:]).mean())  # at the T step ends
    rows = [
        _row(
            "the PMAP estimate from bumps beats the prior alone (§6.3.1, Fig. 6.3; mean "
            f"over the {n} robots' filters)",
            f"accuracy {acc.mean():.3f} vs prior alone {pri.mean():.3f} (chance "
            f"{1 / res.M:.2f}; better for {int((acc > pri).sum())} of {n} robots)",
            acc.mean() > pri.mean(),
            "bumps that carry no information on the cell, or a filter fed the wrong ones",
        ),
        _row(
            "the mean-field model predicts the bump rate (eqs. 6.1-6.2; within 3 s.e. of the "
            "step means)",
            f"observed {seen:.3f}, model {expected:.3f} (s.e. {se:.3f})",
            abs(seen - expected) <= 3 * se,
            "robots not uniform in their cells, or kept apart (the barrier) more than the "
            "Poisson model allows",
        ),
    ]
    if "ideal" not in res.parameters:  # (the ideal run places its robots in their cells)
        rows.append(
            _row(
                f"the robots keep to the chain (eq. 6.4; each in its cell at {ON_CHAIN:.0%} "
                "of step ends)",
                _sig(kept),
                kept >= ON_CHAIN,
                "robots that do not reach the next cell within a step",
            )
        )
    return rows


def claims(res, *, config=None) -> list[dict]:
    """The system's claims measured on a run (the Robotarium's, or the ideal one).

    Parameters
    ----------
    res : SimulationResult, UnicycleResult or LocalizationResult
        A run of :func:`~distswarm.robotarium.run_robotarium`, or of :func:`ideal_run`.
    config : dict, optional
        The experiment's configuration (default ``res.parameters["robotarium"]``).

    Returns
    -------
    list of dict
        ``claim``, ``value``, ``holds``, ``fails_if``.
    """
    cfg = res.parameters["robotarium"] if config is None else config
    system = cfg["system"]
    rows = []
    errors = res.parameters.get("robotarium", {}).get("errors")
    if errors is not None and "ideal" not in res.parameters:
        rows.append(
            _row(
                "the simulator counts no collision, boundary or actuator error",
                errors,
                not any(errors.values()),
                "any iteration with two robots within 0.11 m, a robot outside the arena or a "
                "wheel above 12.5 rad/s",
            )
        )
    if system == "localization":
        return rows + _localization_claims(res)
    if system == "avoidance":
        R = cfg["R_pz"]
        d = float(np.min(res.min_distance))
        rows.append(
            _row("Definition 1: every pair keeps R_pz", _sig(d), d >= R, f"a pair within {R} m")
        )
        goals = np.asarray(cfg["goals"])
        miss = np.linalg.norm(res.poses[-1, :, :2] - goals, axis=1)
        rows.append(
            _row(
                "every robot reaches the opposite point (within 0.06 m)",
                _sig(float(miss.max())),
                miss.max() < 0.06,
                "a robot stuck, deadlocked or driven away",
            )
        )
        entered, inside, checked = _turns_through_b_ep(res, R, cfg["speed"])
        rows.append(
            _row(
                "no turn enters B_ep (Definition 2, eq. 3.12)",
                f"{entered} of {checked - inside} turns from outside",
                entered == 0,
                "a heading sweep, record to record, from outside B_ep at R_pz into it",
            )
        )
        rows.append(
            _row(
                "the heading stays out of B_ep (§3.2.3's assumption φe ∉ B_ep)",
                f"{inside} of {checked} steps begin inside",
                inside == 0,
                "a step that begins with the heading inside B_ep at R_pz (B_ep moved onto it)",
            )
        )
        return rows
    rows.append(
        _row(
            "the s-disk graph stays connected (Ch. 4)",
            bool(res.connected.all()),
            res.connected.all(),
            "any record with the graph split",
        )
    )
    steered = res.positions  # what the law moves: the points a projection ahead
    if "ideal" not in res.parameters:
        h = np.stack([np.cos(res.poses[:, 2]), np.sin(res.poses[:, 2])], axis=2)
        steered = steered + cfg["projection"] * h
    c = steered.mean(axis=1)
    if system == "aggregation":
        drift = float(np.linalg.norm(c[-1] - c[0]))
        rows.append(
            _row(
                f"the centroid stays put (eq. 4.7; within {DRIFT:g} m)",
                _sig(drift),
                drift <= DRIFT,
                "a net force on the swarm: an asymmetric law, a saturation that breaks pairs",
            )
        )
        end = float(res.max_speed[-2])
        rows.append(
            _row(
                f"an equilibrium is reached (every robot below {SETTLED:g} m/s at the end)",
                _sig(end),
                end <= SETTLED,
                "robots still moving at the end: no equilibrium, or oscillation",
            )
        )
    elif cfg["mode"] == "mixed":  # eq. (5.3): the centroid moves at u_ref / n
        from ..sim.metrics import leader_reference

        ell, ref = leader_reference(res)
        x = steered
        miss = np.linalg.norm((x.mean(axis=1) - x[0].mean(axis=0)) - (ref - ref[0]) / res.n, axis=1)
        rows.append(
            _row(
                f"the centroid moves at u_ref / n (eq. 5.3; within {LAG:g} m)",
                _sig(float(miss.max())),
                miss.max() <= LAG,
                "a centroid that drifts from the reference's n-th",
            )
        )
    elif cfg["mode"] == "stubborn":  # eq. (5.6): the leader moves at u_ref
        from ..sim.metrics import leader_reference

        ell, ref = leader_reference(res)
        x = steered[:, ell]
        lag = np.linalg.norm(x - (ref + (x[0] - ref[0])), axis=1)
        rows.append(
            _row(
                f"the stubborn leader moves at u_ref (eq. 5.6; its steered point within {LAG:g} m)",
                _sig(float(lag.max())),
                lag.max() <= LAG,
                "a leader that falls behind its reference or leaves it",
            )
        )
    if system == "leader-follower" and cfg["mode"] == "feedback":
        # eq. (5.12): the leader slows while the swarm lags, yet walks its whole path
        ell = int(cfg["leader"])
        pts = np.asarray(cfg["waypoints"])
        goal = steered[0, ell] + (pts[-1] - pts[0])
        miss = float(np.linalg.norm(steered[-1, ell] - goal))
        rows.append(
            _row(
                f"the feedback leader walks its whole path (ends within {LAG:g} m of it)",
                _sig(miss),
                miss <= LAG,
                "a leader held back for good (ψ near 1) or driven off its path",
            )
        )
    return rows


def ideal_run(res):
    """Distswarm's own simulation of the same scenario: the law without the robots.

    Aggregation and leader-follower: :func:`distswarm.simulate` in discrete time from the
    points the law steered at the start, with the step the robots took in the law's time
    (``time_step · gain``), over the same number of steps, in τ; the times are given
    back in seconds. Avoidance: :func:`distswarm.sim.simulate_unicycles` with the same
    controllers and no wheel limit beyond the law's own. Localization:
    :func:`~distswarm.localization.model.simulate_microscopic` on the unrolled ring, every
    robot's bumps and filter.

    Parameters
    ----------
    res : SimulationResult, UnicycleResult or LocalizationResult
        A run of :func:`~distswarm.robotarium.run_robotarium`.

    Returns
    -------
    SimulationResult, UnicycleResult or LocalizationResult
        With ``parameters["ideal"] = True`` and ``parameters["robotarium"]`` the run's.
    """
    import warnings

    from .experiment import build

    cfg = dict(res.parameters["robotarium"])
    dt = ARENA.time_step
    if cfg["system"] == "localization":
        return _ideal_localization(res, cfg)
    if cfg["system"] == "avoidance":
        from ..sim.unicycle import simulate_unicycles

        poses0 = np.asarray(res.poses[0])
        controller, _ = build(dict(cfg, seed=res.seed))
        out = simulate_unicycles(
            poses0,
            controller.evaders,
            dt=dt,
            t_final=cfg["iterations"] * dt,
            R_pz=cfg["R_pz"],
            speeds0=[cfg["speed"]] * res.n,
            seed=res.seed,
            stop_when_done=False,
        )
    else:
        from ..sim.runner import simulate

        g = cfg["gain"]
        controller, _ = build(cfg)
        h = np.column_stack([np.cos(res.poses[0, 2]), np.sin(res.poses[0, 2])])
        x0 = res.positions[0] + cfg["projection"] * h
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = simulate(
                controller.behavior,
                x0,
                method="discrete",
                dt=dt * g,
                t_final=cfg["iterations"] * dt * g,
                tol=1e-12,  # (not to stop early: the same steps as the robots)
            )
        out.times = out.times / g  # back to seconds
        out.max_speed = out.max_speed * g
        if cfg["system"] == "leader-follower":
            from .._serial import spec_or_error
            from .run import _in_seconds

            out.parameters["behavior"] = spec_or_error(_in_seconds(controller.behavior, g))
    out.parameters = dict(out.parameters, ideal=True, robotarium=cfg)
    return out


def _ideal_localization(res, cfg):
    """:func:`~distswarm.localization.model.simulate_microscopic` on the unrolled ring (cell
    lengths along its middle circle, its thickness), from the robots' start cells,
    footprints of radius
    ``bump_distance / 2``; every robot's bumps from the positions, its filter by
    :func:`~distswarm.localization.hmm.forward_filter`."""
    from ..localization.hmm import forward_filter
    from ..localization.model import CircularTrack, simulate_microscopic
    from .arena import Ring
    from .experiment import collision_model, start_priors
    from .run import localization_result, prior_alone

    ring = Ring(cfg["widths"], cfg["radius"], cfg["thickness"])
    track = CircularTrack(tuple(ring.lengths), cfg["thickness"])
    P = np.asarray(cfg["transition"])
    n, T = cfg["n"], res.observations.size
    mic = simulate_microscopic(
        track,
        P,
        agents=n,
        robot_radius=0.5 * cfg["bump_distance"],
        steps=T,
        rng=res.seed,
        cells0=cfg["start_cells"],  # the robots' own start cells
    )
    x = mic.positions  # (T + 1, N, 2), unrolled
    d = x[:, :, None, :] - x[:, None, :, :]
    d[..., 0] = (d[..., 0] + 0.5 * track.length) % track.length - 0.5 * track.length
    dist = np.hypot(d[..., 0], d[..., 1])
    dist[:, np.arange(n), np.arange(n)] = np.inf
    bumps = (dist[1:] <= cfg["bump_distance"]).any(axis=2).astype(int)  # (T, N)
    priors = start_priors(cfg)  # (mic.cells[0] is the robots' start cells)
    G = collision_model(cfg).emission(T)
    beliefs = np.stack([forward_filter(P, G, bumps[:, i], priors[i]) for i in range(n)], axis=1)
    # the unrolled strip's (along, across) as the ring's points in the arena
    ang, rho = x[..., 0] / cfg["radius"], ring.r_in + x[..., 1]
    robots = {
        "cells": mic.cells,
        "assigned": mic.cells,
        "positions": np.stack(
            [ring.centre[0] + rho * np.cos(ang), ring.centre[1] + rho * np.sin(ang)], axis=-1
        ),
        "observations": bumps,
        "beliefs": beliefs,
        "prior": priors,
        "prior_only": prior_alone(P, priors, T),
    }
    return localization_result(
        robots,
        cfg,
        parameters=dict(res.parameters, ideal=True, robotarium=cfg),
        seed=res.seed,
        message=f"distswarm's microscopic simulation of {T} steps",
    )


def table(res) -> list[dict]:
    """The claims on the Robotarium beside the ideal simulation: one row per claim.

    Parameters
    ----------
    res : SimulationResult, UnicycleResult or LocalizationResult
        A run of :func:`~distswarm.robotarium.run_robotarium`.

    Returns
    -------
    list of dict
        Each row of :func:`claims` with ``ideal`` and ``ideal_holds``: the same claim on
        :func:`ideal_run` (None where the ideal run has no such claim).
    """
    ideal = claims(ideal_run(res), config=res.parameters["robotarium"])
    on = claims(res)
    by = {r["claim"]: r for r in ideal}
    out = []
    for row in on:
        twin = by.get(row["claim"], {})
        out.append(dict(row, ideal=twin.get("value"), ideal_holds=twin.get("holds")))
    return out
