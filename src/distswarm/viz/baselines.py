"""Figures of the Ch. 2 baselines: Vicsek, flocking, guidance (consensus draws as a swarm run)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_flocking", "plot_guidance", "plot_track_guidance", "plot_vicsek"]


def _headings(ax, x, th, box: float) -> None:
    """Vicsek's particles as unit arrows (at most 3,000, drawn at random), in their box."""
    keep = np.random.default_rng(0).permutation(x.shape[0])[:3000]
    ax.quiver(
        x[keep, 0],
        x[keep, 1],
        np.cos(th[keep]),
        np.sin(th[keep]),
        angles="xy",
        scale=40,
        width=0.003,
    )
    ax.set_xlim(0, box)
    ax.set_ylim(0, box)
    ax.set_aspect("equal")


def _bin_image(ax, res, bins, vmax: float) -> None:
    """The histogram of ``bins`` (−1: removed) over a guidance run's grid, keep-out masked."""
    rows, cols = int(res.parameters["rows"]), int(res.parameters["cols"])
    b = bins[bins >= 0]
    h = np.bincount(b, minlength=rows * cols).reshape(rows, cols) / max(b.size, 1)
    mask = np.asarray(res.arrays["keep_out"]).astype(bool).reshape(rows, cols)
    ax.imshow(np.ma.masked_where(mask, h), origin="lower", vmin=0, vmax=vmax, cmap="viridis")


def plot_vicsek(res, *, title: str = "") -> Figure:
    """The last frame's headings (arrows) and v_a over time; with a recorded v_a(η) curve
    (the Fig. 2a scenario), the curve for each N.

    Parameters
    ----------
    res : BaselineRun
        The run.
    title : str, keyword-only
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels, the last frame's headings and v_a against the step, and a third
        with the v_a(η) curve when one was recorded; a ``Figure`` not attached to
        pyplot.
    """
    curve = res.parameters.get("curve")
    fig = Figure(figsize=(12 if curve else 9, 4.2), layout="constrained")
    axes = fig.subplots(1, 3 if curve else 2)
    x, th = res.positions[-1], res.heading[-1]
    a = axes[0]
    _headings(a, x, th, res.box)
    a.set_title(f"step {res.frame_times[-1]:.0f} (N = {x.shape[0]})", fontsize=9)
    b = axes[1]
    b.plot(res.times, res.series["order"], lw=1)
    b.set_xlabel("step")
    b.set_ylabel("v_a")
    b.set_ylim(0, 1.02)
    if curve:
        c = axes[2]
        for n, row in sorted(curve["N"].items(), key=lambda kv: int(kv[0])):
            c.plot(curve["eta"], row, "o-", ms=3, lw=1, label=f"N = {n}")
        c.set_xlabel("η")
        c.set_ylabel("v_a (second half)")
        c.set_ylim(0, 1.02)
        c.legend(fontsize=7)
        c.set_title("Vicsek et al. (1995) Fig. 2a", fontsize=9)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_flocking(res, *, title: str = "") -> Figure:
    """Paths and the last frame with its velocities; deviation energy, velocity mismatch
    and connectivity over time.

    Parameters
    ----------
    res : BaselineRun
        The run.
    title : str, keyword-only
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: the paths with the last frame's velocities (and the γ-agent's
        path when recorded), and the deviation energy, velocity mismatch and
        connectivity against t; a ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    a, b = fig.subplots(1, 2)
    q = res.positions
    for i in range(q.shape[1]):
        a.plot(q[:, i, 0], q[:, i, 1], lw=0.5, color="0.7")
    v = res.velocities[-1]
    a.quiver(q[-1, :, 0], q[-1, :, 1], v[:, 0], v[:, 1], color="C0", angles="xy", width=0.003)
    if "gamma_q" in res.arrays:
        g = res.arrays["gamma_q"]
        a.plot(g[:, 0], g[:, 1], "--", color="C3", lw=1, label="γ-agent")
        a.legend(fontsize=7)
    a.set_aspect("equal")
    a.set_title("paths and the last frame", fontsize=9)
    s, t = res.series, res.times
    b.semilogy(t, np.maximum(s["deviation_energy"], 1e-16), label="deviation energy / d²")
    b.semilogy(t, np.maximum(s["velocity_mismatch"], 1e-16), label="velocity mismatch")
    b.set_xlabel("t")
    c = b.twinx()
    c.plot(t, s["connectivity"], color="C2", lw=1, label="rank L / (n − 1)")
    c.set_ylim(0, 1.05)
    b.legend(loc="upper right", fontsize=7)
    c.legend(loc="center right", fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_guidance(res, *, title: str = "") -> Figure:
    """The target π, the swarm's last histogram, and the distance to π against the
    density of eq. (2.5) and the 1/√N floor (a Fig. 2.1 analogue).

    Parameters
    ----------
    res : BaselineRun
        The run.
    title : str, keyword-only
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels: the target π and the swarm's last histogram on the grid (the
        keep-out cells masked, one colour scale), and the swarm's total variation
        to π against the step, beside that of the density ``x(t) = Mᵗx₀`` and the
        1/√N floor; a ``Figure`` not attached to pyplot.
    """
    p = res.parameters
    rows, cols = int(p["rows"]), int(p["cols"])
    pi = np.asarray(res.arrays["pi"]).reshape(rows, cols)
    last = res.bins[-1]
    last = last[last >= 0]
    h = np.bincount(last, minlength=rows * cols).reshape(rows, cols) / max(last.size, 1)
    mask = np.asarray(res.arrays["keep_out"]).astype(bool).reshape(rows, cols)
    fig = Figure(figsize=(12, 4), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    vmax = float(max(pi.max(), h.max()))
    for ax, img, name in ((a, pi, "target π"), (b, h, f"swarm, step {res.frame_times[-1]:.0f}")):
        shown = np.ma.masked_where(mask, img)
        ax.imshow(shown, origin="lower", vmin=0, vmax=vmax, cmap="viridis")
        ax.set_title(name, fontsize=9)
    c.semilogy(res.times, res.series["distance"], label="swarm's histogram")
    c.semilogy(res.times, np.maximum(res.series["predicted"], 1e-16), "--", label="x(t) = Mᵗx₀")
    from ..sim.baselines import tv_floor

    floors = [tv_floor(res.arrays["pi"], int(nn)) for nn in res.series["agents"]]
    c.semilogy(res.times, floors, ":", color="0.4", label="1/√N floor")
    c.set_xlabel("step")
    c.set_ylabel("total variation to π")
    c.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_track_guidance(res, *, title: str = "") -> Figure:
    """Distance to π of the PMAP-driven and the true-cell-driven swarms over time, with the
    1/√N floor, and the PMAP accuracy.

    Parameters
    ----------
    res : BaselineRun
        A ``track-guidance`` run.
    title : str, keyword-only
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels against the step: the total variation to π of both swarms with
        the 1/√N floor, and the fraction of agents whose PMAP cell is their own
        with the chance level; a ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(10, 4), layout="constrained")
    a, b = fig.subplots(1, 2)
    s, t = res.series, res.times
    a.plot(t, s["distance"], label="acting on PMAP estimates")
    a.plot(t, s["distance_true_cell"], label="acting on the true cell")
    a.plot(t, s["floor"], ":", color="0.4", label="1/√N floor")
    a.set_xlabel("step")
    a.set_ylabel("total variation to π")
    a.legend(fontsize=7)
    b.plot(t, s["accuracy"], color="C2")
    b.axhline(1.0 / int(res.parameters["cells"]), ls=":", color="0.4", label="chance")
    b.set_xlabel("step")
    b.set_ylabel("fraction of agents whose PMAP cell is theirs")
    b.set_ylim(0, 1.02)
    b.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig
