"""Sweep specifications: a task kind, a parameter grid, replicas and one root seed.

A spec expands into tasks ``(point, replica)``. The seed of a task is
``numpy.random.SeedSequence(root, spawn_key=(point_key, replica))`` — the
child that ``SeedSequence(root).spawn`` yields at index ``point_key``, then at
``replica`` — where ``point_key`` is a stable 63-bit hash of the point's
parameter values. Adding replicas or grid points therefore never changes the
seed of a task that was already there, and the seed is an integer that
replays the task alone: ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from numbers import Integral, Real

import numpy as np

from .._validate import read_toml
from ..errors import ParameterError
from .tasks import TASKS

__all__ = ["SweepSpec", "Task", "load_spec", "point_key", "task_seed"]

_TOP_KEYS = {"task", "name", "replicas", "seed", "fixed", "grid", "points", "description"}


@dataclass(frozen=True)
class Task:
    """One task of a sweep.

    Parameters
    ----------
    point : int
        Index of the grid point in the spec's order (:meth:`SweepSpec.grid_points`),
        from 0.
    replica : int
        Replica index at that point, from 0 to ``replicas - 1``.
    params : dict
        All parameters of the task: the kind's defaults, overridden by the fixed
        and then the grid values.
    seed : int
        The task's integer seed, :func:`task_seed` of the root seed, ``key`` and
        ``replica``: in ``[0, 2**63)``.
    key : int
        The point's stable hash, :func:`point_key` of its swept values.
    """

    point: int  #: index of the grid point in the spec's order
    replica: int
    params: dict  #: all parameters (fixed and grid values)
    seed: int
    key: int  #: the point's stable hash

    @property
    def task_id(self) -> str:
        """The task's identity in the result table: ``"{key:016x}-{replica}"``.

        Returns
        -------
        str
            The point's key as 16 hex digits, a dash and the replica index; it
            does not depend on the point's position in the grid.
        """
        return f"{self.key:016x}-{self.replica}"


def _canonical(value):
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        return float(value)
    raise ParameterError(f"parameter values must be numbers, strings or booleans, got {value!r}")


def point_key(values: dict) -> int:
    """Stable 63-bit hash of a grid point's values (names sorted, JSON-canonical).

    Parameters
    ----------
    values : dict
        Parameter name to value: numbers, strings, booleans or None. An integral
        number hashes as an int and another real number as a float.

    Returns
    -------
    int
        The first 8 bytes of the SHA-256 of the canonical JSON, shifted right by
        one bit: in ``[0, 2**63)``.

    Raises
    ------
    ParameterError
        If a value is not a number, string, boolean or None.
    """
    text = json.dumps({k: _canonical(v) for k, v in sorted(values.items())}, sort_keys=True)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") >> 1


def task_seed(root: int, key: int, replica: int) -> int:
    """The integer seed of task ``(key, replica)`` under ``root`` (63 bits).

    Parameters
    ----------
    root : int
        The spec's root seed (:attr:`SweepSpec.seed`, >= 0).
    key : int
        The grid point's :func:`point_key`.
    replica : int
        The replica index at that point, from 0.

    Returns
    -------
    int
        The first 64-bit word of ``SeedSequence(root, spawn_key=(key, replica))``,
        shifted right by one bit: in ``[0, 2**63)``, a seed for
        ``numpy.random.default_rng``.
    """
    ss = np.random.SeedSequence(root, spawn_key=(key, replica))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class SweepSpec:
    """What to run.

    Parameters
    ----------
    task : str
        Task kind, a key of :data:`distswarm.experiments.tasks.TASKS`
        (``"aggregation"``).
    grid : dict of str to list
        Swept parameters; their Cartesian product forms the grid points.
    points : list of dict
        Explicit grid points, appended after the product (each may set any
        swept or fixed parameter).
    fixed : dict
        Parameters shared by every task.
    replicas : int
        Seeds per grid point, >= 1.
    seed : int
        Root seed, >= 0.
    name, description : str
        For humans.
    """

    task: str
    grid: dict = field(default_factory=dict)
    points: list = field(default_factory=list)
    fixed: dict = field(default_factory=dict)
    replicas: int = 1
    seed: int = 0
    name: str = "sweep"
    description: str = ""

    def __post_init__(self):
        if self.task not in TASKS:
            raise ParameterError(f"unknown task {self.task!r}; known: {', '.join(TASKS)}")
        valid = TASKS[self.task].parameters
        if (
            isinstance(self.replicas, bool)
            or not isinstance(self.replicas, Integral)
            or self.replicas < 1
        ):
            raise ParameterError(
                f"replicas must be an integer >= 1, got replicas={self.replicas!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, Integral) or self.seed < 0:
            raise ParameterError(f"seed must be an integer >= 0, got seed={self.seed!r}")
        if not isinstance(self.grid, dict) or not isinstance(self.fixed, dict):
            raise ParameterError("grid and fixed must be tables of parameter names to values")
        if not isinstance(self.points, list) or not all(isinstance(p, dict) for p in self.points):
            raise ParameterError("points must be a list of tables")
        names = list(self.grid) + list(self.fixed) + [k for p in self.points for k in p]
        unknown = sorted(set(names) - set(valid))
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(unknown)} for task {self.task!r}; "
                f"valid: {', '.join(valid)}"
            )
        both = sorted(set(self.grid) & set(self.fixed))
        if both:
            raise ParameterError(f"parameter(s) {', '.join(both)} are both in grid and fixed")
        for k, v in self.grid.items():
            if not isinstance(v, list) or not v:
                raise ParameterError(f"grid.{k} must be a non-empty list, got {k}={v!r}")
        if not self.grid and not self.points:
            if not self.fixed:
                raise ParameterError("empty grid: give grid values, points or fixed parameters")
        for values in [
            self.fixed,
            *self.points,
            *({k: x} for k, v in self.grid.items() for x in v),
        ]:
            for k, v in values.items():
                TASKS[self.task].check(k, _canonical(v))
        seen = {}
        for vals in self.grid_points():
            key = point_key(vals)
            if key in seen:
                raise ParameterError(f"grid point {vals} appears twice")
            seen[key] = vals

    # -- expansion ---------------------------------------------------------------
    def grid_points(self) -> list[dict]:
        """The swept values of each grid point, in order (product, then points).

        Returns
        -------
        list of dict
            One dict a point, swept parameter name to its canonical value; a
            single empty dict when there is neither a grid nor explicit points.
        """
        names = list(self.grid)
        pts = [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*self.grid.values())
        ]
        if not names:
            pts = [] if self.points else [{}]
        pts += [dict(p) for p in self.points]
        return [{k: _canonical(v) for k, v in p.items()} for p in pts]

    def tasks(self) -> list[Task]:
        """Every task, point-major then replica.

        Returns
        -------
        list of Task
            ``len(grid_points()) * replicas`` tasks, each with its full parameter
            set and seed.
        """
        out = []
        for i, vals in enumerate(self.grid_points()):
            key = point_key(vals)
            params = {**TASKS[self.task].defaults, **self.fixed, **vals}
            for rep in range(self.replicas):
                out.append(Task(i, rep, params, task_seed(self.seed, key, rep), key))
        return out

    @property
    def swept(self) -> list[str]:
        """Names of the parameters that vary between points."""
        names = list(self.grid)
        for p in self.points:
            names += [k for k in p if k not in names]
        return names

    # -- (de)serialisation -------------------------------------------------------
    def as_dict(self) -> dict:
        """The spec as a plain table, the keys of a TOML spec file.

        Returns
        -------
        dict
            ``task``, ``name``, ``description``, ``replicas``, ``seed``, ``fixed``,
            ``grid`` and ``points``, with values made JSON-canonical (integral
            numbers as int, other reals as float); :meth:`from_dict` reads it back.
        """
        return {
            "task": self.task,
            "name": self.name,
            "description": self.description,
            "replicas": int(self.replicas),
            "seed": int(self.seed),
            "fixed": {k: _canonical(v) for k, v in self.fixed.items()},
            "grid": {k: [_canonical(x) for x in v] for k, v in self.grid.items()},
            "points": [{k: _canonical(v) for k, v in p.items()} for p in self.points],
        }

    def canonical_json(self) -> str:
        """JSON that two equal specs share (used to refuse mixing results).

        Returns
        -------
        str
            :meth:`as_dict` without ``description``, dumped with sorted keys.
        """
        d = self.as_dict()
        d.pop("description")
        return json.dumps(d, sort_keys=True)

    @classmethod
    def from_dict(cls, d: dict, *, source: str = "spec") -> SweepSpec:
        """Build a spec from a table, as read from a TOML file or :meth:`as_dict`.

        Parameters
        ----------
        d : dict
            The spec's keys (see :class:`SweepSpec`); ``task`` is required.
        source : str, keyword-only
            Where the table came from (a file name), put at the start of error
            messages (default ``"spec"``).

        Returns
        -------
        SweepSpec
            The validated spec.

        Raises
        ------
        ParameterError
            If ``d`` is not a dict, has an unknown key or no ``task``, or the spec
            is invalid.
        """
        if not isinstance(d, dict):
            raise ParameterError(f"{source}: a spec must be a table")
        unknown = sorted(set(d) - _TOP_KEYS)
        if unknown:
            known = ", ".join(sorted(_TOP_KEYS))
            raise ParameterError(f"{source}: unknown key(s) {', '.join(unknown)}; known: {known}")
        if "task" not in d:
            raise ParameterError(f"{source}: missing key 'task' (one of {', '.join(TASKS)})")
        try:
            return cls(**d)
        except ParameterError as err:
            raise ParameterError(f"{source}: {err}") from None


def load_spec(path) -> SweepSpec:
    """Read a TOML sweep spec (see :class:`SweepSpec` for the keys).

    Parameters
    ----------
    path : str or path-like
        The TOML file.

    Returns
    -------
    SweepSpec
        The validated spec.

    Raises
    ------
    ParameterError
        If the file is missing or not valid TOML, has an unknown top-level key or
        no ``task``, or the spec is invalid (the message starts with ``path``).
    """
    d = read_toml(path, what="spec file")
    return SweepSpec.from_dict(d, source=str(path))
