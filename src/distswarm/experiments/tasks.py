"""Task kinds a sweep can run: a function of (parameters, seed) returning one row.

A task kind declares its parameters with defaults and types; a sweep spec that
names any other parameter is refused with the list of valid names. A task is
pure: the same parameters and seed give the same row on any worker.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validate import check_type

__all__ = ["TASKS", "TaskKind", "aggregation_task"]


@dataclass(frozen=True)
class TaskKind:
    """A runnable task kind: its function, parameter defaults and types."""

    name: str
    func: Callable[[dict, int], dict]
    defaults: dict
    types: dict
    schema: dict  #: metric column -> pandas dtype, in order

    @property
    def columns(self) -> tuple[str, ...]:
        """Metric columns the function returns."""
        return tuple(self.schema)

    @property
    def parameters(self) -> list[str]:
        return list(self.defaults)

    def check(self, name: str, value) -> None:
        """Raise :class:`ParameterError` if ``value`` has the wrong type for ``name``."""
        check_type(name, value, self.types[name])


AGGREGATION_SCHEMA = {
    "status": "string",
    "converged": "boolean",
    "connected_kept": "boolean",
    "connectivity_losses": "Int64",
    "final_potential": "Float64",
    "edges": "Int64",
    "edges_minus_2n3": "Int64",
    "min_distance": "Float64",
    "time_to_converge": "Float64",
    "final_time": "Float64",
    "edge_switches": "Int64",
    "rigid": "boolean",
}


def aggregation_task(params: dict, seed: int) -> dict:
    """The aggregation protocol from a random connected start (thesis Ch. 4).

    Parameters: ``n``, ``r``, ``s_over_r``, ``method``, ``dt``, ``t_final``,
    ``tol``. The start is :func:`distswarm.random_connected` with
    ``numpy.random.default_rng(seed)``, the same as
    ``distswarm run aggregation --seed SEED``.

    Returns one row: ``status``, ``converged``, ``connected_kept`` (connected
    at every record), ``connectivity_losses``, ``final_potential`` (eq. 4.8),
    ``edges`` (m*), ``edges_minus_2n3``, ``min_distance`` (over the run),
    ``time_to_converge`` (NaN if it did not), ``final_time``,
    ``edge_switches``, ``rigid`` (rank R(x*) = 2n − 3).
    """
    from ..behaviors import Aggregation
    from ..initial import random_connected
    from ..sim import Status, simulate
    from ..sim.metrics import run_metrics

    n, r = params["n"], params["r"]
    s = params["s_over_r"] * r
    x0 = random_connected(n, r=r, s=s, rng=np.random.default_rng(seed))
    res = simulate(
        Aggregation(r=r, s=s),
        x0,
        method=params["method"],
        dt=params["dt"],
        t_final=params["t_final"],
        tol=params["tol"],
        seed=seed,
    )
    m = run_metrics(res)
    conv = res.status is Status.CONVERGED
    return {
        "status": res.status.value,
        "converged": conv,
        "connected_kept": m["connected"],
        "connectivity_losses": m["connectivity_losses"],
        "final_potential": m["final_potential"],
        "edges": m["edges"],
        "edges_minus_2n3": m["edges"] - m["two_n_minus_3"],
        "min_distance": m["min_distance"],
        "time_to_converge": m["final_time"] if conv else math.nan,
        "final_time": m["final_time"],
        "edge_switches": m["edge_switches"],
        # run_metrics skips the dense rank above n = 2000: then unknown (NA)
        "rigid": m["rigidity_rank"] == m["two_n_minus_3"] if "rigidity_rank" in m else None,
    }


TASKS: dict[str, TaskKind] = {
    "aggregation": TaskKind(
        "aggregation",
        aggregation_task,
        defaults={
            "n": 12,
            "r": 1.0,
            "s_over_r": 1.2,
            "method": "continuous",
            "dt": 0.05,
            "t_final": 300.0,
            "tol": 1e-5,
        },
        types={
            "n": int,
            "r": float,
            "s_over_r": float,
            "method": str,
            "dt": float,
            "t_final": float,
            "tol": float,
        },
        schema=AGGREGATION_SCHEMA,
    ),
}
