"""Run a sweep: serially, on a Dask ``LocalCluster``, or on a running scheduler.

Rows stream to disk in batches (:class:`~distswarm.experiments.store.ResultStore`);
only a bounded window of tasks is in flight, and nothing keeps trajectories.
Every task is a pure function of its parameters and seed, so the three modes
give the same table.
"""

from __future__ import annotations

import itertools
import logging
import os
import time
import traceback
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd

from .._validate import check_int, check_positive
from .._version import __version__
from ..errors import EngineError, ParameterError
from .spec import SweepSpec, Task
from .store import ResultStore
from .tasks import TASKS

__all__ = ["SweepOutcome", "default_workers", "execute_task", "resume", "sweep"]

MODES = ("serial", "local", "scheduler")


@dataclass
class SweepOutcome:
    """What a sweep call did.

    Parameters
    ----------
    out : Path
        The sweep folder the rows were written to.
    table : pandas.DataFrame or None
        The final table (``results.parquet``), one row a task; None if the call
        was interrupted.
    total : int
        Number of tasks in the spec.
    ran : int
        Number of tasks run by this call.
    skipped : int
        Number of tasks already done before this call (not run again).
    failed : int
        Number of the tasks of this call that raised (rows with
        ``status='error'``).
    elapsed_s : float
        Wall-clock time of the call, in seconds.
    interrupted : bool, default False
        True if the call was stopped by Ctrl-C before every task ran.
    """

    out: Path
    table: pd.DataFrame | None  #: the final table (None if interrupted)
    total: int  #: tasks in the spec
    ran: int  #: tasks run by this call
    skipped: int  #: tasks already done before this call
    failed: int  #: tasks of this call that raised
    elapsed_s: float
    interrupted: bool = False


def _base_row(task: Task, swept: list[str]) -> dict:
    return {
        "task_id": task.task_id,
        "point": task.point,
        "replica": task.replica,
        "seed": task.seed,
        **{k: task.params[k] for k in swept},
        "error": None,
    }


def _error_row(task: Task, swept: list[str], err: BaseException) -> dict:
    where = ""
    tb = traceback.extract_tb(err.__traceback__)
    if tb:
        where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})"
    return {
        **_base_row(task, swept),
        "status": "error",
        "error": f"{type(err).__name__}: {err}{where}",
    }


def execute_task(kind: str, task: Task, swept: list[str], threads: int | None = None) -> dict:
    """Run one task and return its row; an exception becomes a row with ``status='error'``.

    ``threads``: at most this many threads for its compiled kernels
    (:func:`distswarm.kernels.kernel_threads`) and, for the rest of the process,
    BLAS (:func:`distswarm.kernels.limit_blas`); ``None``: as the process has them.

    Parameters
    ----------
    kind : str
        Task kind, a key of :data:`distswarm.experiments.tasks.TASKS`; its function
        is called as ``func(task.params, task.seed)``.
    task : Task
        The task to run: its identity (``task_id``, ``point``, ``replica``,
        ``seed``) and its full parameter set ``params``.
    swept : list of str
        Names of the swept parameters, whose values the row carries beside the
        task's identity (the spec's :attr:`SweepSpec.swept`).
    threads : int, optional
        Thread limit, >= 1, as above (default None: no limit is set).

    Returns
    -------
    dict
        The table row: ``task_id``, ``point``, ``replica``, ``seed``, the swept
        values, ``error`` (None) and the kind's metric columns. If anything raised
        (an invalid ``threads`` or ``kind`` included), the row holds the identity
        and swept values only, with ``status='error'`` and ``error`` set to
        ``"ErrorType: message (file:line)"``; no :class:`Exception` escapes.
    """
    from ..kernels import kernel_threads, limit_blas

    try:
        if threads is not None:
            limit_blas(threads)
        with kernel_threads(threads):
            return {**_base_row(task, swept), **TASKS[kind].func(task.params, task.seed)}
    except Exception as err:  # recorded with its seed, never fatal to the sweep
        return _error_row(task, swept, err)


class _Flusher:
    def __init__(self, store: ResultStore, batch_size: int, flush_s: float):
        self.store, self.batch_size, self.flush_s = store, batch_size, flush_s
        self.rows: list[dict] = []
        self.last = time.monotonic()
        self.failed = 0

    def add(self, row: dict):
        self.rows.append(row)
        self.failed += row.get("status") == "error"
        if len(self.rows) >= self.batch_size or time.monotonic() - self.last >= self.flush_s:
            self.flush()

    def flush(self):
        self.store.write_part(self.rows)
        self.rows = []
        self.last = time.monotonic()


def default_workers() -> int:
    """The local cluster's default size: one worker a core this process may run on.

    Returns
    -------
    int
        The number of cores this process may run on (its CPU affinity on Linux,
        ``os.cpu_count()`` elsewhere), >= 1.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _connect(mode: str, scheduler: str | None, workers: int | None, timeout: float):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise EngineError(f"dask.distributed is needed for mode={mode!r}: {err}") from None
    if mode == "local":
        n = workers or default_workers()
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
        return Client(cluster), cluster
    try:
        client = Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as err:
        raise EngineError(
            f"could not connect to the Dask scheduler at {scheduler!r} within {timeout:g} s: {err}"
        ) from None
    return client, None


def sweep(
    spec: SweepSpec,
    out,
    *,
    mode: str = "local",
    scheduler: str | None = None,
    workers: int | None = None,
    batch_size: int = 50,
    flush_seconds: float = 10.0,
    csv: bool = False,
    connect_timeout: float = 10.0,
    threads_per_worker: int | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> SweepOutcome:
    """Run every task of ``spec`` that ``out`` does not hold yet.

    Parameters
    ----------
    spec : SweepSpec
        The sweep to run: its task kind, grid, replicas and root seed.
    out : path
        Sweep folder. A folder holding another spec is refused; one holding
        this spec is resumed (only the missing tasks run).
    mode : {"local", "serial", "scheduler"}, keyword-only
        ``"local"``: a :class:`dask.distributed.LocalCluster` of ``workers``
        single-threaded processes (default: one per core). ``"scheduler"``: the
        running Dask scheduler at ``scheduler`` (``tcp://HOST:PORT``).
        ``"serial"``: in this process, for debugging.
    scheduler : str, optional
        Address for ``mode="scheduler"``; giving it implies that mode.
    workers : int, optional
        LocalCluster size (default: one worker a core, :func:`default_workers`).
    batch_size : int
        Rows are written in a part file every ``batch_size`` rows or
        ``flush_seconds``, whichever comes first; >= 1.
    flush_seconds : float
        Seconds after which buffered rows are written anyway (see
        ``batch_size``); > 0.
    csv : bool
        Also write ``results.csv``.
    connect_timeout : float
        Seconds to wait for a scheduler before failing.
    threads_per_worker : int, optional
        Threads each task's compiled kernels and BLAS may use. On workers
        (``"local"`` and ``"scheduler"`` mode) the default is 1: the worker
        processes already share the cores (the worker itself runs one task at
        a time on the local cluster; a ``dask worker --nthreads K`` runs K).
        In ``"serial"`` mode the default leaves this process as it is.
    progress : callable, optional
        ``progress(done, failed, total)`` after each task.

    Returns
    -------
    SweepOutcome
        With the final table (``results.parquet``), or ``interrupted=True``
        after Ctrl-C (the rows so far are on disk; call again to resume).
    """
    if scheduler is not None:
        mode = "scheduler"
    if mode not in MODES:
        raise ParameterError(f"mode must be one of {MODES}, got mode={mode!r}")
    if mode == "scheduler" and not scheduler:
        raise ParameterError("mode='scheduler' needs a scheduler address (tcp://HOST:PORT)")
    if workers is not None:
        workers = check_int("workers", workers, minimum=1)
    batch_size = check_int("batch_size", batch_size, minimum=1)
    if threads_per_worker is not None:
        threads_per_worker = check_int("threads_per_worker", threads_per_worker, minimum=1)
    task_threads = threads_per_worker or 1  # on workers
    flush_seconds = check_positive("flush_seconds", flush_seconds)
    connect_timeout = check_positive("connect_timeout", connect_timeout)

    store = ResultStore(out, spec)
    tasks = spec.tasks()
    done = store.done_ids()
    todo = [t for t in tasks if t.task_id not in done]
    skipped = len(tasks) - len(todo)
    flusher = _Flusher(store, batch_size, flush_seconds)
    swept = spec.swept
    t0 = time.perf_counter()
    started = datetime.now(UTC).isoformat(timespec="seconds")
    ran = 0
    interrupted = False
    n_workers = 1

    def finished(row):
        nonlocal ran
        flusher.add(row)
        ran += 1
        if progress is not None:
            progress(skipped + ran, flusher.failed, len(tasks))

    client = cluster = None
    try:
        if mode == "serial" or not todo:
            for t in todo:
                finished(execute_task(spec.task, t, swept, threads_per_worker))
        else:
            from dask.distributed import as_completed

            client, cluster = _connect(mode, scheduler, workers, connect_timeout)
            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            window = max(16, 4 * n_workers)
            token = uuid.uuid4().hex[:8]
            pending = iter(todo)

            by_key = {}

            def submit(t):
                fut = client.submit(
                    execute_task,
                    spec.task,
                    t,
                    swept,
                    task_threads,
                    pure=False,
                    key=f"distswarm-{token}-{t.task_id}",
                )
                by_key[fut.key] = t
                return fut

            futures = as_completed([submit(t) for t in itertools.islice(pending, window)])
            for fut in futures:
                t = by_key.pop(fut.key)
                try:
                    row = fut.result()
                except Exception as err:  # e.g. KilledWorker after repeated worker deaths
                    row = _error_row(t, swept, err)
                finished(row)
                nxt = next(pending, None)
                if nxt is not None:
                    futures.add(submit(nxt))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        flusher.flush()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        store.log_session(
            {
                "started": started,
                "elapsed_s": round(time.perf_counter() - t0, 3),
                "mode": mode,
                "scheduler": scheduler,
                "workers": n_workers if mode != "serial" else 1,
                "threads_per_worker": task_threads if mode != "serial" else threads_per_worker,
                "ran": ran,
                "failed": flusher.failed,
                "skipped": skipped,
                "interrupted": interrupted,
                "version": __version__,
            }
        )
    table = None if interrupted else store.finalize(csv=csv)
    return SweepOutcome(
        store.out,
        table,
        len(tasks),
        ran,
        skipped,
        flusher.failed,
        time.perf_counter() - t0,
        interrupted,
    )


def resume(
    out,
    *,
    mode: str | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    batch_size: int | None = None,
    flush_seconds: float | None = None,
    csv: bool | None = None,
    connect_timeout: float | None = None,
    threads_per_worker: int | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> SweepOutcome:
    """Resume the sweep in folder ``out`` with the spec stored there.

    The options are :func:`sweep`'s; one left at None takes :func:`sweep`'s default.

    Parameters
    ----------
    out : path
        Sweep folder written by :func:`sweep` (it must hold ``spec.json``); only
        the tasks it does not hold yet run.
    mode : {"local", "serial", "scheduler"}, optional, keyword-only
        How to run the tasks (default ``"local"``; ``"scheduler"`` when
        ``scheduler`` is given).
    scheduler : str, optional, keyword-only
        Address of a running Dask scheduler (``tcp://HOST:PORT``).
    workers : int, optional, keyword-only
        LocalCluster size, >= 1 (default one worker a core,
        :func:`default_workers`).
    batch_size : int, optional, keyword-only
        Rows per part file, >= 1 (default 50).
    flush_seconds : float, optional, keyword-only
        Seconds after which buffered rows are written anyway, > 0 (default 10.0).
    csv : bool, optional, keyword-only
        Also write ``results.csv`` (default False).
    connect_timeout : float, optional, keyword-only
        Seconds to wait for a scheduler, > 0 (default 10.0).
    threads_per_worker : int, optional, keyword-only
        Threads each task's compiled kernels and BLAS may use, >= 1 (default 1 on
        workers; in ``"serial"`` mode the process is left as it is).
    progress : callable, optional, keyword-only
        ``progress(done, failed, total)`` after each task.

    Returns
    -------
    SweepOutcome
        As :func:`sweep`'s: the final table, or ``interrupted=True`` after Ctrl-C.

    Raises
    ------
    ParameterError
        If ``out`` holds no ``spec.json``, the stored spec is invalid, the task
        defaults changed since the sweep started, or an option is out of bounds.
    EngineError
        If the Dask scheduler cannot be reached within ``connect_timeout``.
    """
    given = dict(
        mode=mode,
        scheduler=scheduler,
        workers=workers,
        batch_size=batch_size,
        flush_seconds=flush_seconds,
        csv=csv,
        connect_timeout=connect_timeout,
        threads_per_worker=threads_per_worker,
        progress=progress,
    )
    store = ResultStore.open(out)
    return sweep(store.spec, out, **{k: v for k, v in given.items() if v is not None})
