"""Leader-follower experiments built on the runner: aggregated starts and critical speeds."""

from __future__ import annotations

import math

from .._validate import check_positive, check_rng
from ..behaviors import Aggregation, LeaderFollower, Step
from ..errors import ParameterError
from .result import EventKind, Status
from .runner import simulate

__all__ = ["aggregated_start", "critical_speed", "keeps_connectivity"]


def aggregated_start(n: int, *, r: float, s: float, rng, tol: float = 1e-6, t_final: float = 300.0):
    """A swarm at rest: :func:`distswarm.random_connected`, then the aggregation protocol.

    The leader experiments of thesis §5.3 start from an aggregated swarm, so
    that what happens next is the leader's doing. Returns the final positions
    and the aggregation run's result (check its ``status`` and ``connected``).

    Parameters
    ----------
    n : int
        Number of agents, >= 2.
    r : float, keyword-only
        Desired distance, > 0.
    s : float, keyword-only
        Sensing radius, > r.
    rng : numpy.random.Generator, int or None, keyword-only
        For :func:`distswarm.random_connected` (an int seeds a fresh generator;
        None: not reproducible).
    tol : float, keyword-only
        Convergence tolerance of the aggregation run on ``max_i ‖u_i‖``; default 1e-6.
    t_final : float, keyword-only
        Final time of the aggregation run (also its recording interval); default 300.0.

    Returns
    -------
    x : ndarray, shape (n, 2)
        The final positions (a copy).
    result : SimulationResult
        The aggregation run, whatever its ``status``.
    """
    from ..initial import random_connected

    x0 = random_connected(n, r=r, s=s, rng=check_rng(rng))
    res = simulate(Aggregation(r=r, s=s), x0, t_final=t_final, tol=tol, record_dt=t_final)
    return res.final_positions.copy(), res


def keeps_connectivity(
    x0,
    *,
    r: float,
    s: float,
    leader: int,
    mode: str,
    speed: float,
    heading: float = 0.0,
    t_final: float = 200.0,
    tol: float = 1e-5,
) -> tuple[bool, object]:
    """Whether a step of ``speed`` along ``heading`` keeps the s-disk graph connected.

    Runs the continuous runner to ``t_final`` or until the swarm translates
    rigidly with its leader (equilibrium speed < ``tol``), stopping at the
    first connectivity loss. Returns ``(kept, result)``.

    Parameters
    ----------
    x0 : array_like, shape (n, 2)
        Initial positions.
    r : float, keyword-only
        Desired distance, > 0.
    s : float, keyword-only
        Sensing radius, > r.
    leader : int, keyword-only
        The leader's agent index, in ``[0, n)``.
    mode : {"mixed", "stubborn", "feedback"}, keyword-only
        Leader architecture (thesis eqs. 5.2, 5.6, 5.12).
    speed : float, keyword-only
        Step speed of the reference (length/time), > 0; the step starts at t = 0.
    heading : float, keyword-only
        Heading of the step (radians); default 0.0.
    t_final : float, keyword-only
        Horizon of the run (also its recording interval); default 200.0.
    tol : float, keyword-only
        Stop when ``max_i ‖u_i − u_ℓ‖`` falls below it; default 1e-5.

    Returns
    -------
    kept : bool
        False if the run stopped at a connectivity loss.
    result : SimulationResult
        The run (``stop_on_disconnect=True``).

    Raises
    ------
    ParameterError
        If the parameters are invalid, or the run's status is ``failed``.
    """
    b = LeaderFollower(r=r, s=s, leader=leader, mode=mode, reference=Step.polar(speed, heading))
    res = simulate(b, x0, t_final=t_final, tol=tol, record_dt=t_final, stop_on_disconnect=True)
    if res.status is Status.FAILED:
        raise ParameterError(f"the run at speed={speed:g} failed: {res.message}")
    return res.status is not Status.DISCONNECTED, res


def critical_speed(
    x0,
    *,
    r: float,
    s: float,
    leader: int,
    mode: str = "stubborn",
    heading: float = 0.0,
    t_final: float = 200.0,
    tol: float = 1e-5,
    rel_tol: float = 0.02,
    v_start: float | None = None,
    v_max: float | None = None,
) -> dict:
    """The largest step speed that keeps connectivity, by bracketing and bisection.

    From ``v_start`` (default ``0.05 r``) the speed is doubled until a run
    loses connectivity (or ``v_max``, default ``10 r``, is passed: then the
    result is ``inf``), or halved down to ``1e-3 r`` if the first run already
    loses it; then the bracket is bisected until ``(hi − lo)/hi < rel_tol``.

    Connectivity need not be monotone in the speed: the result is a bracket,
    a speed ``lo`` seen to keep it and a speed ``hi`` within ``rel_tol`` of it
    seen to lose it, not a proof that every slower step keeps it. "Keeps" means
    within the horizon ``t_final``: near the threshold the swarm takes long to
    either settle or split, and a longer horizon can only shrink the set of
    speeds that keep connectivity.

    Parameters
    ----------
    x0 : array_like, shape (n, 2)
        Initial positions of every trial.
    r : float, keyword-only
        Desired distance, > 0; also the unit of the speed defaults.
    s : float, keyword-only
        Sensing radius, > r.
    leader : int, keyword-only
        The leader's agent index, in ``[0, n)``.
    mode : {"mixed", "stubborn", "feedback"}, keyword-only
        Leader architecture (thesis eqs. 5.2, 5.6, 5.12); default ``"stubborn"``.
    heading : float, keyword-only
        Heading of the step (radians); default 0.0.
    t_final : float, keyword-only
        Horizon of each trial; default 200.0.
    tol : float, keyword-only
        Each trial stops when ``max_i ‖u_i − u_ℓ‖`` falls below it; default 1e-5.
    rel_tol : float, keyword-only
        Relative width the bracket is bisected to, in ``(0, 1)``; default 0.02.
    v_start : float, optional, keyword-only
        First speed tried, > 0; default ``0.05 r``.
    v_max : float, optional, keyword-only
        Stop doubling once a kept speed reaches it, > 0; default ``10 r``.

    Returns
    -------
    dict
        ``critical_speed`` (lo; 0 when even ``1e-3 r`` loses connectivity),
        ``upper`` (hi, the slowest speed seen to lose it; inf if none),
        ``runs``, ``steady`` (the run at lo ended translating rigidly, not at
        ``t_final``), ``time_to_disconnect`` and ``broken_at_leader`` for the
        run at hi (NaN / None if none).

    Raises
    ------
    ParameterError
        If ``r``, ``rel_tol``, ``v_start`` or ``v_max`` is invalid, or a trial fails
        (see :func:`keeps_connectivity`).
    """
    r = check_positive("r", r)
    rel_tol = check_positive("rel_tol", rel_tol)
    if not rel_tol < 1:
        raise ParameterError(f"rel_tol must be < 1, got rel_tol={rel_tol!r}")
    v = 0.05 * r if v_start is None else check_positive("v_start", v_start)
    v_max = 10.0 * r if v_max is None else check_positive("v_max", v_max)
    v_min = 1e-3 * r
    runs = 0

    def trial(speed):
        nonlocal runs
        runs += 1
        return keeps_connectivity(
            x0,
            r=r,
            s=s,
            leader=leader,
            mode=mode,
            speed=speed,
            heading=heading,
            t_final=t_final,
            tol=tol,
        )

    lo, hi, lo_res, hi_res = 0.0, math.inf, None, None
    kept, res = trial(v)
    if kept:
        lo, lo_res = v, res
        while hi == math.inf and lo < v_max:
            kept, res = trial(2 * lo)
            if kept:
                lo, lo_res = 2 * lo, res
            else:
                hi, hi_res = 2 * lo, res
    else:
        hi, hi_res = v, res
        while lo == 0.0 and hi > v_min:
            kept, res = trial(hi / 2)
            if kept:
                lo, lo_res = hi / 2, res
            else:
                hi, hi_res = hi / 2, res
    while lo > 0 and hi < math.inf and (hi - lo) / hi >= rel_tol:
        mid = 0.5 * (lo + hi)
        kept, res = trial(mid)
        if kept:
            lo, lo_res = mid, res
        else:
            hi, hi_res = mid, res
    t_lost, at_leader = math.nan, None
    if hi_res is not None:
        lost = hi_res.events_of(EventKind.CONNECTIVITY_LOST)
        if lost:
            t_lost = lost[0].time
            at_leader = any(
                leader in (e.i, e.j)
                for e in hi_res.events_of(EventKind.EDGE_LOST)
                if e.time == t_lost
            )
    return {
        "critical_speed": lo,
        "upper": hi,
        "runs": runs,
        "steady": lo_res is not None and lo_res.status is Status.CONVERGED,
        "time_to_disconnect": t_lost,
        "broken_at_leader": at_leader,
    }
