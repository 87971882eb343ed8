"""``distswarm run <system>``: one run of each system, its summary, its files."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from .._io import json_text
from .._version import __version__
from ..errors import ParameterError
from ..params import (
    AggregationParams,
    EncounterParams,
    HijackParams,
    LargeSwarmParams,
    LeaderFollowerParams,
    LocalizationParams,
)
from ._common import (
    _gather,
    _positions,
    _print_claims,
    _progress_bar,
    _saved,
    _summary,
    _write_run,
)


def cmd_run(args) -> int:
    import numpy as np

    from ..initial import random_connected
    from ..scenarios import Scenario
    from ..scenarios.registry import AGGREGATION_CLAIMS, make_behavior

    cfg, other = _gather(args)
    x_given = _positions(other, cfg)
    p = AggregationParams.from_dict(cfg)
    n, r, q = (p.n if x_given is None else x_given.shape[0]), p.r, p.s_over_r
    seed = other.get("seed", 0)
    sc = Scenario(
        "aggregation",
        "run",
        "thesis Ch. 4, eqs. (4.4)-(4.6)",
        f"aggregation, n = {n}, s/r = {q:g}",
        n=n,
        s_over_r=q,
        seed=seed,
        r=r,
        method=p.method,
        t_final=p.t_final,
        tol=p.tol,
        claims=AGGREGATION_CLAIMS,
    )
    behavior = make_behavior(sc)
    if x_given is not None:
        x0 = x_given
    else:
        x0 = random_connected(n, r=r, s=sc.s, rng=np.random.default_rng(seed))

    def headline(res, summary):
        m = summary["metrics"]
        return (
            f"final potential {m['final_potential']:.6g}, edges {m['edges']} "
            f"(2n-3 = {m['two_n_minus_3']}), min distance over the run {m['min_distance']:.4g}, "
            f"connected {m['connected']}"
        )

    opts = dict(method=sc.method, parameters={"r": r, "s": sc.s, "s_over_r": q})
    return _simulate_and_report(args, sc, behavior, x0, replace(p, n=x0.shape[0]), opts, headline)


def _simulate_and_report(args, sc, behavior, x0, params, opts: dict, headline) -> int:
    """Run, check the scenario's claims, write the files and print (shared by ``run``)."""
    from ..sim import simulate

    bar, update = _progress_bar(sc.t_final, "simulating", quiet=args.json)
    try:
        res = simulate(
            behavior,
            x0,
            t_final=sc.t_final,
            dt=params.dt,
            tol=sc.tol,
            seed=sc.seed,
            progress=update,
            **{**opts, "parameters": {**opts["parameters"], "scenario": sc.as_dict()}},
        )
    finally:
        bar.close()
    res.params = params
    return _report(args, res, lambda summary: headline(res, summary), behavior, status=True)


def _report(args, res, headline, behavior=None, *, status: bool = False) -> int:
    """The run's claims and summary, its files (with ``--out``), and what it prints: the
    summary as JSON, or the headline ``headline(summary)``, the claims and what was saved."""
    from ..scenarios.recorded import run_claims

    claims = run_claims(res, behavior)
    summary = _summary(res, claims, behavior)
    if args.out:
        _write_run(Path(args.out), res, summary, not args.no_figures, behavior)
    if args.json:
        print(json_text(summary))
    else:
        if status:
            print(f"{res.status.value}: {res.message}")
        print(headline(summary))
        _print_claims(claims)
        print(_saved(args))
    return 0 if res.success else 1


def cmd_run_leader(args) -> int:
    import numpy as np

    from ..behaviors import LEADER_RULES, LeaderFollower, choose_leader
    from ..behaviors.leader import reference_from_params
    from ..scenarios import Scenario
    from ..scenarios.registry import initial_positions

    cfg, other = _gather(args)
    x_given = _positions(other, cfg)
    p = LeaderFollowerParams.from_dict(cfg)
    n, r, q, mode = p.n, p.r, p.s_over_r, p.mode
    seed = other.get("seed", 0)
    ref = reference_from_params(p)
    claims = {"mixed": ("centroid_mixed",), "stubborn": ("centroid_leader",)}.get(
        mode, ("centroid_leader", "psi_range")
    )
    sc = Scenario(
        "leader-follower",
        "run",
        "thesis §5.3, eqs. (5.2), (5.6), (5.12)",
        f"{mode} leader, n = {n}, s/r = {q:g}",
        n=n,
        s_over_r=q,
        seed=seed,
        r=r,
        behavior="leader-follower",
        initial=p.start,
        mode=mode,
        speed=ref.peak_speed,
        t_final=p.t_final,
        tol=p.tol,
        claims=(*claims, "collisions", "connectivity"),
    )
    rng = np.random.default_rng(seed)
    if x_given is not None:
        x0 = x_given
        sc = replace(sc, n=x0.shape[0], title=f"{mode} leader, n = {x0.shape[0]}, s/r = {q:g}")
    else:
        x0 = initial_positions(sc, rng=rng)
    lead = p.leader
    if lead in LEADER_RULES:
        leader = choose_leader(x0, s=sc.s, rule=lead, rng=rng)
    else:
        try:
            index = int(lead)
        except ValueError:
            raise ParameterError(
                f"leader must be an index or one of {', '.join(LEADER_RULES)}, got leader={lead!r}"
            ) from None
        leader = choose_leader(x0, s=sc.s, rule="index", index=index)
    behavior = LeaderFollower(
        r=r, s=sc.s, leader=leader, mode=mode, reference=ref, isolated=p.isolated
    )

    def headline(res, summary):
        m = summary["leader_metrics"]
        lost = m["time_to_disconnect"]
        return (
            f"{mode} leader {leader}: centroid speed {m['centroid_speed']:.4g} against "
            f"‖u_ref‖ {m['reference_speed']:.4g} (error {m['velocity_error']:.3g}); "
            f"spread {m['spread_final']:.3g}; "
            + ("connected throughout" if lost is None else f"split at t={lost:.4g}")
            + f"; followers with the leader {m['followers_with_leader']:.0%}"
        )

    opts = dict(parameters={"r": r, "s": sc.s, "s_over_r": q, "reference": ref.as_dict()})
    return _simulate_and_report(args, sc, behavior, x0, replace(p, n=x0.shape[0]), opts, headline)


def _peak_rss_mib() -> float:
    """This process's peak resident memory in MiB.

    Linux: ``VmHWM`` (since this process's exec; ``ru_maxrss`` keeps the peak of a
    forking parent). Elsewhere ``ru_maxrss``: KiB on Linux and the BSDs, bytes on macOS.
    """
    import resource
    import sys

    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024


def cmd_run_large(args) -> int:
    import time

    from .._io import write_json
    from ..behaviors import Aggregation
    from ..sim.large import simulate_large, uniform_start

    cfg, other = _gather(args)
    p = LargeSwarmParams.from_dict(cfg)
    seed = other.get("seed", 0)
    s = p.s
    behavior = Aggregation(r=p.r, s=s)  # validates r and s first
    x0 = uniform_start(p.n, s=s, mean_degree=p.mean_degree, rng=seed)
    out = Path(args.out) if args.out else None
    ck = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        ck = out / "checkpoint.npz"
    t0 = time.perf_counter()
    res = simulate_large(
        behavior,
        x0,
        dt=p.dt,
        steps=p.steps,
        record_every=p.record_every,
        positions_every=p.positions_every,
        components_every=p.components_every,
        tol=p.tol,
        checkpoint=ck,
        checkpoint_every=p.checkpoint_every if ck is not None else 0,
        progress=not (args.no_progress or args.json),
    )
    wall = time.perf_counter() - t0
    peak = _peak_rss_mib()
    res.parameters = {**res.parameters, "mean_degree_start": p.mean_degree, "seed": seed}
    res.seed, res.params = seed, p
    ran = int(res.steps[-1] - res.resumed_from)  # the steps this command ran
    summary = _summary(
        res,
        [],
        extra={
            "wall_seconds": wall,
            "resumed_from_step": res.resumed_from,
            "steps_run": ran,
            # the rate of the steps this command ran; null when a resumed run had none left
            "agent_steps_per_second": p.n * ran / wall if ran > 0 else None,
            "peak_rss_mib": peak,
        },
    )
    if out is not None:
        res.save(out / "run.nc")
        write_json(out / "summary.json", summary)
    if args.json:
        print(json_text(summary))
    else:
        f, last = summary["first"], summary["last"]
        if res.resumed_from:
            print(
                f"resumed from the checkpoint in {out} at step {res.resumed_from}; "
                f"{ran} step(s) left to run"
            )
        rate = summary["agent_steps_per_second"]
        print(
            f"n={p.n}, {ran} steps of dt={p.dt:g} in {wall:.1f} s "
            f"({'no steps run' if rate is None else f'{rate:.3g} agent-steps/s'}, "
            f"peak RSS {peak:.0f} MiB), "
            f"{res.status}: edges {f['edge_count']:.0f} -> {last['edge_count']:.0f}, potential "
            f"{f['potential']:.6g} -> {last['potential']:.6g}, max speed {last['max_speed']:.3g}, "
            f"components {res.components[0]} -> {res.components[-1]}"
        )
        if out is not None:
            print(f"wrote {out}/run.nc, summary.json, checkpoint.npz")
    return 0


def cmd_run_localization(args) -> int:
    from ..sim.localization import run_localization

    cfg, other = _gather(args)
    res = run_localization(LocalizationParams.from_dict(cfg), seed=other.get("seed", 0))

    def headline(summary):
        m = summary["metrics"]
        return (
            f"{res.observations.size} steps, {res.parameters['measurements']} bumps "
            f"(rate {m['bump_rate']:.3f}, the model expected {m['model_bump_rate']:.3f}): "
            f"PMAP accuracy {m['accuracy']:.3f} (smoothed {m['smoothed_accuracy']:.3f}, "
            f"Viterbi {m['viterbi_accuracy']:.3f}), prior alone {m['prior_accuracy']:.3f}, "
            f"chance {m['chance']:.3f}; mean circular error {m['circular_error']:.2f} cells"
        )

    return _report(args, res, headline)


def cmd_run_pursuit(args) -> int:
    from ..sim.hijack import run_hijack

    cfg, other = _gather(args)
    res = run_hijack(HijackParams.from_dict(cfg), seed=other.get("seed", 0))

    def headline(summary):
        m, p = summary["metrics"], res.parameters
        return (
            f"evader heading {res.poses[-1, 0, 2]:.4f} at t = {res.times[-1]:g} "
            f"(target {p['phi_T']:g}, {'held' if m['captured'] else 'NOT held'} within 0.02 "
            f"over the last 5 s); min distance over the run "
            f"{m['min_distance']:.3f}; {m['solves']} {p['method']} solves, mean "
            f"{1e3 * m['mean_solve_time']:.1f} ms, max {1e3 * m['max_solve_time']:.1f} ms, "
            f"{m['failed_solves']} failed"
        )

    return _report(args, res, headline)


def cmd_run_avoidance(args) -> int:
    from .._io import write_json
    from ..scenarios.recorded import run_claims
    from ..sim.encounters import encounter_metrics, run_encounter

    cfg, other = _gather(args)
    p = EncounterParams.from_dict(cfg)
    seed = other.get("seed", 0)
    if args.encounters < 1:
        raise ParameterError(f"encounters must be >= 1, got encounters={args.encounters}")
    rows = []
    for k in range(args.encounters):
        res = run_encounter(p, seed=seed + k)
        rows.append(encounter_metrics(res))
        if k == 0:
            first, claims = res, run_claims(res)
            if args.out:
                out = Path(args.out)
                out.mkdir(parents=True, exist_ok=True)
                res.save(out / "run.nc")
                if not args.no_figures:
                    from ..viz import plot_recorded, save_figure

                    save_figure(plot_recorded(res), out / "run.png")
    kept = sum(r["separation_kept"] for r in rows)
    summary = {
        "version": __version__,
        "parameters": {"encounters": args.encounters, "seed": seed, **p.to_dict()},
        "separation_kept": kept,
        "min_distance": min(r["min_distance"] for r in rows),
        "mean_time_avoiding": sum(r["time_avoiding"] for r in rows) / len(rows),
        "encounters": rows,
        "system": first.system,
        "claims": [c.as_dict() for c in claims],  # of the first encounter, the one in run.nc
    }
    if args.out:
        write_json(Path(args.out) / "summary.json", summary)
    if args.json:
        print(json_text(summary))
    else:
        print(
            f"{args.encounters} encounters ({p.intruders} intruder(s), {p.policy}): "
            "separation kept in "
            f"{kept}, smallest distance {summary['min_distance']:.3f} (R_pz = {p.R_pz:g})"
        )
        _print_claims(claims)
        print(_saved(args).replace(" run.nc", " the first run's run.nc", 1))
    return 0


def cmd_run_baseline(args) -> int:
    """``distswarm run consensus|vicsek|flocking|guidance``: a Ch. 2 baseline."""
    from ..sim import baselines as runs

    run = getattr(runs, "run_" + args.system_params.system.replace("-", "_"))

    cfg, other = _gather(args)
    system = args.system_params
    kw = {"x0": _positions(other, cfg)} if "positions" in other else {}  # sets cfg["n"]
    p = system.from_dict(cfg)
    seed = other.get("seed", 0)
    timed = hasattr(p, "t_final")  # in time (consensus, flocking) or in steps
    total = float(p.t_final if timed else p.steps)
    bar, update = _progress_bar(total, system.system, "time" if timed else "step", quiet=args.json)
    try:
        res = run(p, seed=seed, progress=update, **kw)
    finally:
        bar.close()

    def headline(summary):
        m = summary["metrics"]
        if system.system == "consensus":
            return (
                f"consensus on the {p.graph} graph: min distance over the run "
                f"{m['min_distance']:.3g}, edges {m['edges']}, connected {m['connected']}"
            )
        if system.system == "vicsek":
            return (
                f"N={p.n}, L={m['box']:.4g}, eta={p.eta:g}: v_a {m['order_final']:.3f} at the "
                f"end, {m['order_mean_second_half']:.3f} ± {m['order_std_second_half']:.3f} "
                "over the second half"
            )
        if system.system == "flocking":
            return (
                f"deviation energy {m['deviation_energy_start']:.3g} -> "
                f"{m['deviation_energy']:.3g} (over d^2), velocity mismatch "
                f"{m['velocity_mismatch']:.3g}, connectivity {m['connectivity']:.3g}, "
                f"closest pair over the run {m['min_distance_over_run']:.3g}"
            )
        if system.system == "track-guidance":
            return (
                f"distance to pi over the last third {m['distance_final']:.3f} acting on PMAP "
                f"estimates, {m['distance_true_cell_final']:.3f} on the true cell (floor "
                f"{m['floor']:.3f}); PMAP accuracy {m['accuracy_final']:.3f}"
            )
        return (
            f"{m['agents_final']} agents: distance to pi {m['distance_final']:.3g} "
            f"(the density of eq. 2.5: {m['predicted_final']:.3g}; 1/sqrt(N) floor "
            f"{m['floor']:.3g}); |lambda_2| = {m['lambda2']:.5g}"
        )

    return _report(args, res, headline, status=True)
