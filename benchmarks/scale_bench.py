"""Agent-steps per second of the aggregation step (thesis eq. 4.6 + Euler, eq. 1.2) against n.

One step = rebuild the s-disk neighbourhood from scratch, compute
``u_i = −Σ_j (d_ij − r)/d_ij (x_i − x_j)`` over it and take ``x += dt·u``.
Every implementation starts from the same uniform random swarm (``r = 1``,
``s = 1.2``, about 6 neighbours an agent) and is run in a fresh subprocess, so
its peak resident memory (RSS) is its own; compile / JIT time is measured apart
(the first step) and excluded from the rate. Each step is timed: the rate is n over the
median step time (the machine this was written on is a shared VM whose speed moves
by tens of per cent for seconds at a time); the mean is reported beside it.

Implementations:

* ``distswarm-fused``: :func:`distswarm.sim.large.simulate_large`'s step
  between records (:meth:`distswarm._kernels.CellSwarm.step`: the state re-sorted
  into cells, one vectorised Numba kernel with the Euler update);
* ``distswarm-control``: ``Aggregation.control(x)``, the call users make, on the
  caller's order (issue 15: the agents sorted into cells inside, the field by the
  same kernel, returned in the caller's order; validation included);
* ``distswarm-leader``: ``LeaderFollower.control(x)`` with a feedback leader (eq.
  5.12): the same field and the leader's row;
* ``distswarm-large``: a whole :func:`distswarm.sim.large.simulate_large` run of
  ``RUN_STEPS`` steps recording every 10 (start-up, records and all), the rate over the
  run;
* ``distswarm-simulate``: the same run by :func:`distswarm.simulate` (``method="discrete"``,
  ``events="counted"``: the engine with the edges born and lost counted per record;
  validation of the start, connectivity at the records and the final edge list included);
* ``distswarm-custom``: ``Behavior(potential).control(x)`` for a user-defined potential
  with a compiled gain (``k(d) = 1.5(d − r)/d + 0.05``): the edge list and the field
  over it with the user's gain;
* ``distswarm-edges``: the full-events path of :func:`distswarm.simulate` (compiled
  cell-list edge list, then the compiled field over it);
* ``scipy-ckdtree``: the reference path (``cKDTree.query_pairs`` + NumPy
  ``bincount``), i.e. ``DISTSWARM_BACKEND=reference``;
* ``numpy-allpairs``: naive all-pairs NumPy in row blocks (n <= 10⁴);
* ``jax-md``: JAX-MD's cell-list neighbour list (``partition.neighbor_list``,
  sparse format) and a ``jit``-compiled step, on the CPU, when a Python with
  ``jax_md`` is given by ``--peer-python`` (it must not be the project's
  environment; see benchmarks/README.md).

Usage::

    python benchmarks/scale_bench.py [--sizes 1000 10000 100000 1000000]
        [--peer-python /path/to/venv/bin/python] [--json results.json] [--plot scale.png]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

R, S, DEGREE, DT = 1.0, 1.2, 6.0, 0.05
METHODS = (
    "distswarm-fused",
    "distswarm-large",
    "distswarm-simulate",
    "distswarm-control",
    "distswarm-leader",
    "distswarm-custom",
    "distswarm-edges",
    "scipy-ckdtree",
    "numpy-allpairs",
    "jax-md",
)
ALLPAIRS_MAX = 10_000
#: methods timed as one whole run of RUN_STEPS steps (records every 10), not step by step
RUNS = ("distswarm-large", "distswarm-simulate")
RUN_STEPS = 100


def start(n: int, seed: int = 0):
    """The uniform random start (as :func:`distswarm.sim.large.uniform_start`), NumPy only."""
    import numpy as np

    side = math.sqrt(n * math.pi * S * S / DEGREE)
    return np.random.default_rng(seed).uniform(0.0, side, size=(n, 2))


# -- one implementation, in this process -------------------------------------------------------
def make_step(method: str, x):
    """Return ``step(x) -> x`` for one implementation (numpy arrays in and out)."""
    import numpy as np

    if method == "distswarm-fused":
        from distswarm import _kernels as kernels

        sw = kernels.CellSwarm(x, S, R)

        def step(_x):  # simulate_large's step between records: re-sort, one kernel
            sw.step(DT)
            return sw

        step.original_order = sw.positions
        return step
    if method in ("distswarm-control", "distswarm-leader", "distswarm-custom"):
        import distswarm as ds
        from distswarm.behaviors.leader import LeaderFollower, Step

        if method == "distswarm-control":  # the call users make, on the caller's order
            b = ds.Aggregation(r=R, s=S)
        elif method == "distswarm-custom":
            b = ds.Behavior(_spring()(R, S))
        else:  # a feedback leader (eq. 5.12): the field plus the leader's row
            b = LeaderFollower(r=R, s=S, leader=0, mode="feedback", reference=Step.polar(0.05))

        def step(x):
            return x + DT * b.control(x)

        return step
    if method in ("distswarm-edges", "scipy-ckdtree"):
        from distswarm import _kernels as kernels
        from distswarm.graphs.proximity import proximity_edges
        from distswarm.potentials import DistancePotential, swarm_control

        pot = DistancePotential(R, S)
        name = "numba" if method == "distswarm-edges" else "reference"

        def step(x):
            with kernels.use_backend(name):
                return x + DT * swarm_control(pot, x, proximity_edges(x, S))

        return step
    if method == "numpy-allpairs":

        def step(x):
            n = x.shape[0]
            u = np.zeros_like(x)
            for a in range(0, n, 1000):
                z = x[a : a + 1000, None, :] - x[None, :, :]  # (b, n, 2)
                d = np.sqrt((z * z).sum(-1))
                near = (d <= S) & (d > 0)
                g = np.where(near, (d - R) / np.where(near, d, 1.0), 0.0)
                u[a : a + 1000] = -(g[..., None] * z).sum(1)
            return x + DT * u

        return step
    raise ValueError(method)


def _spring():
    """A user's potential with a compiled gain (as in tests/test_continuous.py)."""
    import distswarm as ds

    class SpringPotential(ds.DistancePotential):
        @staticmethod
        def compiled_gain(d, p):
            return 1.5 * (d - p[0]) / d + 0.05

        def energy(self, d):
            return 0.75 * (d - self.r) ** 2 + 0.025 * d * d

        def derivative(self, d):
            return 1.5 * (d - self.r) + 0.05 * d

    return SpringPotential


def make_run(method: str, x, steps: int):
    """``run() -> final positions``: one whole run of ``steps`` steps, records every 10."""
    import warnings

    import distswarm as ds
    from distswarm.sim.large import simulate_large

    b = ds.Aggregation(r=R, s=S)

    def run():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # (the uniform start is not connected)
            if method == "distswarm-large":
                return simulate_large(b, x, dt=DT, steps=steps, record_every=10).final_positions
            res = ds.simulate(b, x, method="discrete", t_final=steps * DT, dt=DT, record_every=10,
                              max_events=10**12, events="counted")  # fmt: skip
            return res.final_positions

    return run


def make_jaxmd_step(x):
    import jax
    import jax.numpy as jnp
    from jax_md import partition, space

    jax.config.update("jax_enable_x64", True)
    side = float(x.max()) + 10 * S
    displacement, _ = space.free()
    nl = partition.neighbor_list(
        displacement,
        side,
        S,
        dr_threshold=0.0,
        capacity_multiplier=1.5,
        format=partition.Sparse,
    )
    shift = 5 * S  # the cell list needs positions inside [0, box): margin for the motion
    state = {"nbrs": nl.allocate(jnp.asarray(x + shift))}

    @jax.jit
    def advance(xs, nbrs):
        nbrs = nbrs.update(xs)
        i, j = nbrs.idx
        n = xs.shape[0]
        valid = i < n
        ii, jj = jnp.where(valid, i, 0), jnp.where(valid, j, 0)
        z = xs[ii] - xs[jj]
        d = jnp.sqrt(jnp.sum(z * z, axis=1))
        near = valid & (d <= S) & (d > 0)
        g = jnp.where(near, (d - R) / jnp.where(near, d, 1.0), 0.0)
        u = -jax.ops.segment_sum(g[:, None] * z, ii, num_segments=n)  # each pair appears twice
        return xs + DT * u, nbrs

    def step(xs):
        xs = jnp.asarray(xs + shift) if not state.get("started") else xs
        state["started"] = True
        new, nbrs = advance(xs, state["nbrs"])
        if nbrs.did_buffer_overflow:  # grow the neighbour buffer and redo the step
            state["nbrs"] = nl.allocate(xs)
            new, nbrs = advance(xs, state["nbrs"])
        new.block_until_ready()
        state["nbrs"] = nbrs
        return new

    return step


def peak_rss_mib() -> float:
    """This process's peak resident memory in MiB (VmHWM: since its exec, unlike
    ``ru_maxrss``, which on Linux keeps the forking parent's peak).

    As ``distswarm.cli.run._peak_rss_mib``: this script also runs in the peers'
    environment, which has no distswarm.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # bytes on macOS, else KiB
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024


def worker(method: str, n: int, min_seconds: float, max_steps: int) -> dict:
    """Time one implementation at one n (run in a fresh process)."""
    x = start(n)
    if method in RUNS:
        return _time_run(method, n, x)
    t0 = time.perf_counter()
    step = make_jaxmd_step(x) if method == "jax-md" else make_step(method, x)
    y = step(x)  # first step: compile / JIT / allocation
    first = time.perf_counter() - t0
    import numpy as np

    times, t1 = [], time.perf_counter()
    while len(times) < max_steps and (len(times) < 3 or time.perf_counter() - t1 < min_seconds):
        t = time.perf_counter()
        y = step(y)
        times.append(time.perf_counter() - t)
    steps, el = len(times), time.perf_counter() - t1
    median = float(np.median(times))

    if hasattr(step, "original_order"):  # the state is kept apart, in cell order
        y = step.original_order()
    ok = bool(np.all(np.isfinite(np.asarray(y))))
    return {
        "method": method,
        "n": n,
        "steps": steps,
        "seconds": el,
        "seconds_per_step": median,
        "mean_seconds_per_step": el / steps,
        "agent_steps_per_second": n / median,
        "mean_agent_steps_per_second": n * steps / el,
        "first_step_seconds": first,
        "peak_rss_mib": peak_rss_mib(),
        "finite": ok,
    }


def _time_run(method: str, n: int, x) -> dict:
    """A whole run of RUN_STEPS steps after a 2-step run that compiles."""
    import numpy as np

    t0 = time.perf_counter()
    make_run(method, x, 2)()
    first = time.perf_counter() - t0
    t1 = time.perf_counter()
    y = make_run(method, x, RUN_STEPS)()
    el = time.perf_counter() - t1
    return {
        "method": method,
        "n": n,
        "steps": RUN_STEPS,
        "seconds": el,
        "seconds_per_step": el / RUN_STEPS,
        "mean_seconds_per_step": el / RUN_STEPS,
        "agent_steps_per_second": n * RUN_STEPS / el,
        "mean_agent_steps_per_second": n * RUN_STEPS / el,
        "first_step_seconds": first,
        "peak_rss_mib": peak_rss_mib(),
        "finite": bool(np.all(np.isfinite(y))),
    }


def peer_positions(n: int, steps: int, path: str) -> None:
    """JAX-MD's positions after ``steps`` steps from ``start(n, seed=1)``, saved as .npy."""
    import numpy as np

    x = start(n, seed=1)
    step = make_jaxmd_step(x)
    y = x
    for _ in range(steps):
        y = step(y)
    np.save(path, np.asarray(y) - 5 * S)  # undo the shift into the cell box


def check_same(n: int = 5_000, steps: int = 5, peer_python: str | None = None) -> dict:
    """Max abs difference of each implementation's positions after a few steps vs the reference."""
    import numpy as np

    x = start(n, seed=1)
    ref = x
    step = make_step("scipy-ckdtree", x)
    for _ in range(steps):
        ref = step(ref)
    out = {}
    for m in ("distswarm-fused", "distswarm-control", "distswarm-edges", "numpy-allpairs"):
        st = make_step(m, x)
        y = x
        for _ in range(steps):
            y = st(y)
        if m == "distswarm-fused":  # its state is kept in cell order
            y = st.original_order()
        out[m] = float(np.abs(y - ref).max())
    for m in RUNS:
        out[m] = float(np.abs(make_run(m, x, steps)() - ref).max())
    if peer_python:
        import tempfile

        with tempfile.TemporaryDirectory() as d:
            f = str(Path(d) / "jaxmd.npy")
            cmd = [peer_python, __file__, "--peer-positions", str(n), str(steps), f]
            p = subprocess.run(cmd, capture_output=True, text=True)
            out["jax-md"] = (
                float(np.abs(np.load(f) - ref).max())
                if p.returncode == 0
                else p.stderr.strip().splitlines()[-1]
            )
    return out


def _run_sub(python: str, method: str, n: int, a) -> dict:
    cmd = [python, __file__, "--worker", method, str(n), str(a.min_seconds), str(a.max_steps)]
    env = (
        {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
        if python == sys.executable
        else None
    )
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=a.timeout)
    if p.returncode != 0:
        return {"method": method, "n": n, "error": (p.stderr or p.stdout).strip().splitlines()[-1]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def _versions(peer_python: str | None) -> dict:
    import numba
    import numpy
    import scipy

    import distswarm

    v = {
        "distswarm": distswarm.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor() or ''}",
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "date": time.strftime("%Y-%m-%d"),
    }
    try:
        with open("/proc/cpuinfo") as fh:
            v["cpu"] = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    if peer_python:
        code = (
            "import jax; from importlib.metadata import version; "
            "print(jax.__version__, version('jax-md'))"
        )
        p = subprocess.run([peer_python, "-c", code], capture_output=True, text=True)
        v["jax, jax_md"] = p.stdout.strip() or p.stderr.strip().splitlines()[-1]
    return v


def plot(rows: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for m in METHODS:
        pts = sorted(
            (r["n"], r["seconds_per_step"]) for r in rows if r["method"] == m and "seconds" in r
        )
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=m)
    ns = sorted({r["n"] for r in rows})
    ax.loglog(ns, [n / 7e7 for n in ns], "k:", label="compute floor (7e7 agent-steps/s)")
    ax.set_xlabel("agents n")
    ax.set_ylabel("seconds per step")
    ax.set_title("aggregation step (s-disk graph rebuilt every step)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000, 1_000_000])
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument("--peer-python", help="a Python with jax_md installed (separate venv)")
    ap.add_argument("--min-seconds", type=float, default=3.0, help="time each point at least this")
    ap.add_argument("--max-steps", type=int, default=200)
    ap.add_argument("--timeout", type=float, default=900.0, help="per point, seconds")
    ap.add_argument("--json", help="write the rows and versions here")
    ap.add_argument("--plot", help="write the log-log plot here (PNG)")
    ap.add_argument("--worker", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--peer-positions", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.peer_positions:
        peer_positions(int(a.peer_positions[0]), int(a.peer_positions[1]), a.peer_positions[2])
        return
    if a.worker:
        m, n, secs, steps = a.worker
        print(json.dumps(worker(m, int(n), float(secs), int(steps))))
        return
    versions = _versions(a.peer_python)
    print("  ".join(f"{k} {v}" for k, v in versions.items()))
    same = check_same(peer_python=a.peer_python)
    print("max |x - x_ref| after 5 steps, n = 5000:", same)
    rows = []
    print(
        "\n| n | method | agent-steps/s (median step) | (mean) | s/step (median) "
        "| first step (s) | peak RSS (MiB) | steps |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in a.sizes:
        for m in a.methods:
            if m == "numpy-allpairs" and n > ALLPAIRS_MAX:
                continue
            if m == "jax-md":
                if not a.peer_python:
                    continue
                row = _run_sub(a.peer_python, m, n, a)
            else:
                row = _run_sub(sys.executable, m, n, a)
            rows.append(row)
            if "error" in row:
                print(f"| {n} | {m} | error: {row['error']} | | | | | |")
            else:
                print(
                    f"| {n} | {m} | {row['agent_steps_per_second']:.3g} | "
                    f"{row['mean_agent_steps_per_second']:.3g} | "
                    f"{row['seconds_per_step']:.3g} | {row['first_step_seconds']:.2f} | "
                    f"{row['peak_rss_mib']:.0f} | {row['steps']} |",
                    flush=True,
                )
    if a.json:
        Path(a.json).write_text(
            json.dumps({"versions": versions, "same": same, "rows": rows}, indent=2)
        )
    if a.plot:
        plot(rows, a.plot)


if __name__ == "__main__":
    main()
