"""The aggregation step on a GPU: the CPU cell-list kernel ported to Numba CUDA (plan, issue 7).

Same step as ``scale_bench.py`` (s-disk neighbourhood rebuilt from scratch,
the field of thesis eq. 4.6, Euler eq. 1.2), same start, float64. On the device:

1. cell keys, one thread an agent (Numba CUDA);
2. agents sorted by key (CuPy ``argsort``, a radix sort) and the bucket starts
   by ``searchsorted``; the state gathered into cell order;
3. one fused kernel, one thread an agent, over its 3 × 3 cells (Numba CUDA);
4. ``x += dt·u`` in place.

Nothing crosses the bus inside the timed loop. The result is checked against
the CPU reference (``distswarm``'s k-d tree path when importable, otherwise a
NumPy all-pairs loop) at a small n before timing.

On a machine with no GPU it runs in Numba's CUDA simulator
(``NUMBA_ENABLE_CUDASIM=1``, NumPy in place of CuPy) at small n: that checks
the kernels' logic, not their speed.

    python benchmarks/gpu_bench.py [--sizes 1000 10000 100000 1000000 10000000]
    NUMBA_ENABLE_CUDASIM=1 python benchmarks/gpu_bench.py --sizes 300 --check-only
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np
from numba import cuda

R, S, DEGREE, DT = 1.0, 1.2, 6.0, 0.05
SIM = os.environ.get("NUMBA_ENABLE_CUDASIM") == "1"

if SIM:
    xp = np
else:
    import cupy as xp


def start(n: int, seed: int = 0) -> np.ndarray:
    side = math.sqrt(n * math.pi * S * S / DEGREE)
    return np.random.default_rng(seed).uniform(0.0, side, size=(n, 2))


@cuda.jit
def _keys(x, lox, loy, inv, ny, keys):
    i = cuda.grid(1)
    if i < x.shape[0]:
        cx = int((x[i, 0] - lox) * inv)
        cy = int((x[i, 1] - loy) * inv)
        keys[i] = cx * ny + cy


@cuda.jit
def _fused(x, start, lox, loy, inv, nx, ny, s2, r, dt, out):
    """out_i = x_i + dt·u_i with u of eq. 4.6 (x in cell order, start: bucket offsets)."""
    i = cuda.grid(1)
    if i >= x.shape[0]:
        return
    xi, yi = x[i, 0], x[i, 1]
    cx = int((xi - lox) * inv)
    cy = int((yi - loy) * inv)
    ux = 0.0
    uy = 0.0
    for ax in range(max(cx - 1, 0), min(cx + 2, nx)):
        for ay in range(max(cy - 1, 0), min(cy + 2, ny)):
            b = ax * ny + ay
            for j in range(start[b], start[b + 1]):
                if j != i:
                    dx = xi - x[j, 0]
                    dy = yi - x[j, 1]
                    d2 = dx * dx + dy * dy
                    if d2 <= s2 and d2 > 0.0:
                        d = math.sqrt(d2)
                        g = (d - r) / d
                        ux -= g * dx
                        uy -= g * dy
    out[i, 0] = xi + dt * ux
    out[i, 1] = yi + dt * uy


class GPUSwarm:
    """The swarm's state on the device and one step of the protocol."""

    def __init__(self, x: np.ndarray, threads: int = 256):
        self.x = xp.asarray(x)
        self.ids = xp.arange(x.shape[0])
        self.out = xp.empty_like(self.x)
        self.keys = xp.empty(x.shape[0], dtype=np.int64)
        self.threads = threads
        self.blocks = (x.shape[0] + threads - 1) // threads

    def step(self) -> None:
        x = self.x
        lo = x.min(axis=0)
        hi = x.max(axis=0)
        lox, loy = float(lo[0]), float(lo[1])  # two scalars to the host: the grid's box
        cell = S * (1 + 1e-7)
        nx = int((float(hi[0]) - lox) // cell) + 1
        ny = int((float(hi[1]) - loy) // cell) + 1
        _keys[self.blocks, self.threads](x, lox, loy, 1.0 / cell, ny, self.keys)
        order = xp.argsort(self.keys)
        keys = self.keys[order]
        x = x[order]
        self.ids = self.ids[order]
        start = xp.searchsorted(keys, xp.arange(nx * ny + 1)).astype(np.int64)
        _fused[self.blocks, self.threads](
            x, start, lox, loy, 1.0 / cell, nx, ny, S * S, R, DT, self.out
        )
        self.x, self.out = self.out, x

    def positions(self) -> np.ndarray:
        """Positions in the original agent order, on the host."""
        x = self.x.get() if hasattr(self.x, "get") else np.asarray(self.x)
        ids = self.ids.get() if hasattr(self.ids, "get") else np.asarray(self.ids)
        out = np.empty_like(x)
        out[ids] = x
        return out


def reference(x: np.ndarray, steps: int) -> np.ndarray:
    try:
        from distswarm import _kernels as kernels
        from distswarm.graphs.proximity import proximity_edges
        from distswarm.potentials import DistancePotential, swarm_control

        pot = DistancePotential(R, S)
        with kernels.use_backend("reference"):
            for _ in range(steps):
                x = x + DT * swarm_control(pot, x, proximity_edges(x, S))
        return x
    except ImportError:  # the GPU image has no distswarm installed: all pairs in NumPy
        for _ in range(steps):
            z = x[:, None, :] - x[None, :, :]
            d = np.sqrt((z * z).sum(-1))
            near = (d <= S) & (d > 0)
            g = np.where(near, (d - R) / np.where(near, d, 1.0), 0.0)
            x = x - DT * (g[..., None] * z).sum(1)
        return x


def check(n: int, steps: int = 5) -> float:
    x = start(n, seed=1)
    sw = GPUSwarm(x)
    for _ in range(steps):
        sw.step()
    return float(np.abs(sw.positions() - reference(x, steps)).max())


def bench(n: int, min_seconds: float, max_steps: int) -> dict:
    x = start(n)
    t0 = time.perf_counter()
    sw = GPUSwarm(x)
    sw.step()  # compile
    cuda.synchronize()
    first = time.perf_counter() - t0
    steps, t1 = 0, time.perf_counter()
    while steps < max_steps and (steps < 5 or time.perf_counter() - t1 < min_seconds):
        sw.step()
        steps += 1
    cuda.synchronize()
    el = time.perf_counter() - t1
    ok = bool(np.isfinite(sw.positions()).all())
    row = {
        "n": n,
        "steps": steps,
        "seconds_per_step": el / steps,
        "agent_steps_per_second": n * steps / el,
        "first_step_seconds": first,
        "finite": ok,
    }
    if not SIM:
        free, total = cuda.current_context().get_memory_info()
        row["device_memory_used_mib"] = (total - free) / 2**20
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10**3, 10**4, 10**5, 10**6, 10**7])
    ap.add_argument("--check-n", type=int, default=3000)
    ap.add_argument("--check-only", action="store_true")
    ap.add_argument("--min-seconds", type=float, default=2.0)
    ap.add_argument("--max-steps", type=int, default=2000)
    ap.add_argument("--json", help="write the rows here")
    a = ap.parse_args()
    dev = "CUDA simulator" if SIM else cuda.get_current_device().name
    dev = dev.decode() if isinstance(dev, bytes) else dev
    n_check = min(a.check_n, 300) if SIM else a.check_n
    err = check(n_check)
    print(f"device: {dev}; max |x - x_ref| after 5 steps at n = {n_check}: {err:.3g}")
    if err > 1e-9:
        raise SystemExit(f"the GPU step disagrees with the reference by {err:.3g}")
    if a.check_only:
        return
    rows = []
    print("| n | agent-steps/s | s/step | first step (s) | device memory (MiB) | steps |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n in a.sizes:
        row = bench(n, a.min_seconds, a.max_steps)
        rows.append(row)
        mem = row.get("device_memory_used_mib", float("nan"))
        print(
            f"| {n} | {row['agent_steps_per_second']:.3g} | {row['seconds_per_step']:.3g} | "
            f"{row['first_step_seconds']:.2f} | {mem:.0f} | {row['steps']} |",
            flush=True,
        )
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"device": dev, "check_error": err, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
