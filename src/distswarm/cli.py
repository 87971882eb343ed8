"""The ``distswarm`` command line. Parses, calls the library, writes files; no numerics."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from ._io import json_text
from ._version import __version__
from .errors import DistswarmError, ParameterError
from .params import (
    AggregationParams,
    EncounterParams,
    HijackParams,
    LargeSwarmParams,
    LeaderFollowerParams,
    LocalizationParams,
)

__all__ = ["main"]

POSITIONS_HELP = (
    "initial positions: .npy, or CSV with one row 'x,y' per agent (a header row is allowed); sets n"
)


def _system_parser(rsub, system, *, func, help, seed, positions=False, config=True, parents=()):
    """``distswarm run <system>``: its TOML file, ``--seed``, ``--positions`` and one flag per
    field of ``system`` (a :mod:`distswarm.params` class), help from its metadata.

    Every field's flag defaults to None ("not given"), so that a TOML file's value
    stands unless the flag is given; the dataclass supplies the default. The keys
    beside the fields (``seed``, ``positions``) are recorded on the parser for
    :func:`_gather`.
    """
    extra = {"seed": int, **({"positions": str} if positions else {})}
    parser = rsub.add_parser(system.system, help=help, parents=list(parents))
    if config:
        keys = ", ".join([*system.info(), *extra])
        parser.add_argument(
            "config",
            nargs="?",
            help=f"TOML file: a [{system.system}] table or top-level keys, from {keys}",
        )
    parser.add_argument("--seed", type=int, help=f"{seed} (default: 0)")
    if positions:
        parser.add_argument("--positions", help=POSITIONS_HELP)
    for info in system.info().values():
        kw = dict(dest=info.name, default=None, help=info.describe())
        if info.type is bool:
            kw["action"] = argparse.BooleanOptionalAction
        else:
            kw["type"] = info.type
            if info.choices is not None:
                kw["choices"] = info.choices
        parser.add_argument(info.flag, **kw)
    parser.set_defaults(func=func, system_params=system, system_extra=extra)
    return parser


def _gather(args) -> tuple[dict, dict]:
    """The run's settings: the TOML file's, then the flags given (a flag wins over the file).

    Returns ``(params, other)``: the values of the system's fields, and those of
    the keys beside them (seed, positions), as :func:`_system_parser` declared.
    """
    system, extra = args.system_params, args.system_extra
    cfg = _load_config(args.config, system, extra) if getattr(args, "config", None) else {}
    for k in [*system.info(), *extra]:
        v = getattr(args, k, None)
        if v is not None:
            cfg[k] = v
    other = {k: cfg.pop(k) for k in extra if k in cfg}
    if "seed" in other:
        from ._validate import check_seed

        check_seed(other["seed"])
    return cfg, other


def _progress_bar(total: float, desc: str, unit: str = "time", *, quiet: bool = False):
    """A tqdm bar on stderr, shown on a terminal only (and never when ``quiet``)."""
    from tqdm.auto import tqdm

    bar = tqdm(
        total=total,
        desc=desc,
        unit=unit,
        leave=False,
        disable=True if quiet else None,
        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} [{elapsed}<{remaining}]",
    )

    def update(t: float):
        bar.update(max(0.0, min(t, total) - bar.n))

    return bar, update


def _load_config(path: str, system, extra: dict) -> dict:
    """A TOML file's settings for ``system``: its ``[system]`` table, or its top-level keys.

    Keys outside ``system``'s fields and ``extra`` are refused with the valid
    list; a file with both the table and top-level settings is refused too
    (which would win is not obvious), naming both values.
    """
    from ._validate import check_type, read_toml

    raw = read_toml(path, what="config file")
    table = system.system
    keys = {**{k: v.type for k, v in system.info().items()}, **extra}
    if table in raw:
        cfg = raw[table]
        # other tables (another system's, in a file shared by several commands) are not read
        top = {k: v for k, v in raw.items() if k != table and not isinstance(v, dict)}
        if top:
            clash = ", ".join(
                f"{k}={v!r} (the table has {cfg[k]!r})" if k in cfg else f"{k}={v!r}"
                for k, v in top.items()
            )
            raise ParameterError(
                f"config {path}: settings both in the [{table}] table and at the top level "
                f"({clash}); put them all in [{table}] or all at the top level"
            )
    else:
        cfg = raw
    if not isinstance(cfg, dict):
        raise ParameterError(f"config {path}: [{table}] must be a table, got {cfg!r}")
    unknown = sorted(set(cfg) - set(keys))
    if unknown:
        raise ParameterError(
            f"config {path}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(keys)}"
        )
    for k, v in cfg.items():
        try:
            check_type(k, v, keys[k])
        except ParameterError as err:
            raise ParameterError(f"config {path}: {err}") from None
    return dict(cfg)


def _read_positions(path: str):
    """Positions from ``.npy``, or CSV: one row ``x,y`` per agent, an optional header row.

    With a header, the columns named ``x`` and ``y`` are read (any others are
    ignored, and the command says so); without one, the file must hold two columns.
    """
    import numpy as np

    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"positions file not found: {path}")
    try:
        if p.suffix == ".npy":
            return np.load(p)
        with open(p, encoding="utf-8-sig") as fh:  # a spreadsheet's byte-order mark
            lines = [line for line in fh if line.strip()]
        first = lines[0] if lines else ""
        names = [c.strip().strip('"').lower() for c in first.lstrip("#").split(",")]
        try:
            [float(c) for c in names]
        except ValueError:  # a header row
            if "x" not in names or "y" not in names:
                raise ParameterError(
                    f"positions file {path}: the header {first.strip()!r} names no 'x' and 'y' "
                    "columns"
                ) from None
            cols = (names.index("x"), names.index("y"))
            if len(names) > 2:
                print(
                    f"distswarm: read columns x, y of {path} (columns {cols[0] + 1}, "
                    f"{cols[1] + 1} of {len(names)})",
                    file=sys.stderr,
                )
            return np.loadtxt(lines[1:], delimiter=",", ndmin=2, usecols=cols)
        return np.loadtxt(lines, delimiter=",", ndmin=2)
    except ValueError as err:
        raise ParameterError(f"positions file {path} could not be read: {err}") from None


def _positions(other: dict, cfg: dict):
    """The start read from ``positions`` (or None); an ``n`` given beside it is refused
    unless it matches, naming both."""
    if "positions" not in other:
        return None
    from .initial import as_positions

    x0 = as_positions(_read_positions(other["positions"]), name="positions")
    if "n" in cfg:
        if cfg["n"] != x0.shape[0]:
            raise ParameterError(
                f"n={cfg['n']} conflicts with positions={other['positions']!r}, which holds "
                f"{x0.shape[0]} agents; give one of them (the positions file sets n)"
            )
    cfg["n"] = int(x0.shape[0])
    return x0


def _saved(args) -> str:
    """What the command wrote, or that it wrote nothing and how to save."""
    if args.out:
        return f"wrote {args.out}/run.nc, summary.json" + ("" if args.no_figures else ", run.png")
    return "nothing saved: give --out DIR to write run.nc, summary.json and run.png"


def _write_run(out: Path, res, summary: dict, figures: bool, behavior=None, name="run"):
    """``<name>.nc``, ``summary.json`` and (with figures) ``<name>.png`` of a run in ``out``."""
    from ._io import write_json

    out.mkdir(parents=True, exist_ok=True)
    res.save(out / f"{name}.nc")
    if figures:
        from .viz import plot_recorded, save_figure

        save_figure(plot_recorded(res, behavior=behavior), out / f"{name}.png")
    write_json(out / "summary.json", summary)


def _summary(res, claims, behavior=None, extra: dict | None = None) -> dict:
    """What ``summary.json`` holds: provenance, status, the system's metrics, the claims."""
    from .scenarios.recorded import run_metrics_of

    return {
        "version": __version__,
        "system": res.system,
        "parameters": res.parameters,
        "seed": res.seed,
        "status": res.status.value,
        "message": res.message,
        **run_metrics_of(res, behavior),
        **(extra or {}),
        "claims": [c.as_dict() for c in claims],
    }


def _print_claims(claims) -> None:
    for c in claims:
        print(f"  [{'holds' if c.holds else 'FAILS'}] {c.reference}: {c.claim} -- {c.measured}")
    if not all(c.holds for c in claims):
        print(
            "  (FAILS: the thesis' statement did not hold in this run, as measured; a result, "
            "not a bug report: docs/claims.md)"
        )


def cmd_run(args) -> int:
    import numpy as np

    from .initial import random_connected
    from .scenarios import Scenario
    from .scenarios.registry import AGGREGATION_CLAIMS, make_behavior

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
    from .scenarios.recorded import run_claims
    from .sim import simulate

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
    claims = run_claims(res, behavior)
    summary = _summary(res, claims, behavior)
    if args.out:
        _write_run(Path(args.out), res, summary, not args.no_figures, behavior)
    if args.json:
        print(json_text(summary))
    else:
        print(f"{res.status.value}: {res.message}")
        print(headline(res, summary))
        _print_claims(claims)
        print(_saved(args))
    return 0 if res.success else 1


def _reference(p: LeaderFollowerParams):
    """The reference signal the leader-follower parameters describe."""
    import math

    from .behaviors import Ramp, Step, Waypoints

    if p.reference == "step":
        return Step.polar(p.speed, p.heading, t0=p.t0)
    if p.reference == "ramp":  # LeaderFollowerParams checked ramp_end > t0
        acc = p.speed / (p.ramp_end - p.t0)
        return Ramp([acc * math.cos(p.heading), acc * math.sin(p.heading)], t0=p.t0, t1=p.ramp_end)
    try:
        pts = [[float(v) for v in q.split(",")] for q in p.waypoints.split(";") if q.strip()]
    except ValueError:
        raise ParameterError(f"waypoints must read 'x,y;x,y;...', got {p.waypoints!r}") from None
    return Waypoints(pts, speed=p.speed, t0=p.t0)


def cmd_run_leader(args) -> int:
    import numpy as np

    from .behaviors import LEADER_RULES, LeaderFollower, choose_leader
    from .scenarios import Scenario
    from .scenarios.registry import initial_positions

    cfg, other = _gather(args)
    x_given = _positions(other, cfg)
    p = LeaderFollowerParams.from_dict(cfg)
    n, r, q, mode = p.n, p.r, p.s_over_r, p.mode
    seed = other.get("seed", 0)
    ref = _reference(p)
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

    from ._io import write_json
    from .behaviors import Aggregation
    from .sim.large import simulate_large, uniform_start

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
        progress=not args.no_progress,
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
    from .scenarios.recorded import run_claims
    from .sim.localization import run_localization

    cfg, other = _gather(args)
    res = run_localization(LocalizationParams.from_dict(cfg), seed=other.get("seed", 0))
    claims = run_claims(res)
    summary = _summary(res, claims)
    m = summary["metrics"]
    if args.out:
        _write_run(Path(args.out), res, summary, not args.no_figures)
    if args.json:
        print(json_text(summary))
    else:
        print(
            f"{res.observations.size} steps, {res.parameters['measurements']} bumps "
            f"(rate {m['bump_rate']:.3f}, the model expected {m['model_bump_rate']:.3f}): "
            f"PMAP accuracy {m['accuracy']:.3f} (smoothed {m['smoothed_accuracy']:.3f}, "
            f"Viterbi {m['viterbi_accuracy']:.3f}), prior alone {m['prior_accuracy']:.3f}, "
            f"chance {m['chance']:.3f}; mean circular error {m['circular_error']:.2f} cells"
        )
        _print_claims(claims)
        print(_saved(args))
    return 0


def _claims_markdown(claims) -> str:
    lines = [
        "# Thesis claims, as measured by `distswarm reproduce`",
        "",
        f"distswarm {__version__}. 'holds' says whether the statement held in the run;",
        "a 'no' is a measured result, not a bug report.",
        "",
        "| scenario | thesis reference | claim | measured | holds |",
        "| --- | --- | --- | --- | --- |",
    ]
    for c in claims:
        lines.append(
            f"| {c.scenario} | {c.reference} | {c.claim} | {c.measured} | "
            f"{'yes' if c.holds else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def _reproduce_localization(sc, out: Path, figures: bool):
    """Run a Ch. 6 scenario; write run.nc, summary.json (and run.png)."""
    from .scenarios import run_localization_scenario

    res, claims = run_localization_scenario(sc)
    _write_run(out / sc.name, res, _summary(res, claims), figures)
    return res, claims


def cmd_run_pursuit(args) -> int:
    from .scenarios.recorded import run_claims
    from .sim.hijack import run_hijack

    cfg, other = _gather(args)
    res = run_hijack(HijackParams.from_dict(cfg), seed=other.get("seed", 0))
    claims = run_claims(res)
    summary = _summary(res, claims)
    m = summary["metrics"]
    if args.out:
        _write_run(Path(args.out), res, summary, not args.no_figures)
    if args.json:
        print(json_text(summary))
    else:
        p = res.parameters
        print(
            f"evader heading {res.poses[-1, 0, 2]:.4f} at t = {res.times[-1]:g} "
            f"(target {p['phi_T']:g}, {'held' if m['captured'] else 'NOT held'} within 0.02 "
            f"over the last 5 s); min distance over the run "
            f"{m['min_distance']:.3f}; {m['solves']} {p['method']} solves, mean "
            f"{1e3 * m['mean_solve_time']:.1f} ms, max {1e3 * m['max_solve_time']:.1f} ms, "
            f"{m['failed_solves']} failed"
        )
        _print_claims(claims)
        print(_saved(args))
    return 0


def cmd_run_avoidance(args) -> int:
    from ._io import write_json
    from .scenarios.recorded import run_claims
    from .sim.encounters import encounter_metrics, run_encounter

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
                    from .viz import plot_recorded, save_figure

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


def _reproduce_pursuit(sc, out: Path, figures: bool):
    """Run a Ch. 3 scenario; write run.nc (and alone.nc for §3.5), summary.json, run.png."""
    from ._io import write_json
    from .scenarios import run_pursuit_scenario

    res, claims = run_pursuit_scenario(sc)
    d = out / sc.name
    if sc.kind != "navigation":
        _write_run(d, res, _summary(res, claims), figures)
        return res, claims
    herded, alone = res
    d.mkdir(parents=True, exist_ok=True)
    herded.save(d / "run.nc")
    alone.save(d / "alone.nc")
    if figures:
        from .viz import plot_navigation, save_figure

        save_figure(plot_navigation(herded, alone, title=sc.title), d / "run.png")
    write_json(d / "summary.json", _summary(herded, claims))
    return res, claims


def cmd_reproduce(args) -> int:
    from tqdm.auto import tqdm

    from ._io import write_json, write_text
    from .scenarios import all_scenarios, get_scenario, group_claims, run_scenario

    names = args.only or list(all_scenarios())
    scenarios = [get_scenario(nm) for nm in names]
    out = Path(args.out)
    all_claims = []
    groups: dict[str, list] = {}
    loc_groups: dict[str, list] = {}
    failed = 0
    bar = tqdm(scenarios, desc="reproduce", unit="scenario", disable=True if args.json else None)
    for sc in bar:
        bar.set_postfix_str(sc.name, refresh=False)
        if sc.behavior == "localization":
            res, claims = _reproduce_localization(sc, out, not args.no_figures)
            loc_groups.setdefault(sc.group, []).append((sc, res))
            all_claims.extend(claims)
            continue
        if sc.behavior == "pursuit":
            _, claims = _reproduce_pursuit(sc, out, not args.no_figures)
            all_claims.extend(claims)
            continue
        res, claims, behavior = run_scenario(sc)
        failed += not res.success
        groups.setdefault(sc.group, []).append((sc, behavior, res))
        all_claims.extend(claims)
        _write_run(
            out / sc.name, res, _summary(res, claims, behavior), not args.no_figures, behavior
        )
    for g, runs in groups.items():
        all_claims.extend(group_claims(g, runs))
        if not args.no_figures:
            from .viz import save_figure, scenario_group_figure

            save_figure(scenario_group_figure(g, runs), out / f"{g.replace('.', '_')}.png")
    if loc_groups and not args.no_figures:
        from .viz import localization_group_figure, save_figure

        for g, runs in loc_groups.items():
            save_figure(localization_group_figure(runs), out / f"{g.replace('.', '_')}.png")
    write_json(out / "claims.json", [c.as_dict() for c in all_claims])
    write_text(out / "claims.md", _claims_markdown(all_claims))
    if args.json:
        print(json_text([c.as_dict() for c in all_claims]))
    else:
        for c in all_claims:
            print(
                f"[{'holds' if c.holds else 'FAILS'}] {c.scenario:13s} {c.reference}: "
                f"{c.claim} -- {c.measured}"
            )
        held = sum(c.holds for c in all_claims)
        print(
            f"{held} of {len(all_claims)} claims held; wrote {out}/claims.md, claims.json"
            + ("" if args.no_figures else " and figures")
        )
    return 1 if failed else 0


def _write_sweep_summary(spec, table, out: Path, figures: bool, title: str) -> bool:
    """summary.csv (and summary.png) of a sweep table; False if nothing is swept."""
    from ._io import write_text
    from .experiments import summarize
    from .experiments.studies import STUDIES
    from .experiments.tasks import TASKS

    swept = spec.swept
    if not swept or table.empty:
        return False
    if spec.name in STUDIES:
        x, line = STUDIES[spec.name][1:]
    else:
        x, line = swept[0], (swept[1] if len(swept) > 1 else None)
    summary = summarize(table, swept, TASKS[spec.task].schema)
    write_text(out / "summary.csv", summary.to_csv(index=False))
    if figures and spec.name == "localization":
        from .experiments.studies import LOCALIZATION_BASE
        from .viz import plot_localization_study, save_figure

        fig = plot_localization_study(summary, base=LOCALIZATION_BASE, title=title)
        save_figure(fig, out / "summary.png")
    elif figures:
        from .viz import STUDY_PANELS, SWEEP_PANELS, plot_sweep_summary, save_figure

        panels = STUDY_PANELS.get(spec.name, SWEEP_PANELS)
        fig = plot_sweep_summary(summary, x=x, line=line, panels=panels, title=title)
        save_figure(fig, out / "summary.png")
    return True


def cmd_sweep(args) -> int:
    from tqdm.auto import tqdm

    from .experiments import ResultStore, load_spec, study_spec, sweep

    given = [a for a in (args.spec, args.study, args.resume, args.report) if a]
    if len(given) != 1:
        raise ParameterError(
            "give exactly one of SPEC.toml, --study NAME, --resume DIR or --report DIR"
        )
    if args.report:
        store = ResultStore.open(args.report)
        table = store.finalize(csv=args.csv)
        total = len(store.spec.tasks())
        title = f"{store.spec.name}: {len(table)} of {total} tasks, root seed {store.spec.seed}"
        wrote = _write_sweep_summary(store.spec, table, store.out, not args.no_figures, title)
        print(
            f"{len(table)} of {total} tasks done; wrote {store.out}/results.parquet"
            + (", summary.csv" if wrote else "")
        )
        return 0
    if args.resume:
        store = ResultStore.open(args.resume)
        spec, out = store.spec, Path(args.resume)
    else:
        spec = load_spec(args.spec) if args.spec else study_spec(args.study)
        if not args.out:
            raise ParameterError("--out DIR is required (or --resume DIR)")
        out = Path(args.out)
    mode = "serial" if args.serial else ("scheduler" if args.scheduler else "local")
    total = len(spec.tasks())
    bars = []

    def progress(done, failed, total):
        if not bars:  # the first report: tasks found on disk count as done
            bars.append(
                tqdm(
                    total=total,
                    initial=done - 1,
                    desc=f"sweep {spec.name}",
                    unit="task",
                    disable=None,
                    smoothing=0.05,
                )
            )
        bars[0].update(1)
        bars[0].set_postfix(failed=failed, remaining=total - done, refresh=False)

    try:
        res = sweep(
            spec,
            out,
            mode=mode,
            scheduler=args.scheduler,
            workers=args.workers,
            threads_per_worker=args.threads_per_worker,
            batch_size=args.batch_size,
            csv=args.csv,
            progress=progress,
            connect_timeout=args.connect_timeout,
        )
    finally:
        for b in bars:
            b.close()
    if res.interrupted:
        print(
            f"interrupted after {res.ran} tasks this session; resume with: "
            f"distswarm sweep --resume {out}"
        )
        return 130
    title = f"{spec.name}: {total} tasks, root seed {spec.seed}"
    wrote = _write_sweep_summary(spec, res.table, out, not args.no_figures, title)
    print(
        f"{total} tasks: {res.skipped} already done, {res.ran} run now "
        f"({res.failed} failed) in {res.elapsed_s:.1f} s [{mode}]; "
        f"wrote {out}/results.parquet"
        + (", results.csv" if args.csv else "")
        + (", summary.csv" if wrote else "")
    )
    return 0


def cmd_plot(args) -> int:
    from .sim.files import load
    from .viz import plot_recorded, save_figure

    res = load(args.file)
    # beside the file, never over the figure the run drew (run.nc -> run.plot.png)
    out = Path(args.out) if args.out else Path(args.file).with_suffix(".plot.png")
    save_figure(plot_recorded(res), out)
    print(f"wrote {out} ({res.system} run, {res.format.split('/')[0]}, distswarm {res.version})")
    return 0


def cmd_check(args) -> int:
    from .scenarios.recorded import run_claims
    from .sim.files import load

    res = load(args.file)
    claims = run_claims(res)
    summary = _summary(res, claims)
    if args.json:
        print(json_text(summary))
    else:
        print(f"{args.file}: {res.system} run, {res.status.value}: {res.message}")
        if not claims:
            print("  no claim a single run of this kind checks; metrics with --json")
        _print_claims(claims)
    return 0 if res.success else 1


def cmd_scenarios(args) -> int:
    from .scenarios import all_scenarios

    for sc in all_scenarios().values():
        print(f"{sc.name:14s} {sc.reference:24s} {sc.title}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="distswarm",
        description="Simulate, analyse and reproduce the distance-based swarm behaviours of "
        "P. Pierpaoli's thesis (2017): 'distswarm run <system>' runs one system, 'distswarm "
        "reproduce' every thesis scenario with its claims, 'distswarm sweep' a Monte Carlo "
        "study on Dask; 'distswarm plot' and 'distswarm check' redraw and re-check a saved run.",
        epilog="Each command has its own --help: distswarm run aggregation --help.",
    )
    p.add_argument("--version", action="version", version=f"distswarm {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run one system and record it")
    rsub = run.add_subparsers(dest="system", required=True)
    _outputs = argparse.ArgumentParser(add_help=False)
    _outputs.add_argument("--out", help="folder for run.nc, run.png and summary.json")
    _outputs.add_argument("--json", action="store_true", help="print the summary as JSON")
    _outputs.add_argument("--no-figures", action="store_true", help="skip the PNG figures")

    _system_parser(
        rsub,
        AggregationParams,
        func=cmd_run,
        help="the aggregation protocol of thesis Ch. 4",
        seed="seed of the random connected start",
        positions=True,
        parents=[_outputs],
    )
    lg = _system_parser(
        rsub,
        LargeSwarmParams,
        func=cmd_run_large,
        help="the aggregation protocol on a large swarm (10^6 agents), summary records only",
        seed="seed of the uniform start",
        config=False,
    )
    lg.add_argument("--out", help="folder for run.nc, summary.json and checkpoint.npz")
    lg.add_argument("--json", action="store_true", help="print the summary as JSON")
    lg.add_argument("--no-progress", action="store_true", help="no progress bar")
    _system_parser(
        rsub,
        LeaderFollowerParams,
        func=cmd_run_leader,
        help="a leader driving the swarm (thesis Ch. 5)",
        seed="seed of the start and of a random leader",
        positions=True,
        parents=[_outputs],
    )
    _system_parser(
        rsub,
        LocalizationParams,
        func=cmd_run_localization,
        help="self-localization from bumps on the circular track (thesis Ch. 6)",
        seed="seed of everything random",
        parents=[_outputs],
    )
    _system_parser(
        rsub,
        HijackParams,
        func=cmd_run_pursuit,
        help="the MPC pursuer hijacking an avoiding evader (thesis Ch. 3)",
        seed="seed of the stochastic avoidance policies",
        parents=[_outputs],
    )
    avo = _system_parser(
        rsub,
        EncounterParams,
        func=cmd_run_avoidance,
        help="the collision-cone safety filter in random encounters (Ch. 3)",
        seed="seed of the first encounter",
        config=False,
        parents=[_outputs],
    )
    avo.add_argument(
        "--encounters", type=int, default=1, help="how many, seeds seed, seed+1, ... (default: 1)"
    )

    rep = sub.add_parser(
        "reproduce",
        help="run every registered thesis scenario and check its claims",
        description="Run every registered thesis scenario (Ch. 3-6) on its embedded defaults, "
        "check each claim the thesis makes on the runs, and write claims.md, claims.json, the "
        "figures and each run's run.nc and summary.json (about a minute on 2 cores). Progress "
        "goes to stderr (on a terminal); with --json, stdout holds only the claims.",
    )
    rep.add_argument(
        "--out", default="distswarm-reproduce", help="output folder (default ./distswarm-reproduce)"
    )
    rep.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        help="run only these scenarios ('distswarm scenarios' lists them)",
    )
    rep.add_argument("--json", action="store_true", help="print the claims as JSON")
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    rep.set_defaults(func=cmd_reproduce)

    sw = sub.add_parser("sweep", help="Monte Carlo sweep on Dask (resumable)")
    sw.add_argument("spec", nargs="?", help="TOML sweep spec")
    from .experiments.studies import STUDIES  # names only: no pandas, no Dask

    sw.add_argument(
        "--study",
        choices=list(STUDIES),
        metavar="NAME",
        help="a built-in study instead of a spec file: " + ", ".join(STUDIES),
    )
    sw.add_argument("--resume", metavar="DIR", help="resume the sweep in DIR with its stored spec")
    sw.add_argument(
        "--report",
        metavar="DIR",
        help="write the table and summary of what DIR holds so far, run nothing",
    )
    sw.add_argument("--out", help="sweep folder (results.parquet, parts/, spec.json)")
    sw.add_argument("--scheduler", metavar="ADDR", help="a running Dask scheduler, tcp://HOST:PORT")
    sw.add_argument(
        "--connect-timeout",
        type=float,
        default=5.0,
        help="seconds to wait for the scheduler (default 5)",
    )
    sw.add_argument("--workers", type=int, help="LocalCluster worker processes (default: cores)")
    sw.add_argument(
        "--threads-per-worker",
        type=int,
        help="threads each task's compiled kernels and BLAS may use (workers: default 1)",
    )
    sw.add_argument("--serial", action="store_true", help="run in this process (debugging)")
    sw.add_argument("--batch-size", type=int, default=50, help="rows per part file (default 50)")
    sw.add_argument("--csv", action="store_true", help="also write results.csv")
    sw.add_argument("--no-figures", action="store_true", help="skip summary.png")
    sw.set_defaults(func=cmd_sweep)

    ls = sub.add_parser("scenarios", help="list the registered scenarios")
    ls.set_defaults(func=cmd_scenarios)

    pl = sub.add_parser(
        "plot",
        help="redraw a recorded run's figure from its file",
        description="Draw the figure 'distswarm run' drew, from a run file alone "
        "(any file distswarm writes: run.nc of every system, earlier versions too).",
    )
    pl.add_argument("file", help="a run file (.nc) written by distswarm")
    pl.add_argument("--out", help="PNG to write (default: beside the file, run.nc -> run.plot.png)")
    pl.set_defaults(func=cmd_plot)

    ck = sub.add_parser(
        "check",
        help="re-evaluate a recorded run's claims and metrics from its file",
        description="Evaluate, on a run file alone, the thesis claims and the metrics that "
        "'distswarm run' reported for it. A claim that does not hold is a measured result: "
        "the exit status is 0 either way (1 only if the run failed or the file is refused).",
    )
    ck.add_argument("file", help="a run file (.nc) written by distswarm")
    ck.add_argument("--json", action="store_true", help="print claims and metrics as JSON")
    ck.set_defaults(func=cmd_check)
    return p


def _chosen_subparser(parser: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The deepest subcommand parser ``args`` went through (``run aggregation``, ``sweep``)."""
    for dest in ("command", "system"):
        action = next(
            (a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None
        )
        name = getattr(args, dest, None)
        if action is None or name not in action.choices:
            break
        parser = action.choices[name]
    return parser


def _unrecognized(parser, extras: list[str]) -> str:
    """``unrecognized arguments: --sead 3 (did you mean --seed?)``."""
    import difflib

    flags = [o for a in parser._actions for o in a.option_strings if o.startswith("--")]
    hints = []
    for word in extras:
        if word.startswith("-"):
            lower = {f.lower(): f for f in flags}
            key = word.split("=", 1)[0].lower()
            close = difflib.get_close_matches(key, list(lower), n=1, cutoff=0.6)
            if close:
                hints.append(f"{word}: did you mean {lower[close[0]]}?")
    text = "unrecognized arguments: " + " ".join(extras)
    return text + (" (" + "; ".join(hints) + ")" if hints else "")


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line each, like the errors: ``distswarm: warning: ...``."""
    print(f"distswarm: warning: {category.__name__}: {message}", file=sys.stderr)


def main(argv=None) -> int:
    import warnings

    parser = build_parser()
    args, extras = parser.parse_known_args(argv)
    if extras:  # the subcommand's usage, with the closest flag, not the top-level usage
        _chosen_subparser(parser, args).error(
            _unrecognized(_chosen_subparser(parser, args), extras)
        )
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            return args.func(args)
        except (DistswarmError, OSError) as err:
            print(f"distswarm: error: {err}", file=sys.stderr)
            return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
