"""Monte Carlo sweeps on Dask: specs, seeding, resumable result tables, analysis.

The names load on first use (PEP 562): the built-in study names
(:data:`STUDIES`) come without pandas or Dask, so ``distswarm sweep --help``
can list them.
"""

import importlib

_LAZY = {
    "summarize": ".analysis",
    "SweepOutcome": ".engine",
    "execute_task": ".engine",
    "resume": ".engine",
    "sweep": ".engine",
    "SweepSpec": ".spec",
    "Task": ".spec",
    "load_spec": ".spec",
    "point_key": ".spec",
    "task_seed": ".spec",
    "ResultStore": ".store",
    "STUDIES": ".studies",
    "study_spec": ".studies",
}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "STUDIES",
    "ResultStore",
    "SweepOutcome",
    "SweepSpec",
    "Task",
    "execute_task",
    "load_spec",
    "point_key",
    "resume",
    "study_spec",
    "summarize",
    "sweep",
    "task_seed",
]
