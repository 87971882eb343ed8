"""The sampled-data runner for unicycle agents (thesis Ch. 3) and its recorded result.

Every control period ``dt`` each agent's controller sees the whole state
(poses and the velocities now held) and returns ``(v, ω)``; the inputs are
saturated to the controller's limits, held over the period and integrated
exactly (:func:`distswarm.dynamics.unicycle_step`). A controller is any
object with ``control(i, t, poses, velocities, dt, rng) -> (v, omega)`` and
the attributes ``info`` (a dict of floats recorded per step), ``events`` (a
list of ``(kind, j, message)`` the runner drains) and ``done``. The evader,
non-reactive traffic and the pursuers of :mod:`distswarm.pursuit` are such
controllers.

Separation (Definition 1) is checked at ``substeps`` points inside each
period; entering ``R_pz`` is a ``collision`` event for the pair.

File layout (netCDF-4, format ``distswarm-unicycle/2``): ``poses`` (time,
agent, pose = x, y, heading), ``speed`` and ``turn_rate`` (time, agent; the
input held from that record to the next, NaN at the last), ``min_distance``
(time; the smallest pair distance over the period ending there), one
variable ``info_<name>`` (time, agent) per controller info key (NaN where an
agent does not report it), the events, and the attributes of every run file
(:mod:`distswarm.records`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import check_int, check_positive, check_rng
from .._version import __version__
from ..dynamics import heading_vectors, unicycle_step
from ..errors import ParameterError
from ..records import Event, EventKind, RecordedRun, Status

__all__ = ["UnicycleResult", "load_unicycle", "simulate_unicycles"]


@dataclass
class UnicycleResult(RecordedRun):
    """A recorded unicycle run (T records, n agents). See the module docstring.

    ``system`` is ``"pursuit"`` (a hijack, :func:`distswarm.sim.run_hijack`) or
    ``"avoidance"`` (an encounter, :func:`distswarm.sim.run_encounter`).

    Parameters
    ----------
    times : ndarray, shape (T,)
        Record times, one per control period: ``0, dt, 2 dt, ...``.
    poses : ndarray, shape (T, n, 3)
        Each agent's ``[x, y, heading]`` at each record (heading in rad).
    speed : ndarray, shape (T, n)
        The speed ``v`` held from that record to the next; NaN at the last record.
    turn_rate : ndarray, shape (T, n)
        The turn rate ``ω`` (rad/s) held from that record to the next; NaN at the last
        record.
    min_distance : ndarray, shape (T,)
        The smallest pair distance over the period ending at that record (at the
        first: at the start).
    info : dict of str to ndarray
        Per controller info key, a (T, n) array of what each agent reported at each
        control period (NaN where an agent does not report it, and at the last record).
    events : list of Event
        The run's events in time order (:class:`~distswarm.records.Event`).
    status : Status
        Why the run ended.
    message : str
        How the run ended, in words (e.g. ``"reached t_final"``).
    parameters : dict
        What the run function used, JSON-ready: enough to replay the run.
    seed : int or None
        The seed recorded for provenance, None where the run was given none.
    version : str
        The distswarm version that made the run.
    system : str
        The system simulated (as :class:`~distswarm.records.RecordedRun` lists them).
    params : Params or None
        The system's parameter dataclass, where the run was made from one.
    """

    FORMAT = "distswarm-unicycle"

    times: np.ndarray
    poses: np.ndarray
    speed: np.ndarray
    turn_rate: np.ndarray
    min_distance: np.ndarray
    info: dict[str, np.ndarray]

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.poses.shape[1])

    @property
    def separation_kept(self) -> bool:
        """True if the run recorded no ``collision`` event (no pair came within ``R_pz``)."""
        return not self.events_of(EventKind.COLLISION)

    def _layout(self):
        data = {
            "poses": (("time", "agent", "pose"), self.poses),
            "speed": (("time", "agent"), self.speed),
            "turn_rate": (("time", "agent"), self.turn_rate),
            "min_distance": ("time", self.min_distance),
        }
        for k, v in self.info.items():
            data[f"info_{k}"] = (("time", "agent"), v)
        coords = {"time": self.times, "agent": np.arange(self.n), "pose": ["x", "y", "heading"]}
        return data, coords, {}

    @classmethod
    def _system_v1(cls, parameters):
        return "avoidance" if parameters.get("kind") == "encounter" else "pursuit"

    @classmethod
    def _from_layout(cls, ds, version, common):
        return cls(
            times=ds["time"].values.astype(np.float64),
            poses=ds["poses"].values,
            speed=ds["speed"].values,
            turn_rate=ds["turn_rate"].values,
            min_distance=ds["min_distance"].values,
            info={k[5:]: ds[k].values for k in ds.data_vars if k.startswith("info_")},
            **common,
        )


def load_unicycle(path) -> UnicycleResult:
    """Read a run written by :meth:`UnicycleResult.save` (:func:`distswarm.load` reads any).

    Parameters
    ----------
    path : str or os.PathLike
        The netCDF-4 file (format ``distswarm-unicycle``).

    Returns
    -------
    UnicycleResult
        The recorded run.

    Raises
    ------
    ParameterError
        If the file holds another kind of run, a format version this distswarm does
        not read, or is damaged.
    """
    return UnicycleResult.read(path)


def _pair_distances(poses_list) -> np.ndarray:
    """Smallest distance of every pair over a list of (n, 3) poses: (n, n)."""
    p = np.asarray(poses_list)[..., :2]
    diff = p[:, :, None, :] - p[:, None, :, :]
    out = np.hypot(diff[..., 0], diff[..., 1]).min(axis=0)
    np.fill_diagonal(out, np.inf)
    return out


def simulate_unicycles(
    poses0,
    controllers,
    *,
    dt: float,
    t_final: float,
    R_pz: float | None = None,
    speeds0=None,
    rng=None,
    seed: int | None = None,
    substeps: int = 4,
    stop_on_collision: bool = False,
    stop_when_done: bool = True,
    parameters: dict | None = None,
) -> UnicycleResult:
    """Run unicycle agents under their controllers (thesis eqs. 3.1, 3.13-3.15).

    Parameters
    ----------
    poses0 : array_like (n, 3)
        Initial ``[x, y, heading]``.
    controllers : sequence of n controllers
        See the module docstring.
    dt : float
        Control period (inputs held over it).
    t_final : float
        Final time, > 0: the run takes ``ceil(t_final / dt)`` control periods.
    R_pz : float, optional
        Protected-zone radius for the separation check; no check if None.
    speeds0 : array_like (n,), optional
        The speeds held before the first control (what neighbours measure at
        t = 0); default the first command's speeds are measured as zero.
    rng : numpy.random.Generator, optional
        For stochastic controllers; default ``default_rng(seed)``.
    seed : int, optional
        Recorded as the run's seed (and the default ``rng``'s).
    substeps : int
        Separation samples inside each period.
    stop_on_collision : bool
        End with ``Status.SEPARATION_LOST`` at the first collision event.
    stop_when_done : bool
        End with ``Status.ARRIVED`` once every controller reports ``done``.
    parameters : dict, optional
        Recorded with the result (JSON-serialisable).

    Returns
    -------
    UnicycleResult
        The recorded run; ``status`` is ``final_time``, ``arrived`` (every controller
        done) or ``separation_lost`` (with ``stop_on_collision``), and ``parameters``
        holds ``parameters`` with ``dt``, ``t_final``, ``R_pz`` and ``substeps`` added.
    """
    p = np.asarray(poses0, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 1 or not np.all(np.isfinite(p)):
        raise ParameterError(f"poses0 must be a finite (n, 3) array, got shape {p.shape}")
    n = len(p)
    controllers = list(controllers)
    if len(controllers) != n:
        raise ParameterError(
            f"need one controller per agent: {n} agents, {len(controllers)} controllers"
        )
    dt = check_positive("dt", dt)
    t_final = check_positive("t_final", t_final)
    substeps = check_int("substeps", substeps, minimum=1)
    if R_pz is not None:
        R_pz = check_positive("R_pz", R_pz)
    rng = check_rng(rng) if rng is not None else np.random.default_rng(seed)
    speeds = (
        np.zeros(n) if speeds0 is None else np.broadcast_to(np.asarray(speeds0, float), (n,)).copy()
    )
    steps = math.ceil(t_final / dt - 1e-9)

    events: list[Event] = []
    d0 = _pair_distances([p])  # inf on the diagonal (and for a single agent)
    inside = (d0 < R_pz) if R_pz is not None else None
    if R_pz is not None:
        for i, j in zip(*np.nonzero(np.triu(inside)), strict=True):
            events.append(
                Event(0.0, EventKind.COLLISION, int(i), int(j), "within R_pz at the start")
            )
    poses, v_rec, w_rec, dmin = [p.copy()], [], [], [float(np.min(d0))]
    infos: list[list[dict]] = []
    status, message = Status.FINAL_TIME, "reached t_final"
    t = 0.0
    for k in range(steps):
        t = k * dt
        vel = speeds[:, None] * heading_vectors(p[:, 2])
        v = np.empty(n)
        w = np.empty(n)
        step_info = []
        for i, c in enumerate(controllers):
            vi, wi = c.control(i, t, p, vel, dt, rng)
            lim = getattr(c, "limits", None)
            if lim is not None:
                vi, wi = lim.clip(vi, wi)
            if not (math.isfinite(vi) and math.isfinite(wi)):
                raise ParameterError(
                    f"controller {i} returned a non-finite input (v={vi}, omega={wi}) at t={t:g}"
                )
            v[i], w[i] = vi, wi
            step_info.append(dict(c.info))
            for kind, j, msg in c.events:
                events.append(Event(t, EventKind(kind), i, int(j), msg))
            c.events.clear()
        infos.append(step_info)
        taus = np.repeat(dt * np.arange(1, substeps + 1) / substeps, n)
        sub = list(
            unicycle_step(
                np.tile(p, (substeps, 1)), np.tile(v, substeps), np.tile(w, substeps), taus
            ).reshape(substeps, n, 3)
        )
        p_next = sub[-1]
        pair = _pair_distances(sub)
        v_rec.append(v)
        w_rec.append(w)
        dmin.append(float(np.min(pair)))
        t_next = (k + 1) * dt
        if R_pz is not None:
            now = pair < R_pz
            for i, j in zip(*np.nonzero(np.triu(now & ~inside)), strict=True):
                events.append(
                    Event(
                        t_next,
                        EventKind.COLLISION,
                        int(i),
                        int(j),
                        f"distance {pair[i, j]:.6g} < R_pz={R_pz:g}",
                    )
                )
            inside = _pair_distances([p_next]) < R_pz
        p, speeds = p_next, v
        poses.append(p.copy())
        if (
            R_pz is not None
            and stop_on_collision
            and any(e.kind is EventKind.COLLISION for e in events)
        ):
            status, message = Status.SEPARATION_LOST, "separation lost"
            break
        if stop_when_done and all(getattr(c, "done", False) for c in controllers):
            status, message = Status.ARRIVED, "every agent reached its goal"
            break
    T = len(poses)
    nanrow = np.full((1, n), np.nan)
    keys = sorted({key for row in infos for d in row for key in d})
    info = {}
    for key in keys:
        a = np.full((T, n), np.nan)
        for k, row in enumerate(infos):
            for i, d in enumerate(row):
                if key in d:
                    a[k, i] = d[key]
        info[key] = a
    return UnicycleResult(
        times=np.arange(T) * dt,
        poses=np.array(poses),
        speed=np.vstack([np.array(v_rec).reshape(-1, n), nanrow]),
        turn_rate=np.vstack([np.array(w_rec).reshape(-1, n), nanrow]),
        min_distance=np.array(dmin),
        info=info,
        events=events,
        status=status,
        message=message,
        parameters=dict(parameters or {}, dt=dt, t_final=t_final, R_pz=R_pz, substeps=substeps),
        seed=seed,
        version=__version__,
    )
