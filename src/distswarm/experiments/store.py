"""On-disk results of a sweep: atomic part files, resumable, never mixed.

Layout of a sweep folder::

    spec.json            the spec (a different spec is refused)
    parts/part-*.parquet rows as they arrived, each file written atomically
    results.parquet      the final table, one row per task, in spec order
    results.csv          the same, on request
    sweep.json           a log of the sessions that ran (mode, workers, times)

A killed client loses at most the rows it had not flushed yet; a resumed sweep
reruns exactly those tasks.
"""

from __future__ import annotations

import json
import os
import time
import uuid
import warnings
from pathlib import Path

import pandas as pd

from .._io import atomic_write, write_json, write_text
from ..errors import ParameterError
from .spec import SweepSpec
from .tasks import TASKS

__all__ = ["ResultStore", "table_schema"]

_PANDAS_TYPES = {int: "Int64", float: "Float64", str: "string", bool: "boolean"}


def table_schema(spec: SweepSpec) -> dict[str, str]:
    """Column name to pandas (nullable) dtype of a sweep's table.

    Parameters
    ----------
    spec : SweepSpec
        The sweep; its task kind gives the metric columns.

    Returns
    -------
    dict of str to str
        In column order: ``task_id``, ``point``, ``replica``, ``seed``, the swept
        parameters (dtype from their type: ``"Int64"``, ``"Float64"``,
        ``"string"`` or ``"boolean"``), ``error``, then the kind's metric columns
        with their schema's dtypes.
    """
    kind = TASKS[spec.task]
    cols = {"task_id": "string", "point": "Int64", "replica": "Int64", "seed": "Int64"}
    for name in spec.swept:
        cols[name] = _PANDAS_TYPES[kind.types[name]]
    cols["error"] = "string"
    for name in kind.columns:
        cols[name] = kind.schema[name]
    return cols


def _check_defaults(spec_path, stored: dict | None, current: dict) -> None:
    """Refuse to resume a sweep whose task defaults have changed since it started.

    The defaults a spec leaves open are recorded in ``spec.json``
    (``task_defaults``); tasks still to run would otherwise use other values
    than the rows already written, with nothing in the table to show it.
    """
    if stored is None:  # a folder written before the defaults were recorded
        warnings.warn(
            f"{spec_path} does not record the task defaults it ran with (written by an "
            "earlier distswarm); tasks still to run use the current ones: "
            + ", ".join(f"{k}={v!r}" for k, v in current.items()),
            stacklevel=3,
        )
        return
    changed = {k: (stored.get(k), v) for k, v in current.items() if stored.get(k) != v}
    changed.update({k: (v, None) for k, v in stored.items() if k not in current})
    if changed:
        diff = ", ".join(f"{k}: {a!r} then, {b!r} now" for k, (a, b) in changed.items())
        raise ParameterError(
            f"{spec_path}: the task defaults changed since this sweep started ({diff}); "
            "resuming would mix results: give those values in the spec's [fixed] table and "
            "run it into a new folder"
        )


class ResultStore:
    """The folder of one sweep.

    Parameters
    ----------
    out : path
        Folder; created if missing. If it already holds a ``spec.json`` that
        differs from ``spec``, :class:`ParameterError` is raised and nothing is
        written.
    spec : SweepSpec
        The sweep whose rows the folder holds; it gives the table's schema
        (:func:`table_schema`) and is written to ``spec.json`` in a new folder.
    """

    def __init__(self, out, spec: SweepSpec):
        self.out = Path(out)
        self.spec = spec
        self.parts = self.out / "parts"
        self.schema = table_schema(spec)
        spec_path = self.out / "spec.json"
        defaults = TASKS[spec.task].defaults
        if spec_path.exists():
            try:
                raw = json.loads(spec_path.read_text())
                stored = raw.pop("task_defaults", None) if isinstance(raw, dict) else None
                old = SweepSpec.from_dict(raw, source=str(spec_path))
            except (ValueError, TypeError) as err:
                raise ParameterError(f"{spec_path} is not a readable sweep spec: {err}") from None
            if old.canonical_json() != spec.canonical_json():
                raise ParameterError(
                    f"output folder {self.out} holds results of a different spec "
                    f"(name {old.name!r}, task {old.task!r}, {len(old.tasks())} tasks); refusing "
                    "to mix results: use another --out, or --resume that folder"
                )
            _check_defaults(spec_path, stored, defaults)
        else:
            self.out.mkdir(parents=True, exist_ok=True)
            write_json(spec_path, {**spec.as_dict(), "task_defaults": defaults})
        self.parts.mkdir(exist_ok=True)

    @classmethod
    def open(cls, out) -> ResultStore:
        """Open an existing sweep folder with the spec it holds (for resuming).

        Parameters
        ----------
        out : path
            Sweep folder holding a ``spec.json``.

        Returns
        -------
        ResultStore
            The store of that folder, with the spec read from ``spec.json``.

        Raises
        ------
        ParameterError
            If ``out`` holds no ``spec.json``, the stored spec is invalid, or its
            task defaults changed since the sweep started.
        """
        path = Path(out) / "spec.json"
        if not path.is_file():
            raise ParameterError(f"{out} is not a sweep folder: no spec.json")
        raw = json.loads(path.read_text())
        if isinstance(raw, dict):
            raw.pop("task_defaults", None)  # checked against the current ones by __init__
        spec = SweepSpec.from_dict(raw, source=str(path))
        return cls(out, spec)

    def part_files(self) -> list[Path]:
        """The part files written so far.

        Returns
        -------
        list of Path
            The ``parts/part-*.parquet`` files, sorted by name (the order they
            were written in).
        """
        return sorted(p for p in self.parts.glob("part-*.parquet"))

    def frame(self, rows: list[dict]) -> pd.DataFrame:
        """Rows as a table with the sweep's columns and dtypes.

        Parameters
        ----------
        rows : list of dict
            Table rows, as :func:`~distswarm.experiments.engine.execute_task`
            returns them; a column a row lacks is missing (NA) there.

        Returns
        -------
        pandas.DataFrame
            One row a dict, with the columns of :func:`table_schema` in its
            order and dtypes; keys outside the schema are dropped.
        """
        df = pd.DataFrame.from_records(rows, columns=list(self.schema))
        return df.astype(self.schema)

    def write_part(self, rows: list[dict]) -> Path | None:
        """Write rows as one new part file, atomically.

        Parameters
        ----------
        rows : list of dict
            Table rows, as :func:`~distswarm.experiments.engine.execute_task`
            returns them.

        Returns
        -------
        Path or None
            The new part file, or None (nothing written) if ``rows`` is empty.
        """
        if not rows:
            return None
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{uuid.uuid4().hex[:6]}.parquet"
        df = self.frame(rows)
        return atomic_write(self.parts / name, lambda tmp: df.to_parquet(tmp, index=False))

    def read_parts(self) -> pd.DataFrame:
        """Every row written so far, from all part files.

        Returns
        -------
        pandas.DataFrame
            The part files' rows concatenated in file order, with the schema's
            dtypes; empty (with the columns) if there is no part yet. A task may
            appear twice (see :meth:`finalize`).
        """
        files = self.part_files()
        if not files:
            return self.frame([])
        df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        return df.astype(self.schema)

    def done_ids(self) -> set[str]:
        """Task ids that already have a row.

        Returns
        -------
        set of str
            The ``task_id`` of every row in the part files, failed rows included.
        """
        return set(self.read_parts()["task_id"].tolist())

    def finalize(self, *, csv: bool = False) -> pd.DataFrame:
        """Merge the parts into ``results.parquet``: one row per task, in spec order.

        Rows of tasks that are not (or no longer) in the spec are dropped, and a
        task with two rows (it can happen if a client died between writing a part
        and noting it) keeps the first.

        Parameters
        ----------
        csv : bool, keyword-only
            Also write the table to ``results.csv`` (default False).

        Returns
        -------
        pandas.DataFrame
            The final table, as written: one row a task that has one, in spec
            order, with a fresh 0-based index.
        """
        df = self.read_parts().drop_duplicates("task_id", keep="first")
        order = {t.task_id: k for k, t in enumerate(self.spec.tasks())}
        df = df[df["task_id"].isin(order)]
        df = df.assign(_o=df["task_id"].map(order)).sort_values("_o").drop(columns="_o")
        df = df.reset_index(drop=True)
        atomic_write(self.out / "results.parquet", lambda tmp: df.to_parquet(tmp, index=False))
        if csv:
            write_text(self.out / "results.csv", df.to_csv(index=False))
        return df

    def log_session(self, entry: dict) -> None:
        """Append one session's record to the log ``sweep.json``.

        Parameters
        ----------
        entry : dict
            The session's record, JSON-serialisable
            (:func:`~distswarm.experiments.engine.sweep` writes its start time,
            elapsed seconds, mode, workers and counts).
        """
        path = self.out / "sweep.json"
        log = json.loads(path.read_text()) if path.exists() else []
        log.append(entry)
        write_json(path, log)
