"""The ``distswarm`` parser and entry point."""

from __future__ import annotations

import argparse
import sys

from .._version import __version__
from ..errors import DistswarmError
from ..params import (
    AggregationParams,
    ConsensusParams,
    EncounterParams,
    FlockingParams,
    GuidanceParams,
    HijackParams,
    LargeSwarmParams,
    LeaderFollowerParams,
    LocalizationParams,
    RobotariumAggregationParams,
    RobotariumAvoidanceParams,
    RobotariumLeaderParams,
    RobotariumLocalizationParams,
    TrackGuidanceParams,
    VicsekParams,
)
from ._common import _chosen_subparser, _show_warning, _system_parser, _unrecognized
from .files import cmd_animate, cmd_check, cmd_plot, cmd_scenarios, cmd_view
from .reproduce import cmd_reproduce
from .robotarium import cmd_robotarium_export, cmd_robotarium_run
from .run import (
    cmd_run,
    cmd_run_avoidance,
    cmd_run_baseline,
    cmd_run_large,
    cmd_run_leader,
    cmd_run_localization,
    cmd_run_pursuit,
)
from .sweep import cmd_sweep

#: The Robotarium's experiments, with their help line.
_ROBOTARIUM = (
    (RobotariumAggregationParams, "the aggregation protocol (Ch. 4) on the GRITSbots"),
    (RobotariumLeaderParams, "a leader on waypoints driving the GRITSbots (Ch. 5)"),
    (RobotariumAvoidanceParams, "collision-cone avoidance between the GRITSbots (Ch. 3)"),
    (RobotariumLocalizationParams, "self-localization from bumps on a ring of cells (Ch. 6)"),
)


def build_parser() -> argparse.ArgumentParser:
    """The ``distswarm`` command's argument parser, with every subcommand.

    Returns
    -------
    argparse.ArgumentParser
        The top-level parser (``prog="distswarm"``); each subcommand's parsed
        arguments carry ``func``, the function that runs it.
    """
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

    # the options several commands share, declared once
    _json = argparse.ArgumentParser(add_help=False)
    _json.add_argument(
        "--json", action="store_true", help="print the result as JSON on stdout (no progress bar)"
    )
    _figures = argparse.ArgumentParser(add_help=False)
    _figures.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    _outputs = argparse.ArgumentParser(add_help=False, parents=[_json, _figures])
    _outputs.add_argument("--out", help="folder for run.nc, run.png and summary.json")

    run = sub.add_parser("run", help="run one system and record it")
    rsub = run.add_subparsers(dest="system", required=True)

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
        parents=[_json],
    )
    lg.add_argument("--out", help="folder for run.nc, summary.json and checkpoint.npz")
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
    for cls, what, seed, positions in (
        (
            ConsensusParams,
            "linear consensus, thesis eqs. (2.6)-(2.7) (Ch. 2 baseline)",
            "seed of the random connected start",
            True,
        ),
        (
            VicsekParams,
            "Vicsek et al. (1995) self-driven particles (Ch. 2 baseline)",
            "seed of the start and the noise",
            False,
        ),
        (
            FlockingParams,
            "Olfati-Saber (2006) flocking, Algorithms 1-2 (Ch. 2 baseline)",
            "seed of the start",
            True,
        ),
        (
            GuidanceParams,
            "probabilistic guidance with an M-H chain, eqs. (2.2)-(2.5) (Ch. 2 baseline)",
            "seed of the start and the transitions",
            False,
        ),
        (
            TrackGuidanceParams,
            "guidance on the Ch. 6 track from PMAP estimates of bumps (beyond the thesis)",
            "seed of the start, moves and bumps",
            False,
        ),
    ):
        _system_parser(
            rsub,
            cls,
            func=cmd_run_baseline,
            help=what,
            seed=seed,
            positions=positions,
            parents=[_outputs],
        )

    rep = sub.add_parser(
        "reproduce",
        help="run every registered thesis scenario and check its claims",
        description="Run every registered thesis scenario (Ch. 2-6) on its embedded defaults, "
        "check each claim the thesis makes on the runs, and write claims.md, claims.json, the "
        "figures and each run's run.nc and summary.json (about a minute on 2 cores). Progress "
        "goes to stderr (on a terminal); with --json, stdout holds only the claims.",
        parents=[_json, _figures],
    )
    rep.add_argument(
        "--out", default="distswarm-reproduce", help="output folder (default ./distswarm-reproduce)"
    )
    rep.add_argument(
        "--animate", action="store_true", help="also write run.gif in each scenario's folder"
    )
    rep.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        help="run only these scenarios ('distswarm scenarios' lists them)",
    )
    rep.set_defaults(func=cmd_reproduce)

    sw = sub.add_parser("sweep", help="Monte Carlo sweep on Dask (resumable)", parents=[_figures])
    sw.add_argument("spec", nargs="?", help="TOML sweep spec")
    from ..experiments.studies import STUDIES  # names only: no pandas, no Dask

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

    an = sub.add_parser(
        "animate",
        help="an animation (GIF or MP4) of a recorded run, from its file",
        description="Animate any run file distswarm writes, from the file alone: the swarm "
        "and its s-disk edges (born green, lost red), unicycles with headings and protected "
        "zones, the localization belief, the baselines; a long run is decimated evenly.",
    )
    an.add_argument("file", help="a run file (.nc) written by distswarm")
    an.add_argument("--out", help="run.gif or run.mp4 (default: beside the file, run.gif)")
    an.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    an.add_argument(
        "--max-frames", type=int, default=200, help="the most frames drawn (default 200)"
    )
    an.set_defaults(func=cmd_animate)

    rob = sub.add_parser(
        "robotarium",
        help="the laws on the Robotarium: its simulator in process, testbed submissions",
        description="Run a distswarm law in the Robotarium's simulator (robotarium-python-"
        "simulator, in process, headless) and record it as a distswarm run, or export a "
        "submission for its testbed generated from the same code.",
    )
    rsubs = rob.add_subparsers(dest="action", required=True)
    r_run = rsubs.add_parser("run", help="run in the simulator and record run.nc")
    r_run_sub = r_run.add_subparsers(dest="system", required=True)
    _outdir = argparse.ArgumentParser(add_help=False)
    _outdir.add_argument("--out", help="folder for run.nc (default ./distswarm-robotarium)")
    for cls, what in _ROBOTARIUM:
        _system_parser(
            r_run_sub,
            cls,
            func=cmd_robotarium_run,
            help=what,
            seed="seed of the start's headings",
            parents=[_outdir],
        )
    r_exp = rsubs.add_parser("export", help="write a testbed submission (main.py and files)")
    r_exp_sub = r_exp.add_subparsers(dest="system", required=True)
    _expdir = argparse.ArgumentParser(add_help=False)
    _expdir.add_argument("--out", required=True, help="folder for main.py and its files")
    for cls, what in _ROBOTARIUM:
        _system_parser(
            r_exp_sub,
            cls,
            func=cmd_robotarium_export,
            help=what,
            seed="seed of the start's headings",
            parents=[_expdir],
        )

    vw = sub.add_parser(
        "view",
        help="watch a recorded run in the browser (a local viewer), or export one page",
        description="Serve a browser viewer of a run file, or of every run file under a "
        "folder, on 127.0.0.1: play, pause, scrub, speed, edges on or off, hover for an "
        "agent's id, degree and speed, the run's events on a timeline (click to jump) and "
        "its metrics under it. --export writes one self-contained page that works offline.",
    )
    vw.add_argument("file", help="a run file (.nc) written by distswarm, or a folder of them")
    vw.add_argument(
        "--port", type=int, default=8765, help="port (default 8765; busy: the next free; 0: any)"
    )
    vw.add_argument(
        "--host",
        default="127.0.0.1",
        help="interface to bind (default 127.0.0.1, loopback only; 0.0.0.0: every interface)",
    )
    vw.add_argument("--no-browser", action="store_true", help="print the address, open no browser")
    vw.add_argument(
        "--export", metavar="PAGE.html", help="write one self-contained page instead of serving"
    )
    vw.add_argument(
        "--max-mb",
        type=float,
        default=64.0,
        help="--export: the most MiB of frames embedded, a longer run decimated (default 64)",
    )
    vw.set_defaults(func=cmd_view)

    ck = sub.add_parser(
        "check",
        help="re-evaluate a recorded run's claims and metrics from its file",
        description="Evaluate, on a run file alone, the thesis claims and the metrics that "
        "'distswarm run' reported for it. A claim that does not hold is a measured result: "
        "the exit status is 0 either way (1 only if the run failed or the file is refused).",
        parents=[_json],
    )
    ck.add_argument("file", help="a run file (.nc) written by distswarm")
    ck.set_defaults(func=cmd_check)
    return p


def main(argv=None) -> int:
    """Run the ``distswarm`` command line (the console script's entry point).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name (default None: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success, 1 when the command ran but its result failed
        (a run that did not succeed, a thesis claim that failed in ``reproduce``,
        simulator errors counted in a Robotarium run), 2 when a
        ``DistswarmError`` or an ``OSError`` was reported on stderr, 130 when a
        sweep was interrupted. Usage errors exit through ``SystemExit`` (status 2),
        as argparse does.
    """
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
