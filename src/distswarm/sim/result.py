"""The recorded result of a simulation and its self-describing file format.

A run saves to netCDF-4 (HDF5) through :mod:`xarray`, readable from pandas,
MATLAB (``ncread``), ``ncdump`` or any HDF5 tool. Layout:

* dimensions ``time``, ``agent``, ``coord`` (``x``, ``y``), ``event``, ``edge``;
* per-time variables ``positions`` (time, agent, coord), ``potential``,
  ``continuous_potential``, ``edge_count``, ``connected``, ``min_distance``,
  ``max_speed``, ``centroid`` (time, coord), and the counts since the previous
  record ``edges_born``, ``edges_lost``, ``collisions`` (absent from older files,
  which load with them None);
* events as ``event_time``, ``event_kind``, ``event_i``, ``event_j``,
  ``event_message``; the final graph as ``final_edges`` (edge, end);
* the attributes of every run file (:mod:`distswarm.records`: ``format``
  ``distswarm-run/2``, ``system``, ``status``, ``message``, ``seed``,
  ``version``, ``parameters``, ``params``) and ``method``.

Format 1 (distswarm 0.1) recorded the behaviour as its ``repr``; it loads, and
:meth:`SimulationResult.behavior` rebuilds distswarm's own behaviours from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._serial import SerialisationError, from_repr, from_spec
from ..records import Event, EventKind, RecordedRun, Status

__all__ = ["Event", "EventKind", "SimulationResult", "Status", "load"]


@dataclass
class SimulationResult(RecordedRun):
    """Everything a run of :func:`distswarm.simulate` recorded (T records, n agents).

    Parameters
    ----------
    times : ndarray (T,)
        The record times.
    positions : ndarray (T, n, 2)
        Every agent's position at each record.
    potential : ndarray (T,)
        Total potential over the current edges (thesis eq. 4.8).
    continuous_potential : ndarray (T,)
        All-pairs saturated potential (reading notes on Lemma 2).
    edge_count : ndarray (T,) int
        The number of edges of the s-disk graph at each record.
    connected : ndarray (T,) bool
        Whether the s-disk graph is connected at each record.
    min_distance : ndarray (T,)
        Smallest distance over all pairs.
    max_speed : ndarray (T,)
        Largest agent speed ``max_i ‖u_i‖``.
    centroid : ndarray (T, 2)
        The agents' mean position at each record.
    final_edges : ndarray (m, 2)
        The graph in force at the last record.
    method : str
        The time model that ran, ``"continuous"`` or ``"discrete"``.
    edges_born, edges_lost, collisions : ndarray (T,) int, or None
        The edges born, edges lost and collisions begun since the record before (at the
        first record: at its time). With ``parameters["events"] == "counted"`` these
        counts are all the run kept of them (no per-edge events); otherwise they are
        the events binned by record. None in files written before they were recorded.
    events : list of Event
        The run's events in time order (edges born and lost, collisions, failures,
        ...), as every :class:`~distswarm.records.RecordedRun`.
    status : Status
        Why the run ended.
    message : str
        How the run ended, in words (with the step or time and the cause of a failure).
    parameters : dict
        What :func:`distswarm.simulate` used, JSON-ready: enough to replay the run;
        ``parameters["behavior"]`` is the behaviour serialised (:meth:`behavior`).
    seed : int or None
        The seed recorded for provenance (the one that made ``x0``), or None.
    version : str
        The distswarm version that made the run.
    system : str
        The system simulated, e.g. ``"aggregation"`` or ``"leader-follower"``.
    params : Params or None
        The system's parameter dataclass, where the run was made from one.

    Examples
    --------
    >>> import distswarm as ds
    >>> x0 = ds.lattice(7, spacing=1.1)
    >>> res = ds.simulate(ds.Aggregation(r=1.0, s=1.2), x0, method="discrete", t_final=50.0,
    ...                   tol=1e-4)
    >>> print(res.status, res.n, res.positions.shape[1:], res.method)
    converged 7 (7, 2) discrete
    >>> int(res.edge_count[-1]), bool(res.connected.all()), round(float(res.min_distance[-1]), 2)
    (10, True, 1.0)
    >>> res.behavior()
    Aggregation(r=1.0, s=1.2)
    """

    FORMAT = "distswarm-run"

    times: np.ndarray
    positions: np.ndarray
    potential: np.ndarray
    continuous_potential: np.ndarray
    edge_count: np.ndarray
    connected: np.ndarray
    min_distance: np.ndarray
    max_speed: np.ndarray
    centroid: np.ndarray
    final_edges: np.ndarray
    method: str = "continuous"
    edges_born: np.ndarray | None = None
    edges_lost: np.ndarray | None = None
    collisions: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.positions.shape[1])

    @property
    def edge_switches(self) -> int:
        """Edges born plus edges lost over the run: from the per-record counts (a counted
        run lists no edge events), else from the events (files without the counts)."""
        if self.edges_born is not None and self.edges_lost is not None:
            return int(self.edges_born.sum() + self.edges_lost.sum())
        return len(self.events_of("edge_born")) + len(self.events_of("edge_lost"))

    @property
    def final_positions(self) -> np.ndarray:
        """Positions at the last record, shape (n, 2)."""
        return self.positions[-1]

    def behavior(self):
        """The behaviour the run was made with, rebuilt from the file's record of it.

        Returns
        -------
        Behavior
            A new behaviour of the recorded class and parameters (e.g. an
            :class:`~distswarm.behaviors.Aggregation`).

        Raises
        ------
        SerialisationError
            If the behaviour could not be serialised (the message says why) or
            its class cannot be imported here.
        """
        spec = self.parameters.get("behavior")
        if isinstance(spec, str):  # format 1: the repr of distswarm's own classes
            from .. import behaviors, potentials

            names = {
                k: getattr(behaviors, k)
                for k in ("Aggregation", "LeaderFollower", "Step", "Ramp", "Waypoints")
            }
            return from_repr(spec, {**names, "DistancePotential": potentials.DistancePotential})
        if spec is None:
            raise SerialisationError("the run records no behaviour")
        return from_spec(spec)

    # -- file format -------------------------------------------------------------
    def _layout(self):
        data = {
            "positions": (("time", "agent", "coord"), self.positions),
            "potential": ("time", self.potential),
            "continuous_potential": ("time", self.continuous_potential),
            "edge_count": ("time", self.edge_count.astype(np.int64)),
            "connected": ("time", self.connected.astype(np.int8)),
            "min_distance": ("time", self.min_distance),
            "max_speed": ("time", self.max_speed),
            "centroid": (("time", "coord"), self.centroid),
            "final_edges": (("edge", "end"), self.final_edges.astype(np.int64).reshape(-1, 2)),
        }
        for name in _COUNTS:
            if getattr(self, name) is not None:
                data[name] = ("time", np.asarray(getattr(self, name), np.int64))
        coords = {"time": self.times, "coord": ["x", "y"], "agent": np.arange(self.n)}
        return data, coords, {"method": self.method}

    def to_dataset(self):
        """The run as an :class:`xarray.Dataset` (the module docstring has the layout).

        Returns
        -------
        xarray.Dataset
            The variables and attributes the run file holds, the potentials, the
            connectivity and the per-record counts carrying a ``description``.
        """
        ds = super().to_dataset()
        ds["potential"].attrs["description"] = "sum of 0.5*(d-r)^2 over current edges (eq. 4.8)"
        ds["continuous_potential"].attrs["description"] = "all-pairs saturated potential"
        ds["connected"].attrs["description"] = "1 if the s-disk graph is connected"
        for name, text in _COUNTS.items():
            if name in ds:
                ds[name].attrs["description"] = text + " since the previous record"
        return ds

    @classmethod
    def _system_v1(cls, parameters):
        return "leader-follower" if "reference" in parameters else "aggregation"

    @classmethod
    def _from_layout(cls, ds, version, common):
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
            final_edges=ds["final_edges"].values.astype(np.int64).reshape(-1, 2),
            method=str(ds.attrs["method"]),
            **{k: ds[k].values.astype(np.int64) for k in _COUNTS if k in ds},
            **common,
        )


#: the per-record counts and their descriptions in the file
_COUNTS = {
    "edges_born": "edges born",
    "edges_lost": "edges lost",
    "collisions": "collisions begun",
}


def load(path) -> SimulationResult:
    """Read a run written by :meth:`SimulationResult.save` (:func:`distswarm.load` reads any).

    Parameters
    ----------
    path : str or path-like
        The netCDF file.

    Returns
    -------
    SimulationResult
        The recorded run, from this or an earlier format version.

    Raises
    ------
    ParameterError
        If the file is of another kind or format version, or is damaged.
    """
    return SimulationResult.read(path)
