"""Runs of the Ch. 2 baselines: Vicsek, Olfati-Saber flocking, probabilistic guidance
(consensus runs on :func:`distswarm.simulate`: :func:`run_consensus`).

:class:`BaselineRun` is their recorded run (format ``distswarm-baseline/2``):

* ``time`` (T,) and per-record series ``series_<name>`` (time): e.g. Vicsek's
  ``order`` v_a, flocking's ``deviation_energy``, guidance's ``distance``;
* frames along ``frame`` at ``frame_time``: ``positions`` (frame, agent, coord),
  ``velocities``, ``heading`` (frame, agent), ``bin`` (frame, agent), those the
  system has;
* constants ``array_<name>`` with dimensions ``<name>_0``, ``<name>_1`` ...
  (guidance's target ``pi``, chain ``M`` and ``keep_out`` mask);
* the attributes of every run file (:mod:`distswarm.records`) and ``box`` (the
  periodic box side; 0 when none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .._validate import check_int, check_seed
from ..errors import ParameterError
from ..params import ConsensusParams, FlockingParams, GuidanceParams, VicsekParams
from ..records import RecordedRun

__all__ = [
    "BaselineRun",
    "baseline_metrics",
    "run_consensus",
    "run_flocking",
    "run_guidance",
    "run_track_guidance",
    "run_vicsek",
    "tv_floor",
]

_FRAMES = ("positions", "velocities", "heading", "bin")


@dataclass
class BaselineRun(RecordedRun):
    """One run of a Ch. 2 baseline (T records, F frames, n agents): see the module.

    Parameters
    ----------
    times : ndarray, shape (T,)
        The record times (guidance: the steps, as floats).
    series : dict of str to ndarray
        Per-record series by name, each (T,) float: e.g. Vicsek's ``order`` v_a,
        flocking's ``deviation_energy``, guidance's ``distance``.
    frame_times : ndarray, shape (F,)
        The times of the frames.
    positions : ndarray, shape (F, n, 2), optional
        Every agent's position at each frame, where the system has positions.
    velocities : ndarray, shape (F, n, 2), optional
        Every agent's velocity at each frame, where the system has velocities.
    heading : ndarray, shape (F, n), optional
        Every agent's heading at each frame, where the system has headings (Vicsek).
    bins : ndarray of int, shape (F, n), optional
        Every agent's bin of the grid at each frame (guidance; −1: a removed agent).
    arrays : dict of str to ndarray
        Constants of the run by name (guidance's target ``pi``, chain ``M`` and
        ``keep_out`` mask); empty when none.
    box : float
        The periodic box side (0: none).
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

    FORMAT = "distswarm-baseline"
    READS = (2,)

    times: np.ndarray  #: (T,)
    series: dict  #: name -> (T,) float
    frame_times: np.ndarray  #: (F,)
    positions: np.ndarray | None = None  #: (F, n, 2)
    velocities: np.ndarray | None = None  #: (F, n, 2)
    heading: np.ndarray | None = None  #: (F, n)
    bins: np.ndarray | None = None  #: (F, n) int
    arrays: dict = field(default_factory=dict)  #: name -> ndarray (constants)
    box: float = 0.0  #: periodic box side (0: none)

    @property
    def n(self) -> int:
        """Number of agents (from the frames, else from the run's parameters; 0 if neither)."""
        for a in (self.positions, self.heading, self.bins):
            if a is not None:
                return int(a.shape[1])
        return int(self.parameters.get("n", self.parameters.get("agents", 0)))

    def _layout(self):
        data = {f"series_{k}": ("time", np.asarray(v, dtype=float)) for k, v in self.series.items()}
        frames = {
            "positions": (("frame", "agent", "coord"), self.positions),
            "velocities": (("frame", "agent", "coord"), self.velocities),
            "heading": (("frame", "agent"), self.heading),
            "bin": (("frame", "agent"), self.bins),
        }
        data.update({k: v for k, v in frames.items() if v[1] is not None})
        for k, v in self.arrays.items():
            v = np.asarray(v)
            data[f"array_{k}"] = (tuple(f"{k}_{i}" for i in range(v.ndim)), v)
        coords = {"time": self.times, "frame_time": ("frame", self.frame_times)}
        if self.positions is not None or self.velocities is not None:
            coords["coord"] = ["x", "y"]
        return data, coords, {"box": float(self.box)}

    @classmethod
    def _from_layout(cls, ds, version, common):
        def get(name):
            return ds[name].values if name in ds else None

        series = {k[7:]: ds[k].values for k in ds.data_vars if k.startswith("series_")}
        arrays = {k[6:]: ds[k].values for k in ds.data_vars if k.startswith("array_")}
        b = get("bin")
        return cls(
            times=ds["time"].values,
            series=series,
            frame_times=ds["frame_time"].values,
            positions=get("positions"),
            velocities=get("velocities"),
            heading=get("heading"),
            bins=None if b is None else b.astype(np.int64),
            arrays=arrays,
            box=float(ds.attrs.get("box", 0.0)),
            **common,
        )


def _check_params(params, cls):
    if params is None:
        return cls()
    if not isinstance(params, cls):
        raise ParameterError(
            f"params must be a distswarm.params.{cls.__name__}, got {type(params).__name__}"
        )
    return params


def _record_steps(steps: int, every: int) -> np.ndarray:
    """The steps recorded: 0, every ``every``-th, and the last."""
    return np.union1d(np.arange(0, steps + 1, every), [steps])


# -- consensus ---------------------------------------------------------------------------


def run_consensus(params: ConsensusParams | None = None, *, seed: int = 0, x0=None, progress=None):
    """Consensus, thesis eqs. (2.6)-(2.7), from the aggregation protocol's random connected start.

    Parameters
    ----------
    params : ConsensusParams, optional
        The set-up (default ``ConsensusParams()``): n, r, s/r, the graph (``"s-disk"``
        switching, or ``"fixed"``: the start's s-disk graph kept), the time model, dt,
        t_final, tol.
    seed : int, keyword-only
        ``numpy.random.default_rng(seed)`` draws the start
        (:func:`distswarm.random_connected`), as ``distswarm run aggregation --seed``.
    x0 : array_like, shape (n, 2), optional, keyword-only
        A start of the caller's instead.
    progress : callable, optional, keyword-only
        Passed to :func:`distswarm.simulate`.

    Returns
    -------
    SimulationResult
        Of system ``"consensus"``; collisions counted below ``0.05 r``, the
        aggregation runs' footprint.
    """
    from ..behaviors import Consensus, FixedGraphConsensus
    from ..graphs.proximity import proximity_edges
    from ..initial import as_positions, random_connected
    from .runner import simulate

    p = _check_params(params, ConsensusParams)
    seed = check_seed(seed)
    if x0 is None:
        x0 = random_connected(p.n, r=p.r, s=p.s, rng=np.random.default_rng(seed))
    else:
        x0 = as_positions(x0)
    if p.graph == "fixed":
        behavior = FixedGraphConsensus(s=p.s, edges=proximity_edges(x0, p.s))
    else:
        behavior = Consensus(s=p.s)
    res = simulate(
        behavior,
        x0,
        method=p.method,
        dt=p.dt,
        t_final=p.t_final,
        tol=p.tol,
        collision_distance=0.05 * p.r,
        seed=seed,
        parameters={"r": p.r, "s": p.s, "s_over_r": p.s_over_r, "graph": p.graph},
        progress=progress,
    )
    res.params = replace(p, n=int(x0.shape[0]))
    return res


# -- Vicsek ------------------------------------------------------------------------------


def run_vicsek(params: VicsekParams | None = None, *, seed: int = 0, progress=None) -> BaselineRun:
    """Vicsek et al. (1995) from uniform positions and headings in the periodic box.

    Parameters
    ----------
    params : VicsekParams, optional
        N, density ρ (box side ``L = √(N/ρ)``), R, v, η, steps, recording.
    seed : int, keyword-only
        ``numpy.random.default_rng(seed)`` draws the start, then each step's noise.
    progress : callable, optional, keyword-only
        Called with the step now and then.

    Returns
    -------
    BaselineRun
        Series ``order`` (v_a, their eq. 3); frames of positions and headings
        (every ``positions_every``-th record, or the first and last).
    """
    from ..behaviors.vicsek import order_parameter, vicsek_step

    p = _check_params(params, VicsekParams)
    seed = check_seed(seed)
    rng = np.random.default_rng(seed)
    L = math.sqrt(p.n / p.density)
    x = rng.uniform(0.0, L, size=(p.n, 2))
    th = rng.uniform(-math.pi, math.pi, size=p.n)
    rec = _record_steps(p.steps, p.record_every)
    order = np.empty(rec.size)
    frame_rec = np.arange(rec.size)[:: p.positions_every] if p.positions_every else np.array([0])
    frame_rec = np.union1d(frame_rec, [rec.size - 1])
    fx, fth, ft = [], [], []
    k = 0
    for step in range(p.steps + 1):
        if step == rec[k]:
            order[k] = order_parameter(th)
            if k in frame_rec:
                fx.append(x.copy())
                fth.append(th.copy())
                ft.append(float(step))
            k += 1
        if step == p.steps:
            break
        x, th = vicsek_step(
            x, th, box=L, radius=p.radius, speed=p.speed, eta=p.eta, rng=rng, backend=p.backend
        )
        if progress is not None and step % 100 == 0:
            progress(float(step))
    return BaselineRun(
        times=rec.astype(float),
        series={"order": order},
        frame_times=np.array(ft),
        positions=np.array(fx),
        heading=np.array(fth),
        box=L,
        parameters={**p.to_dict(), "box": L},
        seed=seed,
        message=f"ran {p.steps} steps",
        system="vicsek",
        params=p,
    )


# -- flocking ----------------------------------------------------------------------------


def run_flocking(params: FlockingParams | None = None, *, seed: int = 0, x0=None, progress=None):
    """Olfati-Saber's Algorithm 1 or 2 on double integrators, semi-implicit Euler steps.

    Parameters
    ----------
    params : FlockingParams, optional
        The protocol (d, r = r_over_d·d, ε, a, b, h, γ-agent and its gains), the
        start, dt, t_final, recording.
    seed : int, keyword-only
        ``numpy.random.default_rng(seed)`` draws the start: Gaussian positions of
        std ``spread`` and velocities uniform in [−2, −1]² (the paper's), or
        :func:`distswarm.random_connected` with ``r = d``, ``s = r`` at rest.
    x0 : array_like, shape (n, 2), optional, keyword-only
        Start positions of the caller's (at rest).
    progress : callable, optional, keyword-only
        Called with the time now and then.

    Returns
    -------
    BaselineRun
        Series ``deviation_energy`` (eq. 7 over d²), ``velocity_mismatch``,
        ``connectivity`` (rank L / (n − 1)), ``min_distance``, ``cohesion``
        (largest distance from the centroid), ``max_speed`` (of ‖u_i‖) and
        ``effort`` (∫ Σ‖u_i‖² dt so far); frames of positions and velocities at
        every record; with the γ-agent, its path as arrays ``gamma_q``, ``gamma_p``.
    """
    from ..behaviors.flocking import (
        Flocking,
        deviation_energy,
        relative_connectivity,
        velocity_mismatch,
    )
    from ..initial import as_positions, random_connected

    p = _check_params(params, FlockingParams)
    seed = check_seed(seed)
    rng = np.random.default_rng(seed)
    law = Flocking.from_params(p)
    if x0 is not None:
        q = as_positions(x0).copy()
        v = np.zeros_like(q)
    elif p.start == "connected":
        q = random_connected(p.n, r=p.d, s=p.r, rng=rng)
        v = np.zeros_like(q)
    else:
        q = rng.normal(scale=p.spread, size=(p.n, 2))
        v = rng.uniform(-2.0, -1.0, size=(p.n, 2))
    n = q.shape[0]
    steps = check_int("steps", math.ceil(p.t_final / p.dt - 1e-9), minimum=1)
    rec = _record_steps(steps, p.record_every)
    qr = q.mean(axis=0)
    pr = np.array([p.gamma_speed, 0.0])
    names = (
        "deviation_energy",
        "velocity_mismatch",
        "connectivity",
        "min_distance",
        "cohesion",
        "max_speed",
        "effort",
    )
    series = {k: np.empty(rec.size) for k in names}
    frames_q, frames_p, gq = [], [], []
    effort = 0.0
    k = 0
    u = law.control(q, v, (qr, pr))
    for step in range(steps + 1):
        if step == rec[k]:
            series["deviation_energy"][k] = deviation_energy(q, d=p.d, r=p.r)
            series["velocity_mismatch"][k] = velocity_mismatch(v)
            series["connectivity"][k] = relative_connectivity(q, r=p.r)
            series["min_distance"][k] = _min_distance(q)
            series["cohesion"][k] = float(np.linalg.norm(q - q.mean(axis=0), axis=1).max())
            series["max_speed"][k] = float(np.sqrt(np.einsum("ij,ij->i", u, u)).max())
            series["effort"][k] = effort
            frames_q.append(q.copy())
            frames_p.append(v.copy())
            gq.append(qr.copy())
            k += 1
        if step == steps:
            break
        effort += p.dt * float(np.einsum("ij,ij->", u, u))
        v = v + p.dt * u
        q = q + p.dt * v
        qr = qr + p.dt * pr
        u = law.control(q, v, (qr, pr))
        if not np.all(np.isfinite(u)):
            raise ParameterError(f"non-finite control at step {step + 1}: lower dt={p.dt:g}")
        if progress is not None and step % 200 == 0:
            progress((step + 1) * p.dt)
    t = rec * p.dt
    arrays = {"gamma_q": np.array(gq)} if p.gamma else {}
    return BaselineRun(
        times=t,
        series=series,
        frame_times=t.copy(),
        positions=np.array(frames_q),
        velocities=np.array(frames_p),
        arrays=arrays,
        parameters={**p.to_dict(), "n": n, "r": p.r, "c2_used": law.c2, "steps": steps},
        seed=seed,
        message=f"ran {steps} steps of dt={p.dt:g}",
        system="flocking",
        params=p if n == p.n else replace(p, n=n),
    )


def _min_distance(q) -> float:
    from scipy.spatial import cKDTree

    if q.shape[0] < 2:
        return math.inf
    d, _ = cKDTree(q).query(q, k=2)
    return float(d[:, 1].min())


# -- guidance ----------------------------------------------------------------------------


def guidance_setup(p: GuidanceParams):
    """``(pi, keep_out, M)`` of a :class:`~distswarm.params.GuidanceParams`."""
    from ..behaviors.guidance import grid_proposal, grid_target, keep_out_mask, metropolis_hastings

    mask = keep_out_mask(p.rows, p.cols, p.keep_out)
    pi = grid_target(p.rows, p.cols, p.target, mask)
    K = grid_proposal(p.rows, p.cols, mask, p.laziness)
    return pi, mask, metropolis_hastings(pi, K, mask)


def run_guidance(params: GuidanceParams | None = None, *, seed: int = 0, progress=None):
    """Probabilistic guidance (thesis eqs. 2.2-2.5): N agents each following the chain.

    Parameters
    ----------
    params : GuidanceParams, optional
        Grid, target, keep-out bins, start, laziness, steps and the removal.
    seed : int, keyword-only
        ``numpy.random.default_rng(seed)`` draws the start (``"uniform"``) and
        every transition.
    progress : callable, optional, keyword-only
        Called with the step now and then.

    Returns
    -------
    BaselineRun
        Series ``distance`` (total variation ½‖h − π‖₁ of the swarm's histogram
        h), ``predicted`` (the same of ``Mᵗ x₀``, the density of eq. 2.5, x₀
        the start's histogram, renormalised after a removal), ``agents``;
        frames of every agent's bin every 10 steps; arrays ``pi``,
        ``keep_out``, ``M``.
    """
    from ..behaviors.guidance import GuidanceChain

    p = _check_params(params, GuidanceParams)
    seed = check_seed(seed)
    rng = np.random.default_rng(seed)
    pi, mask, M = guidance_setup(p)
    chain = GuidanceChain(M)
    m = pi.size
    allowed = np.flatnonzero(~mask)
    if p.start == "corner":
        bins = np.zeros(p.agents, dtype=np.int64)
    else:
        bins = rng.choice(allowed, size=p.agents)
    dist, pred, count = [], [], []
    frames, ft = [], []
    x = np.bincount(bins, minlength=m) / bins.size
    for step in range(p.steps + 1):
        if p.remove_at and step == p.remove_at:
            keep = bins // p.cols < p.rows // 2  # the bottom half's agents stay
            bins = bins[keep]
            if bins.size == 0:
                raise ParameterError("remove_at removed every agent: none in the bottom half")
            x = np.bincount(bins, minlength=m) / bins.size
        h = np.bincount(bins, minlength=m) / bins.size
        dist.append(0.5 * np.abs(h - pi).sum())
        pred.append(0.5 * np.abs(x - pi).sum())
        count.append(bins.size)
        if step % 10 == 0 or step == p.steps:
            row = np.full(p.agents, -1, dtype=np.int64)  # -1: removed
            row[: bins.size] = bins
            frames.append(row)
            ft.append(float(step))
        if step == p.steps:
            break
        bins = chain.step(bins, rng=rng)
        x = M @ x
        if progress is not None and step % 50 == 0:
            progress(float(step))
    return BaselineRun(
        times=np.arange(p.steps + 1, dtype=float),
        series={
            "distance": np.array(dist),
            "predicted": np.array(pred),
            "agents": np.array(count, dtype=float),
        },
        frame_times=np.array(ft),
        bins=np.array(frames),
        arrays={"pi": pi, "keep_out": mask.astype(np.int8), "M": M},
        parameters={**p.to_dict(), "lambda2": chain.second_eigenvalue(pi > 0)},
        seed=seed,
        message=f"ran {p.steps} steps",
        system="guidance",
        params=p,
    )


def baseline_metrics(res) -> dict:
    """The scalars ``distswarm run`` reports for a baseline run (dispatched on its system).

    Parameters
    ----------
    res : BaselineRun
        A Vicsek, flocking or guidance run (a consensus run reports
        :func:`distswarm.sim.metrics.run_metrics`).

    Returns
    -------
    dict
        Vicsek: the final v_a and its mean and std over the second half; flocking:
        the series' last values and the start's deviation energy; guidance: the
        final distance to π, the density's, ``|λ₂|`` and the 1/√N floor; track
        guidance: the last third's mean distance of both runs, the PMAP accuracy,
        the floor and chance.

    Raises
    ------
    ParameterError
        For a run of another system.
    """
    s = res.series
    if res.system == "vicsek":
        va = s["order"]
        half = va[va.size // 2 :]
        return {
            "order_final": float(va[-1]),
            "order_mean_second_half": float(half.mean()),
            "order_std_second_half": float(half.std()),
            "box": float(res.box),
        }
    if res.system == "flocking":
        return {k: float(v[-1]) for k, v in s.items()} | {
            "deviation_energy_start": float(s["deviation_energy"][0]),
            "min_distance_over_run": float(s["min_distance"].min()),
            "connected_final": bool(s["connectivity"][-1] == 1.0),
        }
    if res.system == "guidance":
        return {
            "distance_final": float(s["distance"][-1]),
            "predicted_final": float(s["predicted"][-1]),
            "lambda2": float(res.parameters["lambda2"]),
            "agents_final": int(s["agents"][-1]),
            "floor": tv_floor(res.arrays["pi"], int(s["agents"][-1])),
        }
    if res.system == "track-guidance":
        third = max(1, s["distance"].size // 3)
        return {
            "distance_final": float(s["distance"][-third:].mean()),
            "distance_true_cell_final": float(s["distance_true_cell"][-third:].mean()),
            "accuracy_final": float(s["accuracy"][-third:].mean()),
            "floor": float(s["floor"][0]),
            "chance": 1.0 / int(res.parameters["cells"]),
        }
    raise ParameterError(f"no baseline metrics for a run of system {res.system!r}")


def tv_floor(pi, N: int) -> float:
    """The expected total variation to π of the histogram of N independent draws from π:
    the 1/√N floor a guided swarm cannot go below.

    Parameters
    ----------
    pi : array_like, shape (m,)
        The distribution.
    N : int
        Draws (agents).

    Returns
    -------
    float
        ``½ Σ_i √(2π_i(1−π_i)/(πN))`` (the normal approximation of ``E|h_i − π_i|``).
    """
    pi = np.asarray(pi, dtype=float)
    return float(0.5 * np.sum(np.sqrt(2.0 * pi * (1.0 - pi) / (math.pi * N))))


# -- the comparison study (issue 16, item 6) ---------------------------------------------

#: what each law's agent must sense (the comparison study's last column)
SENSING = {
    "aggregation": "relative positions",
    "consensus": "relative positions",
    "flocking": "relative positions and velocities",
    "flocking-gamma": "relative positions and velocities, and its own position and velocity "
    "against the gamma-agent's",
}


def comparison_run(params, *, seed: int = 0) -> dict:
    """One run of the comparison study: a law from the aggregation runs' start.

    The start is :func:`distswarm.random_connected` (r = 1, s = s_over_r), seeded by
    ``numpy.random.default_rng(seed)``, the same for every law; the sensing range
    is s for all (the s-disk graph; Olfati-Saber's ``‖q_j − q_i‖ < r`` with his
    r = s and lattice distance d = 1). Single integrators (aggregation eq. 4.6,
    consensus eq. 2.6) take Euler steps of ``dt``, split where the graph's degree
    asks (``h · 2 · max degree <= 1``: consensus packs every agent of a component
    into one disk, where a fixed step would diverge); the double integrators of
    flocking steps of ``dt / 5``, from rest; Algorithm 2's γ-agent sits at the
    start's centroid at rest. Sampled every ``dt`` of time: collisions and the
    closest pair; every ``record_dt``: connectivity.

    Parameters
    ----------
    params : ComparisonParams
        n, the law, s/r, t_final, dt, record_dt.
    seed : int, keyword-only
        The start's seed.

    Returns
    -------
    dict
        ``collisions`` (pairs ever closer than the footprint 0.05 r),
        ``min_distance``, ``connected_kept`` (the s-disk graph connected at every
        record), ``components_final``, ``cohesion`` (largest distance from the
        centroid at the end, over r), ``deviation`` (Olfati-Saber's deviation
        energy at the end over r², d = r), ``effort`` (∫ Σ‖u_i‖² dt: speeds
        squared for single integrators, accelerations squared for flocking),
        ``final_speed`` (largest ‖ẋ_i‖ at the end), ``sensing``.
    """
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from ..behaviors import Aggregation, Consensus
    from ..behaviors.flocking import Flocking, deviation_energy
    from ..graphs.proximity import proximity_edges
    from ..initial import random_connected
    from ..params import ComparisonParams

    p = _check_params(params, ComparisonParams)
    seed = check_seed(seed)
    r, s = 1.0, p.s_over_r
    x = random_connected(p.n, r=r, s=s, rng=np.random.default_rng(seed))
    n = x.shape[0]
    foot = 0.05 * r
    flock = p.method.startswith("flocking")
    if flock:
        fp = FlockingParams(
            n=n, d=r, r_over_d=p.s_over_r, gamma=p.method == "flocking-gamma", gamma_speed=0.0
        )
        law = Flocking.from_params(fp)
        gam = (x.mean(axis=0), np.zeros(2))
        v = np.zeros_like(x)
        sub, h = 5, p.dt / 5
    else:
        law = Aggregation(r=r, s=s) if p.method == "aggregation" else Consensus(s=s)
        sub, h = 1, p.dt
    steps = math.ceil(p.t_final / p.dt - 1e-9)
    every = max(1, round(p.record_dt / p.dt))
    pairs: set = set()
    dmin = math.inf
    connected = True
    effort = 0.0

    def components(y):
        e = proximity_edges(y, s)
        g = coo_array((np.ones(e.shape[0]), (e[:, 0], e[:, 1])), shape=(n, n))
        return connected_components(g, directed=False)[0]

    speed = np.zeros_like(x)
    for k in range(steps + 1):
        tree = cKDTree(x)
        dd, _ = tree.query(x, k=2)
        dmin = min(dmin, float(dd[:, 1].min()))
        if dd[:, 1].min() < foot:
            pairs |= {tuple(q) for q in tree.query_pairs(foot, output_type="ndarray").tolist()}
        if k % every == 0 or k == steps:
            connected = connected and components(x) == 1
        if k == steps:
            break
        if not flock:  # Euler's stability: h·λ_max(L) <= 2 with λ_max <= 2·(max degree)
            deg = np.bincount(proximity_edges(x, s).ravel(), minlength=n).max(initial=0)
            sub = max(1, math.ceil(p.dt * 2 * deg))
            h = p.dt / sub
        for _ in range(sub):
            if flock:
                u = law.control(x, v, gam)
                effort += h * float(np.einsum("ij,ij->", u, u))
                v = v + h * u
                x = x + h * v
                speed = v
            else:
                u = law.control(x)
                effort += h * float(np.einsum("ij,ij->", u, u))
                x = x + h * u
                speed = u
        if not flock and float(np.abs(speed).max()) < 1e-12:
            break  # at rest: nothing changes any more (the last samples hold)
    return {
        "collisions": len(pairs),
        "min_distance": dmin,
        "connected_kept": bool(connected),
        "components_final": int(components(x)),
        "cohesion": float(np.linalg.norm(x - x.mean(axis=0), axis=1).max() / r),
        "deviation": deviation_energy(x, d=r, r=s),
        "effort": effort,
        "final_speed": float(np.sqrt(np.einsum("ij,ij->i", speed, speed)).max()),
        "sensing": SENSING[p.method],
    }


# -- guidance without a position fix (issue 16, item 5) ----------------------------------


def run_track_guidance(params=None, *, seed: int = 0, progress=None) -> BaselineRun:
    """Probabilistic guidance on the Ch. 6 track driven by each agent's PMAP estimate of its
    cell (eq. 6.9) from bumps, beside the same guidance driven by the true cell.

    The track is the thesis' (§6.3.1: ten cells, :data:`THESIS_WIDTHS`); the chain is
    the Metropolis-Hastings chain (:func:`~distswarm.behaviors.guidance.metropolis_hastings`)
    for the target ``π_j ∝ exp(c cos(2πj/M))`` from the proposal "stay, next or
    previous cell, 1/3 each". Every step each agent draws its move from the column
    of the cell it believes it is in (its PMAP cell; in the true-cell run, its cell),
    and makes it unless it slips (probability ``slip``: it stays). A robot bumps with
    probability ``1 − exp(−n A / D_j)``, ``n`` the other robots actually in its cell j
    (eqs. 6.1-6.2 with the true count). Each agent's filter (eq. 6.8) knows its
    commanded move and the slip probability, and expects the occupancy of the chain's
    density ``x(t) = Mᵗx₀`` (eq. 2.5) with ``x₀`` uniform; the start is uniform over
    the cells and unknown to the filter (a uniform prior).

    Parameters
    ----------
    params : TrackGuidanceParams, optional
        N, steps, the target's concentration c, slip, footprint, band thickness.
    seed : int, keyword-only
        ``numpy.random.default_rng(seed)`` draws the start, then every move, slip and
        bump; both runs start from the same cells.
    progress : callable, optional, keyword-only
        Called with the step now and then.

    Returns
    -------
    BaselineRun
        Series ``distance`` (the PMAP-driven swarm's total variation to π),
        ``distance_true_cell`` (the true-cell run's), ``accuracy`` (the fraction of
        agents whose PMAP cell is their cell), ``floor`` (the 1/√N floor); frames
        of the PMAP-driven agents' cells every 10 steps; arrays ``pi``, ``M``.
    """
    from ..behaviors.guidance import GuidanceChain, metropolis_hastings
    from ..localization.model import THESIS_WIDTHS, CircularTrack
    from ..params import TrackGuidanceParams

    p = _check_params(params, TrackGuidanceParams)
    seed = check_seed(seed)
    rng = np.random.default_rng(seed)
    track = CircularTrack(THESIS_WIDTHS, p.thickness)
    m = track.M
    D = track.areas
    A = math.pi * (2.0 * p.robot_radius) ** 2
    j = np.arange(m)
    pi = np.exp(p.concentration * np.cos(2 * math.pi * j / m))
    pi /= pi.sum()
    K = np.zeros((m, m))
    for c in range(m):
        for dst in (c, (c + 1) % m, (c - 1) % m):
            K[dst, c] += 1.0 / 3.0
    M = metropolis_hastings(pi, K)
    chain = GuidanceChain(M)
    N = p.agents
    start = rng.integers(0, m, size=N)
    x = np.full(m, 1.0 / m)  # the filter's expected density, eq. (2.5)

    def bumps(q, r):
        n_in = np.bincount(q, minlength=m)
        phi = -np.expm1(-(n_in[q] - 1) * A / D[q])
        return r.random(N) < phi

    runs = {}
    for mode in ("pmap", "true"):
        r = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[mode == "true"])
        q = start.copy()
        B = np.full((N, m), 1.0 / m)
        xt = x.copy()
        dist, acc, frames, ft = [], [], [], []
        for step in range(p.steps + 1):
            est = np.argmax(B, axis=1)
            h = np.bincount(q, minlength=m) / N
            dist.append(0.5 * np.abs(h - pi).sum())
            acc.append(float(np.mean(est == q)))
            if mode == "pmap" and (step % 10 == 0 or step == p.steps):
                frames.append(q.copy())
                ft.append(float(step))
            if step == p.steps:
                break
            acting = est if mode == "pmap" else q
            target = chain.step(acting, rng=r)
            delta = (target - acting) % m  # 0, 1 or m - 1: stay, next, previous
            made = r.random(N) >= p.slip
            q = (q + np.where(made, delta, 0)) % m
            # the filter: predict with the commanded move and the slip, then the bump
            shifted = B[np.arange(N)[:, None], (j[None, :] - delta[:, None]) % m]
            B = (1.0 - p.slip) * shifted + p.slip * B
            xt = M @ xt
            if p.occupancy == "swarm":  # the swarm's true histogram (an oracle's bound)
                occ = np.bincount(q, minlength=m) / N
            elif p.occupancy == "uniform":
                occ = x
            else:
                occ = xt
            phi_model = -np.expm1(-occ * N * A / D)
            hit = bumps(q, r)
            B = B * np.where(hit[:, None], phi_model[None, :], 1.0 - phi_model[None, :])
            B /= B.sum(axis=1, keepdims=True)
            if progress is not None and mode == "pmap" and step % 50 == 0:
                progress(float(step))
        runs[mode] = (np.array(dist), np.array(acc), frames, ft)
    floor = tv_floor(pi, N)
    d_pmap, acc, frames, ft = runs["pmap"]
    return BaselineRun(
        times=np.arange(p.steps + 1, dtype=float),
        series={
            "distance": d_pmap,
            "distance_true_cell": runs["true"][0],
            "accuracy": acc,
            "floor": np.full(p.steps + 1, floor),
        },
        frame_times=np.array(ft),
        bins=np.array(frames),
        arrays={"pi": pi, "M": M},
        parameters={**p.to_dict(), "collision_area": A, "cells": m},
        seed=seed,
        message=f"ran {p.steps} steps, PMAP-driven and true-cell-driven",
        system="track-guidance",
        params=p,
    )
