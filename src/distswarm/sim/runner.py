"""The simulation runner: single-integrator agents under a behaviour.

Two time models (thesis §1.1):

* ``method="continuous"``: ``ẋ = u(x)`` (eq. 4.4) integrated by an adaptive
  Runge-Kutta solver (:func:`scipy.integrate.solve_ivp`, DOP853 by default)
  piecewise over intervals of fixed topology. Each topology switch (a pair
  crossing distance ``s``) is located as a root of an event function and the
  integration restarts there with the new edge set, so the right-hand side the
  solver sees is always smooth. For a behaviour whose field is its potential's
  compiled field (no time dependence), with the default solver, the same loop
  runs compiled (:mod:`distswarm.sim._ode`: the same method, step control,
  initial-step rule, dense output and event tolerance, the switches handled
  inside the kernel); otherwise, and on the reference backend, ``solve_ivp``.
* ``method="discrete"``: ``x[k+1] = x[k] + Δt·u(x[k])`` (eq. 1.2 with
  ``g = Δt·u``), the s-disk graph rebuilt at every step.

Both stop when the behaviour's equilibrium speed (for the aggregation
protocol the largest agent speed) falls below ``tol`` (status ``converged``),
or at ``t_final``. A behaviour whose field depends on time (a leader with a
reference signal) is passed ``t``; the continuous runner also ends a segment at
each of its :meth:`~distswarm.Behavior.breakpoints`, where the reference jumps,
and declares convergence only after the last one.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.spatial import cKDTree

from .._serial import spec_or_error
from .._validate import check_int, check_positive, check_seed
from .._version import __version__
from ..errors import CoincidentAgentsError, ParameterError
from ..graphs.connectivity import _component_count
from ..graphs.proximity import proximity_edges
from ._ode import segments
from .result import Event, EventKind, SimulationResult, Status

__all__ = ["DisconnectedStartWarning", "StepSizeWarning", "simulate"]

_METHODS = ("continuous", "discrete")
_EVENTS = ("auto", "full", "counted")
#: from this many agents, ``events="auto"`` counts the edges born and lost in discrete time.
#: The counted runner is faster at every size measured (``benchmarks/README.md``, "Counted
#: events": 2.3-3.6x at 10^3, 5.2x at 5·10^3, 6.2x at 2·10^4 agents); below this the
#: per-edge events, which swarms of the thesis' sizes are read by, stay the default
COUNTED_MIN = 20_000
_SOLVERS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


class DisconnectedStartWarning(UserWarning):
    """The initial s-disk graph is not connected."""


class StepSizeWarning(UserWarning):
    """The discrete step may be too large for the graph: Euler can oscillate."""


class _NonFinite(Exception):
    pass


def _is_connected(n: int, edges: np.ndarray) -> bool:
    return _component_count(n, edges) == 1


def _edge_lengths(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Each edge's length (compiled unless the reference backend is on: the same values)."""
    from .. import _kernels as kernels

    if kernels._compiled():
        return kernels._edge_lengths(x, edges)
    z = x[edges[:, 0]] - x[edges[:, 1]]
    return np.sqrt(np.einsum("ij,ij->i", z, z))


def _min_distance(x: np.ndarray) -> float:
    """The closest pair's distance, by a k-d tree."""
    d, _ = cKDTree(x).query(x, k=2)
    return float(d[:, 1].min())


class _Recorder:
    """Accumulates records and events; metrics are computed per record.

    ``graph_below``: every pair closer than this is an edge of the recorded graph, so a
    shorter edge is the closest pair (no k-d tree): ``inf`` for the s-disk graph itself
    (discrete time: if there is an edge the closest pair is one), ``s·(1 − 10⁻⁶)`` for the
    continuous runner's graph (a pair that is not an edge and comes within ``s − 10⁻⁹ s``
    is a located switch), 0 for a behaviour with its own graph.
    """

    def __init__(self, behavior, n: int, graph_below: float = 0.0):
        from ..behaviors.aggregation import Behavior

        self.b = behavior
        self.n = n
        self.graph_below = graph_below
        cls = type(behavior)
        # the energies of the base class: both from the edge lengths computed once
        self.plain = (
            cls.energy is Behavior.energy and cls.continuous_energy is Behavior.continuous_energy
        )
        if self.plain:
            pp = behavior.pair_potential
            self.phi_s = float(pp.energy(pp.cutoff))
        self.t: list[float] = []
        self.x: list[np.ndarray] = []
        self.pot: list[float] = []
        self.cpot: list[float] = []
        self.m: list[int] = []
        self.conn: list[bool] = []
        self.mind: list[float] = []
        self.speed: list[float] = []
        self.events: list[Event] = []
        #: per record, the edges born, edges lost and collisions begun since the one before,
        #: where the runner counts them (the counted runner); else from the events
        self.counts: list[tuple[int, int, int]] | None = None

    def record(self, t: float, x: np.ndarray, edges: np.ndarray, connected: bool, u=None):
        if u is None:
            u = self.b.field(x, edges, t)
        self.t.append(float(t))
        self.x.append(x.copy())
        m = int(edges.shape[0])
        closest = np.inf
        if self.plain:  # Behavior.energy / continuous_energy (edge_energy, saturated_energy)
            pot = 0.0
            if m:
                d = _edge_lengths(x, edges)
                pot = float(self.b.pair_potential.energy(d).sum())
                closest = float(d.min())
            self.pot.append(pot)
            self.cpot.append(pot + (self.n * (self.n - 1) // 2 - m) * self.phi_s)
        else:
            self.pot.append(self.b.energy(x, edges))
            self.cpot.append(self.b.continuous_energy(x, edges))
            if m and self.graph_below > 0:
                z = x[edges[:, 0]] - x[edges[:, 1]]
                closest = float(np.sqrt(np.einsum("ij,ij->i", z, z).min()))
        closest = closest if closest < self.graph_below else _min_distance(x)
        speed = float(np.sqrt(np.einsum("ij,ij->i", u, u)).max())
        self._append(m, connected, closest, speed)

    def record_summary(self, t, x, m, connected, pot, closest, speed, counts):
        """A record of the counted runner, from the kernel's statistics: ``m`` edges, the
        potential ``pot`` over them, the closest pair within ``s`` (``inf``: none, then a
        k-d tree), the largest speed, and ``counts`` (born, lost, begun) since the last
        record. For :class:`~distswarm.behaviors.aggregation.Behavior`'s own energies."""
        self.t.append(float(t))
        self.x.append(x)
        self.pot.append(float(pot))
        self.cpot.append(float(pot) + (self.n * (self.n - 1) // 2 - m) * self.phi_s)
        self.counts = [] if self.counts is None else self.counts
        self.counts.append(tuple(int(c) for c in counts))
        self._append(m, connected, closest if np.isfinite(closest) else _min_distance(x), speed)

    def _append(self, m, connected, closest, speed):
        self.m.append(int(m))
        self.conn.append(bool(connected))
        self.mind.append(float(closest))
        self.speed.append(float(speed))

    def _counts(self) -> np.ndarray:
        """(records, 3): the edges born, edges lost and collisions begun in each interval
        ``(t_{i-1}, t_i]`` (at ``t_0``, those at ``t_0``; none after the last record):
        counted, or from the events."""
        if self.counts is not None:
            return np.array(self.counts, dtype=np.int64).reshape(-1, 3)
        out = np.zeros((len(self.t), 3), np.int64)
        kinds = (EventKind.EDGE_BORN, EventKind.EDGE_LOST, EventKind.COLLISION)
        times = np.array(self.t)
        for col, kind in enumerate(kinds):
            ev = np.array([e.time for e in self.events if e.kind == kind])
            if ev.size and times.size:
                at = np.searchsorted(times, ev, side="left")
                out[:, col] = np.bincount(at[at < times.size], minlength=times.size)
        return out

    def event(self, t, kind, i=-1, j=-1, message=""):
        self.events.append(Event(float(t), EventKind(kind), int(i), int(j), message))

    def result(
        self, status, message, method, params, seed, final_edges, system
    ) -> SimulationResult:
        pos = np.array(self.x).reshape(-1, self.n, 2)
        counts = self._counts()
        return SimulationResult(
            times=np.array(self.t),
            positions=pos,
            potential=np.array(self.pot),
            continuous_potential=np.array(self.cpot),
            edge_count=np.array(self.m, dtype=np.int64),
            connected=np.array(self.conn, dtype=bool),
            min_distance=np.array(self.mind),
            max_speed=np.array(self.speed),
            centroid=pos.mean(axis=1),
            events=list(self.events),
            final_edges=np.asarray(final_edges, dtype=np.int64).reshape(-1, 2),
            edges_born=counts[:, 0],
            edges_lost=counts[:, 1],
            collisions=counts[:, 2],
            status=Status(status),
            message=message,
            method=method,
            parameters=params,
            seed=seed,
            version=__version__,
            system=system,
        )


def _keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Edge ``(i, j)`` as the integer ``i·n + j``; sorted edges give sorted keys."""
    return edges[:, 0] * n + edges[:, 1]


def _sorted_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """:func:`_keys`, sorted (the edge lists here come sorted; checked, sorted if not)."""
    k = _keys(edges, n)
    return k if k.size < 2 or bool(np.all(k[1:] > k[:-1])) else np.unique(k)


def _member(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For sorted unique key arrays: which entries of ``a`` are in ``b`` (a compiled merge,
    or a binary search each on the reference backend; no sort: ``np.setdiff1d`` sorts both
    arrays again)."""
    from .. import _kernels as kernels

    if b.size == 0:
        return np.zeros(a.size, dtype=bool)
    if kernels._compiled():
        return kernels._in_sorted(a, b)
    return b[np.minimum(np.searchsorted(b, a), b.size - 1)] == a


def _topology_events(rec, t, old_edges, new_edges, was_connected: bool, n: int, changes=None):
    """Record born / lost edges and connectivity changes; return the new connectivity and
    the number of edges born or lost. ``changes``: the sorted keys (:func:`_keys`) of the
    edges born and lost, where the caller knows them (else from the two edge lists)."""
    if changes is None:
        old_k, new_k = _sorted_keys(old_edges, n), _sorted_keys(new_edges, n)
        born, lost = new_k[~_member(new_k, old_k)], old_k[~_member(old_k, new_k)]
    else:
        born, lost = changes
    for key in born.tolist():
        rec.event(t, EventKind.EDGE_BORN, *divmod(key, n))
    for key in lost.tolist():
        rec.event(t, EventKind.EDGE_LOST, *divmod(key, n))
    if was_connected and not lost.size:  # edges only added: still connected
        connected = True
    elif not was_connected and not born.size:  # edges only removed: still split
        connected = False
    else:
        connected = _is_connected(n, new_edges)
    if was_connected and not connected:
        rec.event(t, EventKind.CONNECTIVITY_LOST, message="the s-disk graph split")
    elif connected and not was_connected:
        rec.event(t, EventKind.CONNECTIVITY_REGAINED)
    return connected, int(born.size + lost.size)


def simulate(
    behavior,
    x0,
    *,
    method: str = "continuous",
    t_final: float = 100.0,
    dt: float = 0.05,
    tol: float = 1e-6,
    record_dt: float | None = None,
    record_every: int = 1,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    solver: str = "DOP853",
    collision_distance: float | None = None,
    max_events: int = 100_000,
    stop_on_disconnect: bool = False,
    events: str = "auto",
    seed: int | None = None,
    parameters: dict | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Simulate single-integrator agents ``ẋ_i = u_i`` (thesis eq. 4.4) under a behaviour.

    Parameters
    ----------
    behavior : Behavior
        E.g. :class:`distswarm.Aggregation`.
    x0 : array_like, shape (n, 2)
        Initial positions, one row per agent, n >= 2, finite, no two equal.
    method : {"continuous", "discrete"}, keyword-only
        Time model (see the module docstring).
    t_final : float
        Final time, > 0.
    dt : float
        Step of the discrete model (eq. 1.2), > 0. In continuous time it is
        the default recording interval.
    tol : float
        Convergence tolerance on ``max_i ‖u_i‖`` (the equilibrium
        ``A(x*)ᵀδ* = 0`` of eq. 4.16), > 0.
    record_dt : float, optional
        Continuous time: interval of the recording grid (default ``dt``);
        topology switches are recorded in addition.
    record_every : int
        Discrete time: record every k-th step (the first and last always).
    rtol, atol : float
        Solver tolerances (continuous time).
    solver : str
        A :func:`scipy.integrate.solve_ivp` method name. ``"DOP853"`` (the default)
        runs compiled where the behaviour's field is its potential's compiled field
        (see the module docstring), ``solve_ivp`` otherwise.
    collision_distance : float, optional
        Distance below which two agents count as colliding (a ``collision``
        event); default ``0.05 r`` for behaviours with a desired distance
        ``r``, else ``0.05 s``. Point agents never collide in the thesis' sense
        (Theorem 3 is about distance 0); this threshold stands for a footprint.
    max_events : int
        Stop with status ``max_events`` after this many topology switches.
    stop_on_disconnect : bool
        Stop with status ``disconnected`` as soon as the s-disk graph splits
        (for searches that only ask whether connectivity is kept; with counted
        events, at the first record that finds it split).
    events : {"auto", "full", "counted"}
        Discrete time: ``"full"`` lists every edge born and lost and every collision
        as an event, and follows connectivity at every step; ``"counted"`` runs the
        large-swarm engine (cells, no edge list, no k-d tree; the aggregation protocol
        and its leader-follower control on the compiled backend) and keeps only the
        counts per record (``edges_born``, ``edges_lost``, ``collisions`` of the
        result) and the connectivity at the records (a split and a rejoin between
        two records go unseen; ``connectivity_lost`` / ``_regained`` events carry the
        record's time). The positions, potentials, speeds and counts are those of
        ``"full"``. ``"auto"`` (default): counted from :data:`COUNTED_MIN` agents where
        the behaviour runs on the engine and ``collision_distance <= s``, else full.
        ``parameters["events"]`` says which ran. Continuous time: always full.
    seed : int, optional
        Recorded for provenance (the seed that made ``x0``).
    parameters : dict, optional
        Extra JSON-serialisable parameters to record.
    progress : callable, optional
        Called with the current simulated time now and then.

    Returns
    -------
    SimulationResult
        ``status`` is ``converged``, ``final_time``, ``failed`` (with the
        step/time and cause in ``message``), ``max_events`` or
        ``disconnected``. In continuous time ``parameters["integrator"]`` says
        which path ran: ``"compiled"`` or ``"solve_ivp"``.

    Warns
    -----
    DisconnectedStartWarning
        If the initial graph is disconnected (also recorded as an event).

    Examples
    --------
    Seven agents of a triangular lattice, spaced 1.1, settle at the desired distance:

    >>> import distswarm as ds
    >>> x0 = ds.lattice(7, spacing=1.1)
    >>> res = ds.simulate(ds.Aggregation(r=1.0, s=1.2), x0, t_final=50.0, tol=1e-4)
    >>> print(res.status, res.method, res.final_positions.shape)
    converged continuous (7, 2)
    >>> int(res.edge_count[-1]), round(float(res.min_distance[-1]), 2)
    (10, 1.0)
    """
    from ..initial import as_positions

    if method not in _METHODS:
        raise ParameterError(f"method must be one of {_METHODS}, got method={method!r}")
    x0 = as_positions(x0, name="x0")
    behavior.check_state(x0)
    t_final = check_positive("t_final", t_final)
    dt = check_positive("dt", dt)
    tol = check_positive("tol", tol)
    record_dt = dt if record_dt is None else check_positive("record_dt", record_dt)
    record_every = check_int("record_every", record_every, minimum=1)
    rtol = check_positive("rtol", rtol)
    atol = check_positive("atol", atol)
    max_events = check_int("max_events", max_events, minimum=1)
    if solver not in _SOLVERS:
        raise ParameterError(f"solver must be one of {_SOLVERS}, got solver={solver!r}")
    if collision_distance is None:
        collision_distance = 0.05 * getattr(behavior, "r", behavior.s)
    collision_distance = check_positive("collision_distance", collision_distance, allow_zero=True)
    seed = check_seed(seed)
    stop_on_disconnect = bool(stop_on_disconnect)
    if events not in _EVENTS:
        raise ParameterError(f"events must be one of {_EVENTS}, got events={events!r}")
    counted = _counted(behavior, method, events, x0.shape[0], collision_distance)

    params = {
        "behavior": spec_or_error(behavior),
        "method": method,
        "t_final": t_final,
        "dt": dt,
        "tol": tol,
        "record_dt": record_dt,
        "record_every": record_every,
        "rtol": rtol,
        "atol": atol,
        "solver": solver,
        "collision_distance": collision_distance,
        "max_events": max_events,
        "stop_on_disconnect": stop_on_disconnect,
        "events": "counted" if counted else "full",
        "n": int(x0.shape[0]),
        **(parameters or {}),
    }
    # the compiled continuous path, or None: solve_ivp (recorded with the run)
    integrate = segments(behavior, solver) if method == "continuous" else None
    if method == "continuous":
        params["integrator"] = "compiled" if integrate is not None else "solve_ivp"
    # in discrete time the edges are the s-disk graph (unless the behaviour has its own
    # graph); in continuous time, with hysteresis
    from ..behaviors.aggregation import Behavior

    if type(behavior).edges is not Behavior.edges:
        below = 0.0
    else:
        below = np.inf if method == "discrete" else behavior.s * (1.0 - 1e-6)
    rec = _Recorder(behavior, x0.shape[0], graph_below=below)
    edges = connected = None  # (the counted runner finds them on its engine)
    if not counted:
        edges = behavior.edges(x0)
        connected = _start(rec, _is_connected(x0.shape[0], edges))
    if method == "discrete":
        run = _run_counted if counted else _run_discrete
    else:
        run = _run_continuous if integrate is None else _run_compiled
    opts = dict(
        integrate=integrate,
        t_final=t_final,
        dt=dt,
        tol=tol,
        record_dt=record_dt,
        record_every=record_every,
        rtol=rtol,
        atol=atol,
        solver=solver,
        collision_distance=collision_distance,
        max_events=max_events,
        stop_on_disconnect=stop_on_disconnect,
        breaks=_breakpoints(behavior, t_final),
        progress=progress,
    )
    status, message, final_edges = run(behavior, x0, edges, connected, rec, **opts)
    system = getattr(behavior, "system", "swarm")
    return rec.result(status, message, method, params, seed, final_edges, system)


def _start(rec, connected: bool, stacklevel: int = 3) -> bool:
    """Warn (at the caller of ``simulate``: ``stacklevel`` frames up) and record where the
    initial graph is disconnected; ``connected``."""
    if not connected:
        msg = "the initial s-disk graph is disconnected"
        warnings.warn(msg, DisconnectedStartWarning, stacklevel=stacklevel)
        rec.event(0.0, EventKind.DISCONNECTED_START, message=msg)
    return connected


def _on_engine(behavior) -> bool:
    """Whether the behaviour's discrete step is the engine's: the aggregation protocol or its
    leader-follower control, those classes themselves (a subclass may change anything)."""
    from ..behaviors.aggregation import Aggregation
    from ..behaviors.leader import LeaderFollower

    return type(behavior) in (Aggregation, LeaderFollower)


def _counted(behavior, method, events, n, collision_distance) -> bool:
    """Whether the run keeps counted events (see ``simulate``'s ``events``)."""
    from .. import _kernels as kernels

    if events == "full" or method != "discrete":
        if events == "counted":
            raise ParameterError("events='counted' is for method='discrete' only")
        return False
    why = None
    if not _on_engine(behavior):
        why = f"the engine runs Aggregation and LeaderFollower only, not {type(behavior).__name__}"
    elif not kernels._compiled():
        why = "the engine needs the numba backend"
    elif collision_distance > behavior.s:
        why = (
            f"collisions are counted within the cells of s={behavior.s:g} only, got "
            f"collision_distance={collision_distance:g} > s"
        )
    if events == "counted":
        if why is not None:
            raise ParameterError(f"events='counted': {why}")
        return True
    return why is None and n >= COUNTED_MIN


def _breakpoints(behavior, t_final: float) -> np.ndarray:
    b = np.asarray(behavior.breakpoints(t_final), dtype=np.float64).ravel()
    return np.unique(b[(b > 0.0) & (b < t_final)])


def _run_discrete(
    behavior,
    x,
    edges,
    connected,
    rec,
    *,
    t_final,
    dt,
    tol,
    record_every,
    collision_distance,
    max_events,
    stop_on_disconnect,
    breaks,
    progress,
    **_,
):
    n = x.shape[0]
    t_quiet = float(breaks[-1]) if breaks.size else 0.0  # convergence only after this
    steps = math.ceil(t_final / dt - 1e-9)
    n_switch = 0
    colliding: set = set()
    warned_dt = bool(edges.shape[0]) and _check_step(rec, 0.0, 0, dt, _max_degree(edges, n))
    try:
        u = behavior.field(x, edges)
    except CoincidentAgentsError as err:
        return Status.FAILED, f"step 0 (t=0): {err}", edges
    rec.record(0.0, x, edges, connected, u)
    for k in range(1, steps + 1):
        t = k * dt
        x_new = x + dt * u
        if not np.all(np.isfinite(x_new)):
            rec.event(t, EventKind.FAILURE, message=f"non-finite state at step {k}")
            return Status.FAILED, f"non-finite state at step {k} (t={t:g})", edges
        x = x_new
        new_edges = behavior.edges(x)
        split = False
        if not np.array_equal(edges, new_edges):
            was = connected
            connected, switched = _topology_events(rec, t, edges, new_edges, connected, n)
            n_switch += switched
            split = was and not connected
        edges = new_edges
        if not warned_dt and edges.shape[0]:
            warned_dt = _check_step(rec, t, k, dt, _max_degree(edges, n))
        colliding = _collisions(rec, t, x, collision_distance, colliding, edges, behavior.s)
        try:
            u = behavior.field(x, edges, t)
        except CoincidentAgentsError as err:
            rec.record(t, x, edges, connected, np.zeros_like(x))
            return Status.FAILED, f"step {k} (t={t:g}): {err}", edges
        speed = behavior.equilibrium_speed(u)
        done = speed < tol and t >= t_quiet
        stop = n_switch > max_events or (split and stop_on_disconnect)
        if done or stop or k == steps or k % record_every == 0:
            rec.record(t, x, edges, connected, u)
        if progress is not None and k % 100 == 0:
            progress(t)
        if done:
            msg = f"equilibrium speed {speed:.3g} < tol at step {k} (t={t:g})"
            return Status.CONVERGED, msg, edges
        if n_switch > max_events:
            return Status.MAX_EVENTS, f"more than {max_events} topology switches", edges
        if split and stop_on_disconnect:
            return Status.DISCONNECTED, f"the s-disk graph split at step {k} (t={t:g})", edges
    return Status.FINAL_TIME, f"reached t_final={t_final:g} after {steps} steps", edges


def _run_counted(
    behavior,
    x,
    edges,
    connected,
    rec,
    *,
    t_final,
    dt,
    tol,
    record_every,
    collision_distance,
    max_events,
    stop_on_disconnect,
    breaks,
    progress,
    **_,
):
    """:func:`_run_discrete` on the large-swarm engine (:class:`~distswarm.sim._engine.Engine`
    with ``track``), with counted events.

    A step between records is one kernel call (``_cells`` mode 3: the field, the Euler
    step, and the edges born and collisions begun against the previous positions, each
    pair seen from both ends); a record step, or any step of a leader, the statistics
    kernel (mode 4) and the update. Edges lost are ``born − Δm``. Connectivity is
    evaluated at the records only, and only where it can have changed since the last
    (union-find over the cells). Where there is no dense grid the steps go over the
    behaviour's own edges and field. The steps are those of :func:`_run_discrete`
    (``x + dt·u``), so the positions agree with it to the last bits of the field's sums
    (and stay close where the step is stable).
    """
    from ._engine import Engine, begun_by_edges

    n = x.shape[0]
    t_quiet = float(breaks[-1]) if breaks.size else 0.0
    steps = math.ceil(t_final / dt - 1e-9)
    c2 = collision_distance**2 if collision_distance > 0 else -1.0  # (-1: none counted)
    eng = Engine(behavior, x, track=True)
    sw = eng.sw
    since = np.zeros(3, np.int64)  # edges born, lost, collisions begun since the last record
    n_switch = 0
    m_prev = 0

    def count(m, born, hits, c2p):
        """The counts of a step into ``since``; the topology switches it made."""
        nonlocal m_prev
        if c2p < 0 < c2:  # (c2 is -1 where no collision is counted)
            hits -= n  # each agent is within the distance of itself, counted once
        born, hits = round(born) // 2, round(hits) // 2
        lost = born - (m - m_prev)
        m_prev = m
        since[:] += (born, lost, hits)
        return born + lost

    def record(t, st=None, m=0, pot=0.0):
        """Record the current state (``st`` from the statistics kernel; None: a failed
        step, with ``m`` edges and potential ``pot``, speed 0 and the closest pair at 0);
        whether the graph was found split since the last record."""
        nonlocal connected
        was = connected
        if (was and since[1]) or (not was and since[0]):  # it can have changed
            comps = sw.components()
            if comps is None:  # no dense grid
                comps = _component_count(n, behavior.edges(eng.positions()))
            connected = comps == 1
        if was and not connected:
            msg = "the s-disk graph split (found at this record; events counted)"
            rec.event(t, EventKind.CONNECTIVITY_LOST, message=msg)
        elif connected and not was:
            rec.event(t, EventKind.CONNECTIVITY_REGAINED)
        if st is None:
            closest, speed = 0.0, 0.0
        else:
            m, pot = int(st.deg.sum()) // 2, st.pot
            closest = float(st.dmin.min()) if m else np.inf
            speed = float(np.sqrt(np.einsum("ij,ij->i", st.u, st.u)).max())
        rec.record_summary(t, eng.positions(), m, connected, pot, closest, speed, since)
        since[:] = 0
        return was and not connected

    try:
        st = eng.stats(0.0, c2, c2)  # (no counts at t = 0: the previous are the current)
    except CoincidentAgentsError:
        return Status.FAILED, f"step 0 (t=0): {_coincidence(x, behavior)}", behavior.edges(x)
    m_prev = int(st.deg.sum()) // 2
    comps = sw.components()
    if comps is None:  # no dense grid
        comps = _component_count(n, behavior.edges(x))
    connected = _start(rec, comps == 1, stacklevel=4)
    warned_dt = bool(m_prev) and _check_step(rec, 0.0, 0, dt, int(st.deg.max()))
    record(0.0, st)
    cb = None  # the Euler kernel's table of the step it computed (else st.u is the field)
    for k in range(1, steps + 1):
        t = k * dt
        if cb is not None:
            eng.take(cb)
        else:
            eng.advance(st.u, dt)
        if not sw.finite:  # (the graph of the last finite state stays the run's)
            rec.event(t, EventKind.FAILURE, message=f"non-finite state at step {k}")
            msg = f"non-finite state at step {k} (t={t:g})"
            return Status.FAILED, msg, behavior.edges(eng.previous())
        # at the first step every pair within the collision distance is new (as in
        # _collisions, which starts from no colliding pair)
        c2p = -1.0 if k == 1 else c2
        planned = k % record_every == 0 or k == steps
        cb = None if planned else eng.propose(dt, c2, c2p)
        try:
            if cb is not None:
                if cb[:, 10].max() > 1.0:  # itself, and another agent at distance 0
                    raise CoincidentAgentsError("coincident agents", -1, -1)
                m = (round(cb[:, 6].sum()) - n) // 2
                born, hits = cb[:, 8].sum(), cb[:, 9].sum()
                speed = math.sqrt(float(cb[:, 5].max()))
                deg_max = int(cb[:, 7].max()) - 1
            else:
                st = eng.stats(t, c2, c2p)
                m, born, hits, speed = int(st.deg.sum()) // 2, st.born, st.hits, st.speed
                deg_max = int(st.deg.max())
        except CoincidentAgentsError:  # recorded as the full runner records it, then stop
            x_k = eng.positions()
            err = _coincidence(x_k, behavior)  # named in the caller's order
            e = behavior.edges(x_k)
            count(e.shape[0], *begun_by_edges(eng, c2, c2p), c2p)
            pot = float(behavior.pair_potential.energy(_edge_lengths(x_k, e)).sum())
            record(t, None, e.shape[0], pot)
            return Status.FAILED, f"step {k} (t={t:g}): {err}", e
        n_switch += count(m, born, hits, c2p)
        if not warned_dt and m:
            warned_dt = _check_step(rec, t, k, dt, deg_max)
        done = speed < tol and t >= t_quiet
        stop = n_switch > max_events
        split = False
        if done or stop or planned:
            if cb is not None:  # a stop found by the Euler kernel: the statistics now
                st = eng.stats(t, c2, c2p)
            split = record(t, st)
        if progress is not None and k % 100 == 0:
            progress(t)
        if done:
            msg = f"equilibrium speed {speed:.3g} < tol at step {k} (t={t:g})"
            return Status.CONVERGED, msg, behavior.edges(eng.positions())
        if stop:
            msg = f"more than {max_events} topology switches"
            return Status.MAX_EVENTS, msg, behavior.edges(eng.positions())
        if split and stop_on_disconnect:
            msg = f"the s-disk graph split by step {k} (t={t:g}; found at this record)"
            return Status.DISCONNECTED, msg, behavior.edges(eng.positions())
    msg = f"reached t_final={t_final:g} after {steps} steps"
    return Status.FINAL_TIME, msg, behavior.edges(eng.positions())


def _coincidence(x: np.ndarray, behavior) -> CoincidentAgentsError:
    """The error the field over edges raises for these positions (the first edge of
    length 0), as the full runner reports it."""
    from .._kernels import zero_edge

    e = behavior.edges(x)
    return zero_edge(e, int(np.flatnonzero(_edge_lengths(x, e) == 0.0)[0]))


def _max_degree(edges: np.ndarray, n: int) -> int:
    return int(np.bincount(edges.ravel(), minlength=n).max())


def _check_step(rec, t, k, dt, deg: int) -> bool:
    """Warn (once) when ``dt >= 1/max degree`` (``deg``).

    For edges no shorter than r/2 the Hessian of the aggregation potential has
    spectral radius at most ``2·max degree``, so Euler (eq. 1.2) is stable for
    ``dt < 1/max degree``; above that it may oscillate and chatter at the
    sensing circle. The bound is sufficient, not necessary.
    """
    if dt * deg < 1.0:
        return False
    msg = (
        f"dt={dt:g} >= 1/max degree = {1 / deg:.3g} at step {k} (t={t:g}): the Euler step "
        "may be unstable; use a smaller dt or method='continuous'"
    )
    warnings.warn(msg, StepSizeWarning, stacklevel=4)
    rec.event(t, EventKind.STEP_SIZE, message=msg)
    return True


def _collisions(rec, t, x, dist, colliding: set, edges=None, s: float = 0.0) -> set:
    """Record a ``collision`` event for each pair that newly comes within ``dist``.

    The pairs from the current s-disk ``edges`` when ``dist <= s`` (every pair within
    ``dist`` is one; ``d² <= dist²``, as the k-d tree's ``query_pairs``), else a k-d tree.
    """
    if dist <= 0:
        return colliding
    if edges is not None and dist <= s:
        z = x[edges[:, 0]] - x[edges[:, 1]]
        pairs = edges[np.einsum("ij,ij->i", z, z) <= dist * dist]
    else:
        pairs = cKDTree(x).query_pairs(dist, output_type="ndarray")
    now = set(map(tuple, pairs.tolist()))
    for i, j in sorted(now - colliding):
        d = float(np.linalg.norm(x[i] - x[j]))
        rec.event(t, EventKind.COLLISION, min(i, j), max(i, j), f"distance {d:.3g}")
    return now


_MARGIN = 0.2  # continuous time: candidates within (1 + _MARGIN)·s; the guard at half of it
_HYST = 1e-9  # continuous time: a switch is declared _HYST·s past the sensing circle


def _record_grid(t_final: float, record_dt: float, breaks: np.ndarray) -> np.ndarray:
    """Continuous time's record times: every ``record_dt``, each breakpoint (it ends a
    segment), and ``t_final`` last (k·record_dt may round past it: 3 × 0.1 > 0.3)."""
    grid = np.arange(1, math.floor(t_final / record_dt + 1e-9) + 1) * record_dt
    grid = np.append(grid[grid < t_final - 1e-9 * record_dt], t_final)
    return np.union1d(grid, breaks)


def _continuous_start(behavior, x, edges, connected, rec, tol, t_quiet):
    """The first record of a continuous run; ``(status, message, edges)`` where the run
    ends there (a coincidence, or already at rest with no breakpoint ahead), else None."""
    try:
        u0 = behavior.field(x, edges, 0.0)
    except CoincidentAgentsError as err:
        return Status.FAILED, f"t=0: {err}", edges
    rec.record(0.0, x, edges, connected, u0)
    if t_quiet == 0.0 and behavior.equilibrium_speed(u0) < tol:
        return Status.CONVERGED, "equilibrium speed < tol at t=0", edges
    return None


def _run_continuous(
    behavior,
    x,
    edges,
    connected,
    rec,
    *,
    t_final,
    tol,
    record_dt,
    rtol,
    atol,
    solver,
    collision_distance,
    max_events,
    stop_on_disconnect,
    breaks,
    progress,
    **_,
):
    n = x.shape[0]
    s = behavior.s
    # a behaviour that says its graph is fixed (``fixed_graph``) has no switches;
    # candidates still locate collisions
    switching = not getattr(behavior, "fixed_graph", False)
    margin = _MARGIN * s  # candidate pairs: within s + margin at the segment start
    hyst = _HYST * s  # a switch is declared when a pair crosses s by this much
    grid = _record_grid(t_final, record_dt, breaks)
    stops = np.append(breaks, t_final)
    t_quiet = float(breaks[-1]) if breaks.size else 0.0
    t = 0.0
    n_switch = 0
    colliding: set = set()
    done = _continuous_start(behavior, x, edges, connected, rec, tol, t_quiet)
    if done is not None:
        return done

    while True:
        cand = proximity_edges(x, s + margin)
        is_edge = _member(_keys(cand, n), _sorted_keys(edges, n))
        sign = np.where(is_edge, -1.0, 1.0)  # term = s - d for edges, d - s otherwise
        ci, cj = cand[:, 0], cand[:, 1]
        x_start = x.copy()
        seg_edges = edges

        def rhs(_t, y, seg_edges=seg_edges):
            X = y.reshape(n, 2)
            v = behavior.field(X, seg_edges, _t)
            if not np.all(np.isfinite(v)):
                raise _NonFinite(f"non-finite velocity at t={_t:g}")
            return v.ravel()

        def terms(y, ci=ci, cj=cj, sign=sign):
            X = y.reshape(n, 2)
            d = np.linalg.norm(X[ci] - X[cj], axis=1)
            return sign * (d - s) + hyst, d

        def switch(_t, y, x_start=x_start):
            g = terms(y)[0] if switching else np.empty(0)
            disp = np.linalg.norm(y.reshape(n, 2) - x_start, axis=1).max()
            return min(g.min(initial=np.inf), 0.5 * margin - disp)

        quiet = t >= t_quiet

        def converged(_t, y, quiet=quiet):
            if not quiet:  # the reference still changes: no equilibrium yet
                return 1.0
            return behavior.equilibrium_speed(rhs(_t, y).reshape(n, 2)) - tol

        def collide(_t, y):
            d = terms(y)[1]
            return (d.min(initial=np.inf) if d.size else np.inf) - collision_distance

        for ev, term in ((switch, True), (converged, True), (collide, False)):
            ev.terminal, ev.direction = term, -1.0
        t_end = float(stops[stops > t][0])
        t_eval = grid[(grid > t) & (grid <= t_end)]
        try:
            sol = solve_ivp(
                rhs,
                (t, t_end),
                x.ravel(),
                method=solver,
                t_eval=t_eval,
                events=[switch, converged, collide],
                rtol=rtol,
                atol=atol,
            )
        except CoincidentAgentsError as err:
            rec.event(t, EventKind.FAILURE, err.i, err.j, str(err))
            return Status.FAILED, f"after t={t:g}: {err}", edges
        except _NonFinite as err:
            rec.event(t, EventKind.FAILURE, message=str(err))
            return Status.FAILED, str(err), edges
        ts = np.asarray(sol.t, dtype=np.float64)
        for tk, yk in zip(ts, np.asarray(sol.y).reshape(2 * n, -1).T, strict=True):
            rec.record(tk, yk.reshape(n, 2), edges, connected)
        if collision_distance > 0:
            for tc, yc in zip(sol.t_events[2], sol.y_events[2], strict=True):
                _, d = terms(yc)
                k = int(np.argmin(d))
                pair = (int(ci[k]), int(cj[k]))
                if pair not in colliding:
                    rec.event(tc, EventKind.COLLISION, *pair, f"distance {d[k]:.3g}")
                    colliding.add(pair)
        if progress is not None:
            progress(float(ts[-1]) if ts.size else t)
        if sol.status == -1:
            rec.event(t, EventKind.FAILURE, message=sol.message)
            return Status.FAILED, f"solver failed after t={t:g}: {sol.message}", edges
        if sol.status == 0:  # reached the segment's end: t_final or a breakpoint
            if t_end >= t_final:
                return Status.FINAL_TIME, f"reached t_final={t_final:g}", edges
            t = t_end
            x = np.asarray(sol.y)[:, -1].reshape(n, 2).copy()  # t_end is on the grid
            continue
        # a terminal event: convergence or a switch
        if sol.t_events[1].size:
            t = float(sol.t_events[1][-1])
            x = sol.y_events[1][-1].reshape(n, 2)
            if not (rec.t and rec.t[-1] == t):
                rec.record(t, x, edges, connected)
            return Status.CONVERGED, f"equilibrium speed < tol={tol:g} at t={t:g}", edges
        t = float(sol.t_events[0][-1])
        x = sol.y_events[0][-1].reshape(n, 2).copy()
        g, d_now = terms(x.ravel())
        flip = np.flatnonzero(g <= 0.5 * hyst) if switching else np.empty(0, dtype=np.int64)
        if flip.size:
            flipped = _keys(cand[flip], n)  # sorted, as the candidates
            new_keys = np.setxor1d(_keys(edges, n), flipped, assume_unique=True)
            new_edges = np.stack(np.divmod(new_keys, n), axis=1).astype(np.int64)
            n_switch += flip.size
            was = connected
            born = sign[flip] > 0  # a candidate that was not an edge
            changes = (flipped[born], flipped[~born])
            connected, _ = _topology_events(rec, t, edges, new_edges, connected, n, changes)
            edges = new_edges
            rec.record(t, x, edges, connected)
            if stop_on_disconnect and was and not connected:
                return Status.DISCONNECTED, f"the s-disk graph split at t={t:g}", edges
        if collision_distance > 0:
            close = np.flatnonzero(d_now < collision_distance).tolist()
            colliding = {(int(ci[k]), int(cj[k])) for k in close}
        if n_switch > max_events:
            return Status.MAX_EVENTS, f"more than {max_events} topology switches by t={t:g}", edges
        if t >= t_final:
            return Status.FINAL_TIME, f"reached t_final={t_final:g}", edges


#: switch events the compiled path handles in one call before the runner replays them
_SWITCHES_PER_CALL = 4096


def _run_compiled(
    behavior,
    x,
    edges,
    connected,
    rec,
    *,
    integrate,
    t_final,
    tol,
    record_dt,
    rtol,
    atol,
    collision_distance,
    max_events,
    stop_on_disconnect,
    breaks,
    progress,
    **_,
):
    """:func:`_run_continuous` on the compiled path (:mod:`._ode`), for a behaviour with
    no breakpoints: the same segments (candidates, switch, guard, convergence and
    collision functions, each segment started as solve_ivp starts it), and the same
    events and records, replayed from what each call logged."""
    from .._kernels import PAIRS_MAX

    done = _continuous_start(behavior, x, edges, connected, rec, tol, 0.0)  # no breakpoints
    if done is not None:
        return done
    n = x.shape[0]
    s = behavior.s
    margin, hyst = _MARGIN * s, _HYST * s
    grid = _record_grid(t_final, record_dt, breaks)
    t = 0.0
    n_switch = 0
    colliding: set = set()
    keys = _sorted_keys(edges, n)
    here = n <= PAIRS_MAX  # new candidates in the kernel (all pairs), else by cells here
    r = s + margin
    ev = (s, hyst, 0.5 * margin, collision_distance, tol, r * r)
    cd = collision_distance > 0  # collision events at all
    while True:
        cand = proximity_edges(x, r)
        is_edge = _member(_keys(cand, n), keys)
        budget = 1 if stop_on_disconnect else min(_SWITCHES_PER_CALL, max_events + 1 - n_switch)
        sol = integrate(x, t, t_final, cand, is_edge, ev, grid[grid > t], rtol, atol, budget, here)
        rows, colls = sol.row_t.size, sol.coll_t.size
        if sol.status in (-2, -3):  # solve_ivp raises: nothing of the failing segment is kept
            entries = np.flatnonzero(sol.row_sw >= 0)
            rows = int(entries[-1]) + 1 if entries.size else 0
            colls = int(np.count_nonzero(sol.coll_sw < entries.size))
        c = 0  # the next collision to replay
        for tk, k, yk in zip(
            sol.row_t[:rows].tolist(), sol.row_sw[:rows].tolist(), sol.row_y[:rows], strict=True
        ):
            xk = yk.reshape(n, 2)
            if k < 0:  # a record time
                rec.record(tk, xk, edges, connected)
                continue
            while cd and c < colls and sol.coll_sw[c] <= k:  # before this switch event
                c = _replay_collision(rec, sol, c, n, colliding)
            a, b = sol.flip_off[k], sol.flip_off[k + 1]
            if b > a:
                flipped, born = sol.flip_key[a:b], sol.flip_born[a:b]
                new_keys = np.setxor1d(keys, flipped, assume_unique=True)
                new_edges = np.stack(np.divmod(new_keys, n), axis=1).astype(np.int64)
                n_switch += b - a
                was = connected
                changes = (flipped[born], flipped[~born])
                connected, _ = _topology_events(rec, tk, edges, new_edges, connected, n, changes)
                edges, keys = new_edges, new_keys
                rec.record(tk, xk, edges, connected)
                if stop_on_disconnect and was and not connected:
                    return Status.DISCONNECTED, f"the s-disk graph split at t={tk:g}", edges
            if collision_distance > 0:  # the pairs within it now: no new collision for them
                close = sol.close_key[sol.close_off[k] : sol.close_off[k + 1]].tolist()
                colliding = {divmod(key, n) for key in close}
            if n_switch > max_events:
                msg = f"more than {max_events} topology switches by t={tk:g}"
                return Status.MAX_EVENTS, msg, edges
        while cd and c < colls:
            c = _replay_collision(rec, sol, c, n, colliding)
        if progress is not None:
            progress(float(sol.row_t[rows - 1]) if rows else t)
        t_seg = float(sol.t_segment)  # where the last segment started: solve_ivp's t
        if sol.status == -2:
            from .._kernels import zero_edge

            err = zero_edge(edges, sol.bad)
            rec.event(t_seg, EventKind.FAILURE, err.i, err.j, str(err))
            return Status.FAILED, f"after t={t_seg:g}: {err}", edges
        if sol.status == -3:
            msg = f"non-finite velocity at t={sol.t_fail:g}"
            rec.event(t_seg, EventKind.FAILURE, message=msg)
            return Status.FAILED, msg, edges
        if sol.status == -1:
            rec.event(t_seg, EventKind.FAILURE, message=sol.message)
            return Status.FAILED, f"solver failed after t={t_seg:g}: {sol.message}", edges
        if sol.status == 0:
            return Status.FINAL_TIME, f"reached t_final={t_final:g}", edges
        t = float(sol.t)
        x = sol.y.reshape(n, 2).copy()
        if sol.status == 1:
            if not (rec.t and rec.t[-1] == t):
                rec.record(t, x, edges, connected)
            return Status.CONVERGED, f"equilibrium speed < tol={tol:g} at t={t:g}", edges
        if t >= t_final:
            return Status.FINAL_TIME, f"reached t_final={t_final:g}", edges


def _replay_collision(rec, sol, c: int, n: int, colliding: set) -> int:
    """Collision ``c`` of a compiled call: an event unless its pair is already within the
    distance; returns ``c + 1``."""
    pair = divmod(int(sol.coll_key[c]), n)
    if pair not in colliding:
        rec.event(float(sol.coll_t[c]), EventKind.COLLISION, *pair, f"distance {sol.coll_d[c]:.3g}")
        colliding.add(pair)
    return c + 1
