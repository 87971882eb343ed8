"""``distswarm plot FILE``, ``distswarm check FILE`` and ``distswarm scenarios``."""

from __future__ import annotations

from pathlib import Path

from .._io import json_text
from ._common import _print_claims, _summary


def cmd_plot(args) -> int:
    from ..sim.files import load
    from ..viz import plot_recorded, save_figure

    res = load(args.file)
    # beside the file, never over the figure the run drew (run.nc -> run.plot.png)
    out = Path(args.out) if args.out else Path(args.file).with_suffix(".plot.png")
    save_figure(plot_recorded(res), out)
    print(f"wrote {out} ({res.system} run, {res.format.split('/')[0]}, distswarm {res.version})")
    return 0


def cmd_check(args) -> int:
    from ..scenarios.recorded import run_claims
    from ..sim.files import load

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
    from ..scenarios import all_scenarios

    for sc in all_scenarios().values():
        print(f"{sc.name:14s} {sc.reference:24s} {sc.title}")
    return 0
