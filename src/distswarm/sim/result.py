"""The recorded result of a simulation and its self-describing file format.

A run saves to netCDF-4 (HDF5) through :mod:`xarray`, readable from pandas,
MATLAB (``ncread``), ``ncdump`` or any HDF5 tool. Layout:

* dimensions ``time``, ``agent``, ``coord`` (``x``, ``y``), ``event``, ``edge``;
* per-time variables ``positions`` (time, agent, coord), ``potential``,
  ``continuous_potential``, ``edge_count``, ``connected``, ``min_distance``,
  ``max_speed``, ``centroid`` (time, coord);
* events as ``event_time``, ``event_kind``, ``event_i``, ``event_j``,
  ``event_message``; the final graph as ``final_edges`` (edge, end);
* attributes ``status``, ``message``, ``method``, ``seed``, ``version`` and
  ``parameters`` (a JSON string).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np

__all__ = ["Event", "EventKind", "SimulationResult", "Status", "load"]

FORMAT = "distswarm-run/1"


class Status(StrEnum):
    """Why a run ended."""

    CONVERGED = "converged"  #: the equilibrium speed fell below the tolerance
    FINAL_TIME = "final_time"  #: reached t_final before converging
    FAILED = "failed"  #: non-finite state, coincident agents or a solver failure
    MAX_EVENTS = "max_events"  #: too many topology switches (chattering guard)
    DISCONNECTED = "disconnected"  #: the graph split and the run was told to stop there
    ARRIVED = "arrived"  #: every agent with a goal reached it (unicycle runs)
    SEPARATION_LOST = "separation_lost"  #: two agents came within R_pz and the run was told to stop


class EventKind(StrEnum):
    """What happened at an event."""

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


@dataclass(frozen=True)
class Event:
    """One event of a run: a time, a kind, the pair involved (or −1) and a message."""

    time: float
    kind: EventKind
    i: int = -1
    j: int = -1
    message: str = ""


def events_to_variables(ev: list[Event]) -> dict:
    """The events as netCDF variables along dimension ``event``."""
    return {
        "event_time": ("event", np.array([e.time for e in ev], dtype=np.float64)),
        "event_kind": ("event", np.array([e.kind.value for e in ev], dtype=object)),
        "event_i": ("event", np.array([e.i for e in ev], dtype=np.int64)),
        "event_j": ("event", np.array([e.j for e in ev], dtype=np.int64)),
        "event_message": ("event", np.array([e.message for e in ev], dtype=object)),
    }


def events_from_dataset(ds) -> list[Event]:
    """The inverse of :func:`events_to_variables`."""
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


@dataclass
class SimulationResult:
    """Everything a run recorded (shapes: T records, n agents).

    Attributes
    ----------
    times : ndarray (T,)
    positions : ndarray (T, n, 2)
    potential : ndarray (T,)
        Total potential over the current edges (thesis eq. 4.8).
    continuous_potential : ndarray (T,)
        All-pairs saturated potential (reading notes on Lemma 2).
    edge_count : ndarray (T,) int
    connected : ndarray (T,) bool
    min_distance : ndarray (T,)
        Smallest distance over all pairs.
    max_speed : ndarray (T,)
        Largest agent speed ``max_i ‖u_i‖``.
    centroid : ndarray (T, 2)
    events : list of Event
    final_edges : ndarray (m, 2)
        The graph in force at the last record.
    status : Status
    message : str
    method : str
    parameters : dict
        Everything needed to replay the run (JSON-serialisable).
    seed : int or None
    version : str
    """

    times: np.ndarray
    positions: np.ndarray
    potential: np.ndarray
    continuous_potential: np.ndarray
    edge_count: np.ndarray
    connected: np.ndarray
    min_distance: np.ndarray
    max_speed: np.ndarray
    centroid: np.ndarray
    events: list[Event]
    final_edges: np.ndarray
    status: Status
    message: str
    method: str
    parameters: dict = field(default_factory=dict)
    seed: int | None = None
    version: str = ""

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.positions.shape[1])

    @property
    def final_positions(self) -> np.ndarray:
        """Positions at the last record, shape (n, 2)."""
        return self.positions[-1]

    @property
    def success(self) -> bool:
        """True unless the run failed."""
        return self.status is not Status.FAILED

    def events_of(self, kind: EventKind | str) -> list[Event]:
        """The events of one kind."""
        kind = EventKind(kind)
        return [e for e in self.events if e.kind is kind]

    # -- file format -------------------------------------------------------------
    def to_dataset(self):
        """The run as an :class:`xarray.Dataset` (see the module docstring for the layout)."""
        import xarray as xr

        ev = self.events
        ds = xr.Dataset(
            {
                "positions": (("time", "agent", "coord"), self.positions),
                "potential": ("time", self.potential),
                "continuous_potential": ("time", self.continuous_potential),
                "edge_count": ("time", self.edge_count.astype(np.int64)),
                "connected": ("time", self.connected.astype(np.int8)),
                "min_distance": ("time", self.min_distance),
                "max_speed": ("time", self.max_speed),
                "centroid": (("time", "coord"), self.centroid),
                **events_to_variables(ev),
                "final_edges": (("edge", "end"), self.final_edges.astype(np.int64).reshape(-1, 2)),
            },
            coords={"time": self.times, "coord": ["x", "y"], "agent": np.arange(self.n)},
            attrs={
                "format": FORMAT,
                "status": self.status.value,
                "message": self.message,
                "method": self.method,
                "seed": -1 if self.seed is None else int(self.seed),
                "version": self.version,
                "parameters": json.dumps(self.parameters, sort_keys=True),
            },
        )
        ds["potential"].attrs["description"] = "sum of 0.5*(d-r)^2 over current edges (eq. 4.8)"
        ds["continuous_potential"].attrs["description"] = "all-pairs saturated potential"
        ds["connected"].attrs["description"] = "1 if the s-disk graph is connected"
        return ds

    @classmethod
    def from_dataset(cls, ds) -> SimulationResult:
        """Rebuild a result from :meth:`to_dataset`'s layout."""
        from ..errors import ParameterError

        if ds.attrs.get("format") != FORMAT:
            raise ParameterError(
                f"not a distswarm run file: format={ds.attrs.get('format')!r}, expected {FORMAT!r}"
            )
        events = events_from_dataset(ds)
        seed = int(ds.attrs["seed"])
        return cls(
            times=ds["time"].values.astype(np.float64),
            positions=ds["positions"].values,
            potential=ds["potential"].values,
            continuous_potential=ds["continuous_potential"].values,
            edge_count=ds["edge_count"].values.astype(np.int64),
            connected=ds["connected"].values.astype(bool),
            min_distance=ds["min_distance"].values,
            max_speed=ds["max_speed"].values,
            centroid=ds["centroid"].values,
            events=events,
            final_edges=ds["final_edges"].values.astype(np.int64).reshape(-1, 2),
            status=Status(ds.attrs["status"]),
            message=str(ds.attrs["message"]),
            method=str(ds.attrs["method"]),
            parameters=json.loads(ds.attrs["parameters"]),
            seed=None if seed < 0 else seed,
            version=str(ds.attrs["version"]),
        )

    def save(self, path) -> Path:
        """Write the run to a netCDF-4 file, atomically (temporary file, then rename)."""
        from .._io import write_netcdf

        return write_netcdf(path, self.to_dataset())


def load(path) -> SimulationResult:
    """Read a run written by :meth:`SimulationResult.save`."""
    from .._io import read_netcdf

    return SimulationResult.from_dataset(read_netcdf(path))
