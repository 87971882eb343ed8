"""What the commands share: the parser of each ``run <system>`` from its dataclass, settings
from TOML and flags, positions files, progress bars, the files a run writes, warnings and
flag hints."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._version import __version__
from ..errors import ParameterError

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
        from .._validate import check_seed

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
    from .._validate import check_type, read_toml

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
    from ..initial import as_positions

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
    from .._io import write_json

    out.mkdir(parents=True, exist_ok=True)
    res.save(out / f"{name}.nc")
    if figures:
        from ..viz import plot_recorded, save_figure

        save_figure(plot_recorded(res, behavior=behavior), out / f"{name}.png")
    write_json(out / "summary.json", summary)


def _summary(res, claims, behavior=None, extra: dict | None = None) -> dict:
    """What ``summary.json`` holds: provenance, status, the system's metrics, the claims."""
    from ..scenarios.recorded import run_metrics_of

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
            "  (FAILS: the statement (the thesis', or a baseline's paper's) did not hold in "
            "this run, as measured; a result, not a bug report: docs/claims.md)"
        )


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line each, like the errors: ``distswarm: warning: ...``."""
    print(f"distswarm: warning: {category.__name__}: {message}", file=sys.stderr)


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
