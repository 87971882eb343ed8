"""``distswarm robotarium run|export <system>``: the laws on the Robotarium (issue 19)."""

from __future__ import annotations

from pathlib import Path

from ._common import _gather


def _claims(res, out: Path) -> bool:
    """Print the claims on the Robotarium beside the ideal simulation; write claims.json."""
    from .._io import write_json
    from ..robotarium.claims import table

    rows = table(res)
    print("  claims (on the Robotarium | distswarm's ideal simulation of the same scenario):")
    for r in rows:
        mark = "holds" if r["holds"] else "FAILS"
        ideal = (
            ""
            if r["ideal_holds"] is None
            else (f" | {'holds' if r['ideal_holds'] else 'FAILS'}: {r['ideal']}")
        )
        print(f"  [{mark}] {r['claim']} -- {r['value']}{ideal}")
    write_json(out / "claims.json", rows)
    return all(r["holds"] for r in rows)


def cmd_robotarium_run(args) -> int:
    """Run the experiment in the Robotarium's simulator, in process; write run.nc and
    claims.json."""
    from ..robotarium import run_robotarium

    cfg, other = _gather(args)
    p = args.system_params.from_dict(cfg)
    res = run_robotarium(p, seed=other.get("seed", 0))
    out = Path(args.out or "distswarm-robotarium")
    path = res.save(out / "run.nc")
    info = res.parameters["robotarium"]
    e = info["errors"]
    if p.system == "avoidance":
        lost = len(res.events_of("collision"))
        print(
            f"wrote {path}: {p.n} robots, {info['iterations']} steps\n  simulator errors: "
            f"boundary {e['boundary']}, collision {e['collision']}, actuator {e['actuator']}\n"
            f"  separation lost (within R_pz = {p.R_pz:g} m): {lost}; closest pair "
            f"{res.min_distance.min():.3g} m; goals reached "
            f"{len(res.events_of('goal_reached'))} of {p.n}"
        )
        _claims(res, out)
        return 0 if not any(e.values()) else 1
    if p.system == "localization":
        rb = res.robots
        print(
            f"wrote {path}: {p.n} robots, {p.steps} steps of the chain ({info['iterations']} "
            f"simulator steps, {info['scaling']['seconds']:.1f} s on the testbed)\n  simulator "
            f"errors: boundary {e['boundary']}, collision {e['collision']}, actuator "
            f"{e['actuator']}\n  bumps: {rb['observations'].mean():.3f} per robot and step; "
            f"in the chain's cell at a step's end: {(rb['cells'] == rb['assigned']).mean():.3f}"
        )
        _claims(res, out)
        return 0 if not any(e.values()) else 1
    print(
        f"wrote {path}: {p.n} robots, {info['iterations']} steps ({info['scaling']['seconds']:.1f}"
        f" s on the testbed)\n  simulator errors: boundary {e['boundary']}, collision "
        f"{e['collision']}, actuator {e['actuator']}\n  saturated {info['saturated_steps']} of "
        f"{info['iterations']} steps (smallest factor {info['min_scale']:.3g}); largest wheel "
        f"speed {info['max_wheel_speed']:.4g} of {info['max_wheel_speed_limit']:.4g} rad/s\n"
        f"  connected throughout: {bool(res.connected.all())}; closest pair "
        f"{res.min_distance.min():.3g} m; edges {int(res.edge_count[0])} -> "
        f"{int(res.edge_count[-1])}"
    )
    _claims(res, out)
    return 0 if not any(e.values()) else 1


def cmd_robotarium_export(args) -> int:
    """Write a testbed submission: main.py, experiment.json and the law's modules."""
    from ..robotarium.export import export_robotarium

    cfg, other = _gather(args)
    p = args.system_params.from_dict(cfg)
    files = export_robotarium(p, args.out, seed=other.get("seed", 0))
    print(
        f"wrote {Path(args.out) / 'main.py'} and {len(files) - 1} more files: upload the folder "
        "to the Robotarium; DISTSWARM_HEADLESS=1 python main.py checks it off the testbed"
    )
    return 0
