"""``distswarm plot FILE``, ``distswarm check FILE``, ``distswarm animate FILE``,
``distswarm view FILE`` and ``distswarm scenarios``."""

from __future__ import annotations

from pathlib import Path

from .._io import json_text
from ..errors import ParameterError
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
    if isinstance(res.parameters.get("robotarium"), dict):  # the Robotarium's own claims
        from ..robotarium.claims import claims as robotarium_claims
        from ..scenarios.claims import Claim

        claims = [
            Claim("robotarium", "issue 19", r["claim"], f"{r['value']}", r["holds"])
            for r in robotarium_claims(res)
        ]
    else:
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


def cmd_animate(args) -> int:
    """``distswarm animate FILE``: an animation of any run file, from the file alone."""
    from tqdm.auto import tqdm

    from ..sim.files import load
    from ..viz.animate import FORMATS, animate, frame_count

    path = Path(args.out) if args.out else Path(args.file).with_suffix(".gif")
    if path.suffix.lower() not in FORMATS:
        raise ParameterError(
            f"the animation must be one of {', '.join(FORMATS)}, got {path.name!r}"
        )
    if args.max_frames < 2:
        raise ParameterError(f"max-frames must be >= 2, got max-frames={args.max_frames}")
    res = load(args.file)
    total = frame_count(res, args.max_frames)
    bar = tqdm(total=total, desc="animate", unit="frame", leave=False, disable=None)
    try:
        animate(
            res,
            path,
            fps=args.fps,
            max_frames=args.max_frames,
            progress=lambda k: bar.update(k - bar.n),
        )
    finally:
        bar.close()
    print(f"wrote {path} ({total} frames at {args.fps:g} fps)")
    return 0


def cmd_view(args) -> int:
    """``distswarm view FILE|FOLDER``: the browser viewer, served on loopback, or
    ``--export page.html``: one self-contained page."""
    from .._validate import check_positive
    from ..sim.files import load
    from ..viz.server import run_files, serve

    if args.export:
        from ..viz.view import export_page

        max_mb = check_positive("max-mb", args.max_mb)
        if Path(args.file).is_dir():
            raise ParameterError("--export writes one run's page: give a run file, not a folder")
        res = load(args.file)
        path, frames = export_page(res, args.export, max_bytes=max(1, int(max_mb * (1 << 20))))
        size = path.stat().st_size / (1 << 20)
        print(f"wrote {path} ({frames} frames, {size:.1f} MiB; opens offline in a browser)")
        return 0
    root, files = run_files(args.file)
    if len(files) == 1 and Path(args.file).is_file():
        load(args.file)  # a file that is not a run: the CLI's error, before serving
    if args.host not in ("127.0.0.1", "::1"):
        print(f"note: serving on {args.host}, not loopback only: whoever reaches it sees the runs")
    srv = serve(args.file, host=args.host, port=args.port, say=print)
    print(
        f"distswarm viewer: {srv.url}  ({len(files)} run file{'s' * (len(files) > 1)} "
        f"under {root}; Ctrl-C stops)",
        flush=True,
    )
    if not args.no_browser:
        import threading
        import webbrowser

        # from another thread: a console browser waits for the page, which the server
        # (this thread) must be serving
        threading.Thread(target=webbrowser.open, args=(srv.url,), daemon=True).start()
    try:
        srv.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        srv.server_close()
    return 0


def cmd_scenarios(args) -> int:
    from ..scenarios import all_scenarios

    for sc in all_scenarios().values():
        print(f"{sc.name:14s} {sc.reference:24s} {sc.title}")
    return 0
