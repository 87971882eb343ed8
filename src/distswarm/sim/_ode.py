"""The continuous runner's compiled path: many segments of fixed topology per call.

:func:`segments` gives, for a behaviour whose field is its potential's compiled field,
a function that runs :func:`distswarm._kernels._compiled._ode_run`: segments integrated
as ``scipy.integrate.solve_ivp(rhs, …, method="DOP853", t_eval=…, events=[switch,
converged, collide])`` integrates one in :func:`distswarm.sim.runner._run_continuous`
(the same method, step-size control, dense output and event tolerance), each located
switch handled in the kernel (the candidates within hysteresis of ``s`` flip, new
candidates are built, the next segment starts there as solve_ivp would start it), until
convergence, the end, a number of switches, or a failure. The runner then replays what
the call logged (records, switches, collisions) into its events and records.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

#: solve_ivp's message for a step below the spacing of floats (SciPy's OdeSolver)
TOO_SMALL_STEP = "Required step size is less than spacing between numbers."


def _tableau():
    from scipy.integrate._ivp import dop853_coefficients as c  # SciPy's DOP853 coefficients

    n = c.N_STAGES
    return (c.A, c.B, c.C, c.E3[: n + 1], c.E5[: n + 1], c.D)


_TABLEAU: tuple | None = None


def segments(behavior, solver: str):
    """The compiled integrator for ``behavior``, or None (the runner uses solve_ivp): only
    for ``solver="DOP853"`` and a behaviour whose runner-facing methods are
    :class:`~distswarm.Behavior`'s own (its field is the pair potential's, with no time
    dependence), where the potential's field compiles (:func:`~distswarm.potentials.
    segment_kernel`; otherwise with its warning)."""
    global _TABLEAU
    from ..behaviors.aggregation import Behavior
    from ..potentials import segment_kernel

    if solver != "DOP853" or not isinstance(behavior, Behavior):
        return None
    cls = type(behavior)
    for name in ("field", "edges", "equilibrium_speed", "breakpoints"):
        if getattr(cls, name) is not getattr(Behavior, name):
            return None
    found = segment_kernel(behavior.pair_potential)
    if found is None:
        return None
    kernel, p = found
    if _TABLEAU is None:
        _TABLEAU = _tableau()
    co = _TABLEAU

    def integrate(x, t0, t_end, cand, is_edge, ev, t_eval, rtol, atol, max_sw, here, stats=None):
        """Segments from ``x`` at ``t0`` over candidate pairs ``cand`` (sorted, ``i < j``,
        within ``s + margin``), of which ``is_edge`` are edges; ``ev`` = (s, hyst, guard,
        collision distance, tol, (s + margin)²) as the runner's event functions use them;
        at most ``max_sw`` switch events; new candidates built in the kernel when
        ``here``. ``stats``: an int64 array of 4 that the kernel's counts are added to
        (steps accepted and rejected, events located, event-function evaluations to
        locate them)."""
        y0 = np.ascontiguousarray(x, dtype=np.float64).ravel()
        out = kernel(
            y0,
            float(t0),
            float(t_end),
            float(rtol),
            float(atol),
            np.ascontiguousarray(cand[:, 0], dtype=np.int64),
            np.ascontiguousarray(cand[:, 1], dtype=np.int64),
            np.array(is_edge, dtype=np.bool_),  # the kernel flips its own copy
            p,
            tuple(float(v) for v in ev),
            np.ascontiguousarray(t_eval, dtype=np.float64),
            co,
            int(max_sw),
            bool(here),
            np.zeros(4, np.int64) if stats is None else stats,
        )
        names = (
            "status row_t row_sw row_y t y flip_key flip_born flip_off close_key close_off "
            "coll_t coll_key coll_d coll_sw ci cj is_edge t_segment bad t_fail"
        ).split()
        res = SimpleNamespace(**dict(zip(names, out, strict=True)))
        res.message = TOO_SMALL_STEP if res.status == -1 else ""
        return res

    return integrate
