"""``distswarm reproduce``: every registered thesis scenario, its claims and figures."""

from __future__ import annotations

from pathlib import Path

from .._io import json_text
from .._version import __version__
from ._common import _summary, _write_run


def _cell(text) -> str:
    """A Markdown table cell: a ``|`` inside (an absolute value, ``|a − b|``) escaped."""
    return str(text).replace("|", "\\|")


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
        cells = [_cell(v) for v in (c.scenario, c.reference, c.claim, c.measured)]
        lines.append(f"| {' | '.join(cells)} | {'yes' if c.holds else 'no'} |")
    return "\n".join(lines) + "\n"


def _reproduce_localization(sc, out: Path, figures: bool):
    """Run a Ch. 6 scenario; write run.nc, summary.json (and run.png)."""
    from ..scenarios import run_localization_scenario

    res, claims = run_localization_scenario(sc)
    _write_run(out / sc.name, res, _summary(res, claims), figures)
    return res, claims


def _reproduce_pursuit(sc, out: Path, figures: bool):
    """Run a Ch. 3 scenario; write run.nc (and alone.nc for §3.5), summary.json, run.png."""
    from .._io import write_json
    from ..scenarios import run_pursuit_scenario

    res, claims = run_pursuit_scenario(sc)
    d = out / sc.name
    if sc.kind != "navigation":
        _write_run(d, res, _summary(res, claims), figures)
        if figures:
            _pursuit_panels(d, sc, res)
        return res, claims
    herded, alone = res
    d.mkdir(parents=True, exist_ok=True)
    herded.save(d / "run.nc")
    alone.save(d / "alone.nc")
    if figures:
        from ..viz import plot_navigation, save_figure

        save_figure(plot_navigation(herded, alone, title=sc.title), d / "run.png")
    write_json(d / "summary.json", _summary(herded, claims))
    return res, claims


def _pursuit_panels(d: Path, sc, res) -> None:
    """The thesis' other Ch. 3 panels of a hijack run: snapshots (Figs. 3.7, 3.9), the
    approach (Fig. 3.8) and, from a guard-set start, the guard set C (Fig. 3.6, and its
    poses as guard_set.csv)."""
    import numpy as np

    from .._io import write_text
    from ..scenarios.pursuit import guard_set_of
    from ..viz import plot_approach, plot_guard_set, plot_snapshots, save_figure

    p = res.parameters
    mode = res.info["mode"][:, 1]
    switch = (
        res.times[int(np.argmax(mode == 1))] if p.get("approach") and np.any(mode == 1) else None
    )
    times = (res.times[0], switch if switch is not None else res.times[-1])
    save_figure(plot_snapshots(res, times=times, title=sc.title), d / "snapshots.png")
    if p.get("approach"):
        save_figure(plot_approach(res, title=sc.title), d / "approach.png")
    if p.get("start") == "guard":
        poses, _ = guard_set_of(p)
        save_figure(plot_guard_set(poses), d / "guard_set.png")
        rows = "\n".join(f"{x:.9g},{y:.9g},{h:.9g}" for x, y, h in poses)
        write_text(d / "guard_set.csv", "x_rel,y_rel,phi_rel\n" + rows + "\n")


def cmd_reproduce(args) -> int:
    from tqdm.auto import tqdm

    from .._io import write_json, write_text
    from ..scenarios import all_scenarios, get_scenario, group_claims, run_scenario

    names = args.only or list(all_scenarios())
    scenarios = [get_scenario(nm) for nm in names]
    out = Path(args.out)
    all_claims = []
    groups: dict[str, list] = {}
    loc_groups: dict[str, list] = {}
    failed = 0
    bar = tqdm(scenarios, desc="reproduce", unit="scenario", disable=True if args.json else None)

    def animated(res):
        if getattr(args, "animate", False):
            from ..viz.animate import animate

            animate(res, out / sc.name / "run.gif", max_frames=100)

    for sc in bar:
        bar.set_postfix_str(sc.name, refresh=False)
        if sc.behavior == "localization":
            res, claims = _reproduce_localization(sc, out, not args.no_figures)
            animated(res)
            loc_groups.setdefault(sc.group, []).append((sc, res))
            all_claims.extend(claims)
            continue
        if sc.behavior == "pursuit":
            res, claims = _reproduce_pursuit(sc, out, not args.no_figures)
            animated(res[0] if isinstance(res, tuple) else res)
            all_claims.extend(claims)
            continue
        if sc.behavior == "baseline":
            from ..scenarios.baselines import run_baseline_scenario

            res, claims = run_baseline_scenario(sc)
            failed += not res.success
            all_claims.extend(claims)
            _write_run(out / sc.name, res, _summary(res, claims), not args.no_figures)
            animated(res)
            continue
        res, claims, behavior = run_scenario(sc)
        failed += not res.success
        groups.setdefault(sc.group, []).append((sc, behavior, res))
        all_claims.extend(claims)
        _write_run(
            out / sc.name, res, _summary(res, claims, behavior), not args.no_figures, behavior
        )
        animated(res)
    for g, runs in groups.items():
        all_claims.extend(group_claims(g, runs))
        if not args.no_figures:
            from ..viz import save_figure, scenario_group_figure

            save_figure(scenario_group_figure(g, runs), out / f"{g.replace('.', '_')}.png")
    if loc_groups and not args.no_figures:
        from ..viz import localization_group_figure, save_figure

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
