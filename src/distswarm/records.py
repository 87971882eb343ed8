"""What every recorded run shares, and the one loader for every file distswarm writes.

Every run kind (:class:`~distswarm.sim.SimulationResult`,
:class:`~distswarm.sim.UnicycleResult`, :class:`~distswarm.sim.LargeRunResult`,
:class:`~distswarm.sim.LocalizationResult`,
:class:`~distswarm.sim.NavigationRun`) is a :class:`RecordedRun`: its
times and states as the system has them, plus the fields here (events,
status, message, the parameters the run function used, the system's parameter
dataclass, seed, version). Each saves to netCDF-4 with the attributes
``format`` (``distswarm-<kind>/<version>``), ``system``, ``status``,
``message``, ``seed`` (−1: none), ``version`` (of distswarm), ``parameters``
and ``params`` (JSON strings; ``params`` is empty when the run was not made
from a parameter dataclass).

:func:`distswarm.load` (:mod:`distswarm.sim.files`) opens any of them,
dispatching on ``format``, and reads the files of earlier format versions too.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import ClassVar

import numpy as np

from ._version import __version__
from .errors import ParameterError

__all__ = [
    "Event",
    "EventKind",
    "RecordedRun",
    "Status",
    "events_from_dataset",
    "events_to_variables",
]


class Status(StrEnum):
    """Why a run ended.

    A :class:`enum.StrEnum`: each member is its value, the string a run file
    stores in its ``status`` attribute.

    Parameters
    ----------
    value : str
        A member's value, e.g. ``"converged"``: ``Status("converged")`` is ``Status.CONVERGED``.

    Examples
    --------
    >>> import distswarm as ds
    >>> ds.Status("converged") is ds.Status.CONVERGED
    True
    >>> ds.Status.FINAL_TIME == "final_time"
    True
    """

    CONVERGED = "converged"  #: the equilibrium speed fell below the tolerance
    FINAL_TIME = "final_time"  #: reached t_final before converging
    FAILED = "failed"  #: non-finite state, coincident agents or a solver failure
    MAX_EVENTS = "max_events"  #: too many topology switches (chattering guard)
    DISCONNECTED = "disconnected"  #: the graph split and the run was told to stop there
    ARRIVED = "arrived"  #: every agent with a goal reached it (unicycle runs)
    SEPARATION_LOST = "separation_lost"  #: two agents came within R_pz and the run was told to stop


class EventKind(StrEnum):
    """What happened at an event.

    A :class:`enum.StrEnum`: each member is its value, the string a run file
    stores in its ``event_kind`` variable.

    Parameters
    ----------
    value : str
        A member's value, e.g. ``"edge_born"``: ``EventKind("edge_born")`` is
        ``EventKind.EDGE_BORN``.
    """

    EDGE_BORN = "edge_born"
    EDGE_LOST = "edge_lost"
    CONNECTIVITY_LOST = "connectivity_lost"
    CONNECTIVITY_REGAINED = "connectivity_regained"
    DISCONNECTED_START = "disconnected_start"
    COLLISION = "collision"
    FAILURE = "failure"
    STEP_SIZE = "step_size"  #: discrete step above the stability bound (warning)
    GOAL_REACHED = "goal_reached"  #: an agent reached its goal
    SOLVE_FAILED = (
        "solve_failed"  #: an optimal-control solve did not succeed (its input is still applied)
    )
    MODE_SWITCH = (
        "mode_switch"  #: a controller changed mode (e.g. the pursuer: approach to forcing)
    )
    BACKUP = "backup"  #: a controller applied its backup manoeuvre (no safe input otherwise)


@dataclass(frozen=True)
class Event:
    """One event of a run: a time, a kind, the pair involved (or −1) and a message.

    Parameters
    ----------
    time : float
        When it happened, in the run's time.
    kind : EventKind
        What happened.
    i, j : int, default -1
        The agents involved (an edge's ends, a colliding pair), −1 where none is.
    message : str, default ""
        A human-readable account of the event.
    """

    time: float
    kind: EventKind
    i: int = -1
    j: int = -1
    message: str = ""


def events_to_variables(ev: list[Event]) -> dict:
    """The events as netCDF variables along dimension ``event``.

    Parameters
    ----------
    ev : list of Event
        The run's events.

    Returns
    -------
    dict
        Variable name to ``("event", array)``: ``event_time`` (float64),
        ``event_kind`` (the kind's value, object), ``event_i`` and ``event_j``
        (int64) and ``event_message`` (object).
    """
    return {
        "event_time": ("event", np.array([e.time for e in ev], dtype=np.float64)),
        "event_kind": ("event", np.array([e.kind.value for e in ev], dtype=object)),
        "event_i": ("event", np.array([e.i for e in ev], dtype=np.int64)),
        "event_j": ("event", np.array([e.j for e in ev], dtype=np.int64)),
        "event_message": ("event", np.array([e.message for e in ev], dtype=object)),
    }


def events_from_dataset(ds) -> list[Event]:
    """The inverse of :func:`events_to_variables`.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset holding the variables ``event_time``, ``event_kind``,
        ``event_i``, ``event_j`` and ``event_message`` along ``event``.

    Returns
    -------
    list of Event
        One event per entry, in order.

    Raises
    ------
    ValueError
        If an ``event_kind`` is not an :class:`EventKind` or the variables
        differ in length.
    """
    return [
        Event(float(t), EventKind(str(k)), int(i), int(j), str(msg))
        for t, k, i, j, msg in zip(
            ds["event_time"].values,
            ds["event_kind"].values,
            ds["event_i"].values,
            ds["event_j"].values,
            ds["event_message"].values,
            strict=True,
        )
    ]


def _parse_format(fmt, path, supported: str) -> tuple[str, int]:
    """``("distswarm-run", 2)`` from ``"distswarm-run/2"``; a clear error for anything else."""
    name, _, ver = str(fmt).rpartition("/")
    digits = ver.isascii() and ver.isdigit()
    if not isinstance(fmt, str) or not name.startswith("distswarm-") or not digits:
        raise ParameterError(
            f"{path} is not a distswarm run file (format={fmt!r}); distswarm "
            f"{__version__} reads {supported}"
        )
    return name, int(ver)


def _params_v1(system: str, parameters: dict):
    """The parameter dataclass of a format-1 file, where its parameters hold every field
    (but those added since, :data:`~distswarm.params.ADDED_FIELDS`)."""
    from .params import ADDED_FIELDS, SYSTEMS

    cls = SYSTEMS.get(system)
    parameters = {**ADDED_FIELDS.get(system, {}), **parameters}
    if cls is None or not set(cls.info()) <= set(parameters):
        return None
    return cls.from_dict({k: parameters[k] for k in cls.info()})


@dataclass(kw_only=True)
class RecordedRun:
    """The fields every recorded run has (keyword-only, after the run's own arrays).

    Parameters
    ----------
    events : list of Event, keyword-only
        The run's events, in the order recorded (default none).
    status : Status, keyword-only
        Why the run ended (default ``Status.FINAL_TIME``).
    message : str, keyword-only
        A human-readable account of how the run ended (default ``""``).
    parameters : dict, keyword-only
        What the run function used, JSON-ready: enough to replay the run.
    seed : int or None, keyword-only
        The seed recorded for provenance (e.g. the one that made the start);
        None where none was given.
    version : str, keyword-only
        The distswarm version that made the run.
    system : str, keyword-only
        ``"aggregation"``, ``"leader-follower"``, ``"localization"``,
        ``"pursuit"``, ``"avoidance"``, ``"large"`` (the keys of
        :data:`distswarm.params.SYSTEMS`), ``"navigation"`` or ``"swarm"`` (a
        pair-potential behaviour of the user's).
    params : Params or None, keyword-only
        The system's parameter dataclass, where the run was made from one.

    Examples
    --------
    Every run function returns a subclass (e.g. :class:`~distswarm.sim.SimulationResult`);
    the fields shared by all of them:

    >>> import distswarm as ds
    >>> from distswarm.records import Event, EventKind
    >>> run = ds.RecordedRun(
    ...     events=[Event(1.5, EventKind.EDGE_LOST, 0, 2)], status=ds.Status.CONVERGED
    ... )
    >>> run.success, len(run.events_of("edge_lost"))
    (True, 1)
    """

    FORMAT: ClassVar[str]  #: format name, e.g. "distswarm-run"
    FORMAT_VERSION: ClassVar[int] = 2  #: the version this release writes
    READS: ClassVar[tuple[int, ...]] = (1, 2)  #: the versions it reads

    events: list[Event] = field(default_factory=list)
    status: Status = Status.FINAL_TIME
    message: str = ""
    parameters: dict = field(default_factory=dict)
    seed: int | None = None
    version: str = __version__
    system: str = ""
    params: object = None

    @classmethod
    def _reads(cls) -> str:
        """The formats this kind reads, as an error message lists them."""
        lo, hi = min(cls.READS), max(cls.READS)
        return f"{cls.FORMAT}/{lo}" + (f"-{hi}" if hi > lo else "")

    @property
    def format(self) -> str:
        """``"<name>/<version>"`` as this release writes it."""
        return f"{self.FORMAT}/{self.FORMAT_VERSION}"

    @property
    def success(self) -> bool:
        """True unless the run failed."""
        return self.status is not Status.FAILED

    def events_of(self, kind: EventKind | str) -> list[Event]:
        """The events of one kind.

        Parameters
        ----------
        kind : EventKind or str
            The kind, or its value (e.g. ``"edge_born"``).

        Returns
        -------
        list of Event
            The run's events of that kind, in the order recorded.

        Raises
        ------
        ValueError
            If ``kind`` is not an :class:`EventKind` value.
        """
        kind = EventKind(kind)
        return [e for e in self.events if e.kind is kind]

    # -- file format ----------------------------------------------------------------
    def _layout(self) -> tuple[dict, dict, dict]:
        """The run's own ``(data_vars, coords, attrs)``; the common attributes are added."""
        raise NotImplementedError

    def to_dataset(self):
        """The run as an :class:`xarray.Dataset` (the kind's module docstring has the layout).

        Returns
        -------
        xarray.Dataset
            The run's own variables and coordinates, the events along dimension
            ``event`` (:func:`events_to_variables`) and the common attributes of
            the module docstring (``format``, ``system``, ``status``, ...).
        """
        import xarray as xr

        from ._io import strict_json

        data, coords, attrs = self._layout()
        data = {**data, **events_to_variables(self.events)}
        params = "" if self.params is None else json.dumps(strict_json(self.params.to_dict()))
        attrs = {
            **attrs,
            "format": self.format,
            "system": self.system,
            "status": Status(self.status).value,
            "message": self.message,
            "seed": -1 if self.seed is None else int(self.seed),
            "version": self.version,
            "parameters": json.dumps(strict_json(self.parameters), sort_keys=True),
            "params": params,
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    @classmethod
    def _from_layout(cls, ds, version: int, common: dict) -> RecordedRun:
        """Build the run from a dataset of format ``version``; ``common`` holds the base fields."""
        raise NotImplementedError

    @classmethod
    def _system_v1(cls, parameters: dict) -> str:
        """The system a format-1 file (which did not record it) holds."""
        return ""

    @classmethod
    def from_dataset(cls, ds, *, source="dataset") -> RecordedRun:
        """Rebuild a run from :meth:`to_dataset`'s layout (this or an earlier version).

        Parameters
        ----------
        ds : xarray.Dataset
            A dataset of this kind's ``format``, of a version in :attr:`READS`.
        source : str or path-like, keyword-only
            Where the dataset came from (e.g. a file's path), named in the error
            messages (default ``"dataset"``).

        Returns
        -------
        RecordedRun
            A run of this class.

        Raises
        ------
        ParameterError
            If the dataset is of another kind or of a format version this release
            does not read, records parameters of an unknown system, or is damaged
            (a missing or malformed variable or attribute).
        """
        name, version = _parse_format(ds.attrs.get("format"), source, cls._reads())
        if name != cls.FORMAT:
            raise ParameterError(
                f"{source} holds a {name} file, not {cls.FORMAT}: open it with distswarm.load"
            )
        if version not in cls.READS:
            raise ParameterError(
                f"{source} is format {name}/{version}, newer than distswarm {__version__} "
                f"reads ({', '.join(f'{name}/{v}' for v in cls.READS)}): upgrade distswarm"
                if version > max(cls.READS)
                else f"{source} is format {name}/{version}; distswarm {__version__} reads "
                f"{', '.join(f'{name}/{v}' for v in cls.READS)}"
            )
        try:
            return cls._from_dataset(ds, version, source)
        except ParameterError:
            raise
        except (KeyError, ValueError, TypeError, AttributeError) as exc:  # JSONDecodeError too
            raise ParameterError(
                f"{source} is a damaged {name}/{version} file: {type(exc).__name__}: {exc}"
            ) from None

    @classmethod
    def _from_dataset(cls, ds, version: int, source) -> RecordedRun:
        a = ds.attrs
        parameters = json.loads(a.get("parameters", "{}"))
        seed = int(a.get("seed", -1))
        system = str(a.get("system", "")) if version >= 2 else cls._system_v1(parameters)
        params = None
        if a.get("params"):
            from .params import SYSTEMS

            if system not in SYSTEMS:
                raise ParameterError(
                    f"{source} records parameters of an unknown system {system!r} "
                    f"(known: {', '.join(SYSTEMS)})"
                )
            from .params import ADDED_FIELDS

            recorded = {**ADDED_FIELDS.get(system, {}), **json.loads(a["params"])}
            params = SYSTEMS[system].from_dict(recorded, source=str(source))
        elif version == 1:
            params = _params_v1(system, parameters)
        common = dict(
            events=events_from_dataset(ds) if "event_time" in ds else [],
            status=Status(a.get("status", Status.FINAL_TIME.value)),
            message=str(a.get("message", "")),
            parameters=parameters,
            seed=None if seed < 0 else seed,
            version=str(a.get("version", "")),
            system=system,
            params=params,
        )
        return cls._from_layout(ds, version, common)

    @classmethod
    def read(cls, path) -> RecordedRun:
        """Read a file of this kind (:func:`~distswarm.load` reads any kind).

        Parameters
        ----------
        path : str or path-like
            A netCDF-4 file written by :meth:`save`.

        Returns
        -------
        RecordedRun
            A run of this class, as :meth:`from_dataset` rebuilds it.
        """
        from ._io import read_netcdf

        return cls.from_dataset(read_netcdf(path), source=path)

    def save(self, path) -> Path:
        """Write the run to a netCDF-4 file, atomically (temporary file, then rename).

        Parameters
        ----------
        path : str or path-like
            The file to write; its folder is made where missing, and an existing
            file is replaced.

        Returns
        -------
        pathlib.Path
            The path written.
        """
        from ._io import write_netcdf

        return write_netcdf(path, self.to_dataset())
