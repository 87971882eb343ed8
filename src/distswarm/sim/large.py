"""The aggregation protocol at scale: 10⁶ agents, summary recording (thesis Ch. 4, eq. 1.2).

:func:`simulate_large` is the discrete-time runner (the Euler step of eq. 1.2,
``x(k+1) = x(k) + dt·u(x(k))`` with ``u`` of eq. 4.6) stripped of everything that
grows with n in Python: a recording mode of the large-swarm engine
(:class:`distswarm.sim._engine.Engine`, which :func:`distswarm.simulate` also runs
with ``events="counted"``). Its state is a :class:`distswarm._kernels.CellSwarm`:
coordinates kept in cell order (memory locality), re-sorted into cells in two
passes over reused buffers each step, then one kernel call: the vectorised Euler
step between records, the field with per-agent statistics
(:func:`distswarm._kernels.fused_field`, which also catches coincident agents) on
record steps. It records summary metrics every ``record_every`` steps
(edge count, potential, speeds, degrees, closest pair, centroid), the number of
connected components every ``components_every`` records (an edge list and a
graph search, O(n + m)) and the positions only every ``positions_every``
records, so a 10⁶-agent run of 1,000 steps stays well under a GiB of records.

Per-edge events and per-step connectivity are what :func:`distswarm.simulate`
is for; this runner trades them for speed. A run can be checkpointed to a file
and resumed from it: the state (positions, step) is saved atomically every
``checkpoint_every`` steps, and a run given the same checkpoint path starts
from it (the records saved with it are kept).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _kernels as kernels
from .._io import atomic_write
from .._serial import spec_or_error
from .._validate import check_int, check_positions, check_positive, check_rng
from ..errors import CoincidentAgentsError, ParameterError
from ..graphs.proximity import proximity_edges
from ..records import RecordedRun, Status
from ._engine import Engine

__all__ = ["LargeRunResult", "load_large", "simulate_large", "uniform_start"]

METRICS = (
    "edge_count",  # m, edges of the s-disk graph
    "potential",  # Σ over edges of ½(d − r)² (eq. 4.8)
    "max_speed",  # max_i ‖u_i‖ (eq. 4.16)
    "mean_speed",
    "max_degree",
    "min_distance",  # the closest pair (inf if every pair is farther than about s)
    "isolated",  # agents with no neighbour
)


_INT = {"edge_count": np.int64, "max_degree": np.int64, "isolated": np.int64}


def uniform_start(n: int, *, s: float, mean_degree: float = 6.0, rng=None) -> np.ndarray:
    """``n`` agents uniform in a square sized for about ``mean_degree`` neighbours within ``s``.

    Density ``ρ = mean_degree / (π s²)``, side ``√(n / ρ)``.

    Parameters
    ----------
    n : int
        Number of agents, >= 0.
    s : float, keyword-only
        Sensing radius, > 0.
    mean_degree : float, keyword-only
        Expected number of neighbours within ``s``, > 0; default 6.0.
    rng : optional, keyword-only
        Anything :func:`numpy.random.default_rng` takes (a Generator, a seed,
        or None for fresh entropy).

    Returns
    -------
    ndarray, shape (n, 2)
        Positions uniform in ``[0, side)²`` (not centred).

    Raises
    ------
    ParameterError
        If ``n``, ``s`` or ``mean_degree`` is invalid.
    """
    n = check_int("n", n, minimum=0)
    s = check_positive("s", s)
    mean_degree = check_positive("mean_degree", mean_degree)
    rng = check_rng(rng)
    side = math.sqrt(n * math.pi * s * s / mean_degree)
    return rng.uniform(0.0, side, size=(n, 2))


@dataclass
class LargeRunResult(RecordedRun):
    """Summary records of a :func:`simulate_large` run.

    ``steps`` (records,), ``times``, one array per metric in ``metrics``,
    ``centroid`` (records, 2), ``components`` (records,; −1 where not computed),
    ``positions`` (snapshots, n, 2) at ``position_steps``, and ``final_positions``;
    the fields of every :class:`~distswarm.records.RecordedRun` (no events: this
    runner records none).

    Parameters
    ----------
    steps : ndarray of int, shape (records,)
        The step of each record (0 first, the last step run last).
    times : ndarray, shape (records,)
        The time of each record, ``steps * dt``.
    metrics : dict of str to ndarray
        One (records,) array per name of ``METRICS``: ``edge_count``, ``potential``
        (eq. 4.8), ``max_speed``, ``mean_speed``, ``max_degree``, ``min_distance`` (inf
        if every pair is farther than about ``s``) and ``isolated`` (agents with no
        neighbour); the counts are int64.
    centroid : ndarray, shape (records, 2)
        The swarm's centroid at each record.
    components : ndarray of int, shape (records,)
        The number of connected components of the s-disk graph at each record, −1
        where not computed.
    position_steps : ndarray of int, shape (snapshots,)
        The steps at which positions were kept.
    positions : ndarray, shape (snapshots, n, 2)
        The positions at ``position_steps``.
    final_positions : ndarray, shape (n, 2)
        The positions at the end of the run.
    resumed_from : int
        The step this run resumed from (0: a fresh start).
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

    FORMAT = "distswarm-large"

    steps: np.ndarray
    times: np.ndarray
    metrics: dict[str, np.ndarray]
    centroid: np.ndarray
    components: np.ndarray
    position_steps: np.ndarray
    positions: np.ndarray
    final_positions: np.ndarray
    resumed_from: int = 0  #: the step this run resumed from (0: a fresh start)

    def _layout(self):
        """Dimensions ``record``, ``snapshot``, ``agent``, ``coord``."""
        data = {
            "step": ("record", self.steps),
            "time": ("record", self.times),
            "centroid": (("record", "coord"), self.centroid),
            "components": ("record", self.components),
            "snapshot_step": ("snapshot", self.position_steps),
            "positions": (("snapshot", "agent", "coord"), self.positions),
            "final_positions": (("agent", "coord"), self.final_positions),
            **{k: ("record", v) for k, v in self.metrics.items()},
        }
        return data, {"coord": ["x", "y"]}, {"resumed_from": int(self.resumed_from)}

    @classmethod
    def _system_v1(cls, parameters):
        return "large"

    @classmethod
    def _from_layout(cls, ds, version, common):
        return cls(
            steps=ds["step"].values,
            times=ds["time"].values,
            metrics={k: ds[k].values for k in METRICS},
            centroid=ds["centroid"].values,
            components=ds["components"].values,
            position_steps=ds["snapshot_step"].values,
            positions=ds["positions"].values,
            final_positions=ds["final_positions"].values,
            resumed_from=int(ds.attrs.get("resumed_from", 0)),
            **common,
        )


def load_large(path) -> LargeRunResult:
    """Read a file written by :meth:`LargeRunResult.save` (:func:`distswarm.load` reads any).

    Parameters
    ----------
    path : str or path-like
        The netCDF file.

    Returns
    -------
    LargeRunResult
        The recorded summary run.

    Raises
    ------
    ParameterError
        If the file is of another kind or format version, or is damaged.
    """
    return LargeRunResult.read(path)


def _components(x: np.ndarray, s: float) -> int:
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = x.shape[0]
    e = proximity_edges(x, s)
    a = sp.csr_array((np.ones(e.shape[0], np.int8), (e[:, 0], e[:, 1])), shape=(n, n))
    return int(connected_components(a, directed=False)[0])


def _save_checkpoint(path: Path, x, ids, k, rec, snaps, snap_steps, params) -> None:
    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(
                fh,
                x=x,
                ids=ids,
                step=k,
                params=json.dumps(params),
                snaps=np.asarray(snaps).reshape(-1, x.shape[0], 2),
                snap_steps=np.asarray(snap_steps, np.int64),
                **{f"rec_{key}": np.asarray(v) for key, v in rec.items()},
            )

    atomic_write(path, write)


def simulate_large(
    behavior,
    x0,
    *,
    dt: float,
    steps: int,
    record_every: int = 10,
    positions_every: int = 0,
    components_every: int = 0,
    tol: float = 0.0,
    max_pairs: int = kernels.DEFAULT_MAX_EDGES,
    checkpoint=None,
    checkpoint_every: int = 0,
    progress: bool = False,
) -> LargeRunResult:
    """Run ``steps`` Euler steps of the aggregation protocol on a large swarm.

    Parameters
    ----------
    behavior : Aggregation or LeaderFollower
        The protocol (its ``r`` and ``s``), or its leader-follower control (thesis
        §5.3, every mode and reference: the leader's row set by its law after the
        protocol's kernel; ``tol`` then tests ``max_i ‖u_i − u_ℓ‖``, the rigid
        translation with the leader); behaviours with another field use
        :func:`distswarm.simulate`.
    x0 : array_like (n, 2)
        Initial positions (finite; n >= 2).
    dt : float
        Step (eq. 1.2). Stable for ``dt < 1/max degree`` (see :func:`distswarm.simulate`).
    steps : int
        Number of steps (>= 1).
    record_every : int
        Summary metrics every k-th step (the first and last always).
    positions_every : int
        Positions every k-th record (0: the first and last only).
    components_every : int
        Connected components every k-th record (0: first and last only).
    tol : float
        Stop when the maximum speed (with a leader: relative to the leader's) falls
        below it (0: never), from the reference's last breakpoint on (as
        :func:`distswarm.simulate`).
    max_pairs : int
        Refuse a graph certain to have more edges (its cost per step is O(m)).
    checkpoint : path, optional
        Checkpoint file (``.npz``): resumed from if it exists, written every
        ``checkpoint_every`` steps and at the end.
    checkpoint_every : int
        Steps between checkpoints, >= 0 (0: only at the end).
    progress : bool
        Show a progress bar (tqdm) over the steps.

    Returns
    -------
    LargeRunResult
        The summary records; ``status`` is ``final_time``, ``converged`` (the speed
        fell below ``tol``) or ``failed`` (coincident agents or a non-finite state,
        the step in ``message``), and ``system`` is ``"large"``.

    Examples
    --------
    >>> import distswarm as ds
    >>> x0 = ds.lattice(16, spacing=1.1)
    >>> res = ds.simulate_large(ds.Aggregation(r=1.0, s=1.2), x0, dt=0.05, steps=20)
    >>> print(res.status, res.steps, res.final_positions.shape)
    final_time [ 0 10 20] (16, 2)
    >>> res.metrics["edge_count"].tolist()
    [33, 33, 33]
    """
    from ..behaviors.aggregation import Aggregation
    from ..behaviors.leader import LeaderFollower

    lead = behavior if type(behavior) is LeaderFollower else None
    if not isinstance(behavior, Aggregation) or (
        lead is None and type(behavior).field is not Aggregation.field
    ):
        raise ParameterError(
            "simulate_large runs the aggregation protocol and its leader-follower control "
            f"only, got {type(behavior).__name__}; use distswarm.simulate for other behaviours"
        )
    if not kernels._compiled():
        raise ParameterError("simulate_large needs the numba backend (use_backend('numba'))")
    x = check_positions(x0, name="x0", min_agents=2).copy()
    n = x.shape[0]
    if lead is not None:
        lead.check_state(x)
    dt = check_positive("dt", dt)
    steps = check_int("steps", steps, minimum=1)
    record_every = check_int("record_every", record_every, minimum=1)
    positions_every = check_int("positions_every", positions_every, minimum=0)
    components_every = check_int("components_every", components_every, minimum=0)
    checkpoint_every = check_int("checkpoint_every", checkpoint_every, minimum=0)
    tol = check_positive("tol", tol, allow_zero=True)
    r, s = behavior.pair_potential.r, behavior.s
    # as simulate: convergence only after the reference's last jump (none for aggregation)
    breaks = np.asarray(behavior.breakpoints(steps * dt), dtype=np.float64).ravel()
    breaks = breaks[(breaks > 0.0) & (breaks < steps * dt)]
    t_quiet = float(breaks.max()) if breaks.size else 0.0
    params = {
        "n": n,
        "r": r,
        "s": s,
        "dt": dt,
        "steps": steps,
        "record_every": record_every,
        "positions_every": positions_every,
        "components_every": components_every,
        "tol": tol,
        # the start itself: a checkpoint of another start (seed, density) is not resumed
        "x0_sha256": hashlib.sha256(np.ascontiguousarray(x, dtype=np.float64)).hexdigest(),
    }
    if lead is not None:  # (an aggregation run's parameters stay those of 0.1.0 checkpoints)
        params["behavior"] = spec_or_error(lead)
    rec: dict[str, list] = {k: [] for k in ("step", *METRICS, "cx", "cy", "components")}
    snaps: list[np.ndarray] = []
    snap_steps: list[int] = []
    ids = np.arange(n)
    k0 = 0
    ck = Path(checkpoint) if checkpoint is not None else None
    if ck is not None and ck.exists():
        with np.load(ck) as z:
            saved = json.loads(str(z["params"]))
            if "x0_sha256" not in saved:  # a checkpoint of 0.1.0: it did not record its start
                saved["x0_sha256"] = params["x0_sha256"]
            if saved != params:
                raise ParameterError(
                    f"checkpoint {ck} was written with other parameters: {saved} != {params}"
                )
            x, ids, k0 = z["x"].copy(), z["ids"].copy(), int(z["step"])
            rec = {key: z[f"rec_{key}"].tolist() for key in rec}
            snaps, snap_steps = list(z["snaps"]), z["snap_steps"].tolist()

    eng = Engine(behavior, x, ids)  # the engine of simulate's counted runner, without counts
    sw = eng.sw
    n_records = len(rec["step"])

    def record(k, speed2, deg, pot, dmin, last):
        nonlocal n_records
        if rec["step"] and rec["step"][-1] == k:  # resumed from the final checkpoint
            return
        speed = np.sqrt(speed2)
        rec["step"].append(k)
        rec["edge_count"].append(int(deg.sum()) // 2)
        rec["potential"].append(pot)
        rec["max_speed"].append(float(speed.max()))
        rec["mean_speed"].append(float(speed.mean()))
        rec["max_degree"].append(int(deg.max()))
        rec["min_distance"].append(float(dmin.min()))
        rec["isolated"].append(int((deg == 0).sum()))
        rec["cx"].append(float(sw.px.mean()))
        rec["cy"].append(float(sw.py.mean()))
        want_c = last or k == 0 or (components_every and n_records % components_every == 0)
        rec["components"].append(_components(sw.x, s) if want_c else -1)
        if k == 0 or last or (positions_every and n_records % positions_every == 0):
            snaps.append(sw.positions())
            snap_steps.append(k)
        n_records += 1

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, initial=k0, desc=f"n={n}", unit="step", dynamic_ncols=True)
    status, message = Status.FINAL_TIME, f"ran {steps} steps"
    k = k0
    try:
        while True:
            if sw.sort() is None:
                raise ParameterError(
                    f"at step {k} the agents span more than {kernels.MAX_CELL_SPAN:g} cells "
                    f"of s={s!r}"
                )
            if k == k0:
                kernels.check_density(sw.x, s, sw.grid, max_pairs)
            try:
                if k % record_every == 0 or k == steps or tol > 0:
                    st = eng.stats(k * dt)  # (with a leader, its speed relative to the leader)
                    speed_max = st.speed
                    done = speed_max < tol and k * dt >= t_quiet
                    if k % record_every == 0 or k == steps or done:
                        speed2 = np.einsum("ij,ij->i", st.u, st.u)
                        record(k, speed2, st.deg, st.pot, st.dmin, k == steps or done)
                    if done:
                        what = "max speed" if lead is None else "max speed relative to the leader"
                        status, message = Status.CONVERGED, f"{what} {speed_max:.3g} < tol"
                        message += f" at step {k}"
                        break
                    if k == steps:
                        break
                    eng.advance(st.u, dt)
                else:  # a step that records nothing: the Euler update fused (and the leader's)
                    eng.step(dt, k * dt)
            except CoincidentAgentsError as err:
                status, message = Status.FAILED, f"step {k}: {err}"
                break
            if not sw.finite:
                status, message = Status.FAILED, f"non-finite state at step {k + 1}"
                break
            k += 1
            if bar is not None:
                bar.update(1)
            if ck is not None and checkpoint_every and k % checkpoint_every == 0:
                _save_checkpoint(ck, sw.x, sw.ids, k, rec, snaps, snap_steps, params)
    finally:
        if bar is not None:
            bar.close()
    if ck is not None:
        _save_checkpoint(ck, sw.x, sw.ids, k, rec, snaps, snap_steps, params)
    times = np.asarray(rec["step"], float) * dt
    return LargeRunResult(
        steps=np.asarray(rec["step"], np.int64),
        times=times,
        metrics={key: np.asarray(rec[key], _INT.get(key, float)) for key in METRICS},
        centroid=np.column_stack([rec["cx"], rec["cy"]]),
        components=np.asarray(rec["components"], np.int64),
        position_steps=np.asarray(snap_steps, np.int64),
        positions=np.asarray(snaps).reshape(-1, n, 2),
        final_positions=sw.positions(),
        status=status,
        message=message,
        parameters=params,
        resumed_from=k0,
        system="large",
    )
