"""``distswarm sweep``: Monte Carlo sweeps on Dask, resumable, and their summaries."""

from __future__ import annotations

from pathlib import Path

from ..errors import ParameterError


def _write_sweep_summary(spec, table, out: Path, figures: bool, title: str) -> bool:
    """summary.csv (and summary.png) of a sweep table; False if nothing is swept."""
    from .._io import write_text
    from ..experiments import summarize
    from ..experiments.studies import STUDIES
    from ..experiments.tasks import TASKS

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
        from ..experiments.studies import LOCALIZATION_BASE
        from ..viz import plot_localization_study, save_figure

        fig = plot_localization_study(summary, base=LOCALIZATION_BASE, title=title)
        save_figure(fig, out / "summary.png")
    elif figures:
        from ..viz import (
            BASELINE_PANELS,
            STUDY_PANELS,
            SWEEP_PANELS,
            plot_sweep_summary,
            save_figure,
        )

        panels = STUDY_PANELS.get(spec.name) or BASELINE_PANELS.get(spec.task, SWEEP_PANELS)
        columns = TASKS[spec.task].schema
        panels = tuple(pn for pn in panels if pn[0] in columns)  # a task's own columns only
        if panels:
            fig = plot_sweep_summary(summary, x=x, line=line, panels=panels, title=title)
            save_figure(fig, out / "summary.png")
    return True


def cmd_sweep(args) -> int:
    from tqdm.auto import tqdm

    from ..experiments import ResultStore, load_spec, study_spec, sweep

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
