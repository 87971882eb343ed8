"""Monte Carlo sweeps on Dask: specs, seeding, resumable result tables, analysis.

The names load on first use (PEP 562): the built-in study names
(:data:`STUDIES`) come without pandas or Dask, so ``distswarm sweep --help``
can list them.
"""

from .._compat import lazy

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


__getattr__ = lazy(__name__, _LAZY)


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
