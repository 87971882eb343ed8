"""Monte Carlo sweeps on Dask: specs, seeding, resumable result tables, analysis."""

from .analysis import summarize
from .engine import SweepOutcome, execute_task, resume, sweep
from .spec import SweepSpec, Task, load_spec, point_key, task_seed
from .store import ResultStore
from .studies import STUDIES, study_spec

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
