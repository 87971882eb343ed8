"""Test-only gate: hold sweep tasks until the test releases them.

Imported into a sweep's process (``python tests/_gate.py sweep ...`` runs the
CLI) or into a ``dask worker`` (``--preload tests/_gate.py``), it replaces the
``aggregation`` task kind by one that runs the first ``DISTSWARM_TEST_HOLD_AFTER``
calls of this process as usual and holds every later call until the file
``release`` appears in the folder ``DISTSWARM_TEST_GATE``. A held call first
writes ``held-<pid>-<seed>`` there, holding the number of threads Numba and
BLAS give the task, so a test can wait for "work remains and is in flight" as a condition
instead of guessing it from a time. The rows are
those of the real task: the gate only delays them.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

from distswarm.experiments import tasks as _tasks

GATE = Path(os.environ["DISTSWARM_TEST_GATE"])
HOLD_AFTER = int(os.environ.get("DISTSWARM_TEST_HOLD_AFTER", "3"))
TIMEOUT_S = 300.0  # a held task that is never released fails loudly, not forever

_calls = 0


def _gated(params: dict, seed: int) -> dict:
    global _calls
    _calls += 1
    if _calls > HOLD_AFTER:
        import numba
        from threadpoolctl import threadpool_info

        blas = max((p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"),
                   default=0)  # fmt: skip
        tmp = GATE / f".held-{os.getpid()}-{seed}.tmp"  # written whole, then renamed
        tmp.write_text(f"{numba.get_num_threads()} {blas}")
        tmp.rename(GATE / f"held-{os.getpid()}-{seed}")
        t0 = time.monotonic()
        while not (GATE / "release").exists():
            if time.monotonic() - t0 > TIMEOUT_S:
                raise RuntimeError(f"gate {GATE} not released within {TIMEOUT_S:g} s")
            time.sleep(0.01)
    return _tasks.aggregation_task(params, seed)


# `dask worker --preload` imports this file twice (the second time by reload, in
# the same namespace): the entry is replaced, never wrapped twice.
_tasks.TASKS["aggregation"] = dataclasses.replace(_tasks.TASKS["aggregation"], func=_gated)


def dask_setup(worker):  # the hook `dask worker --preload` calls; the import did the work
    pass


if __name__ == "__main__":
    from distswarm.cli import main

    sys.exit(main(sys.argv[1:]))
