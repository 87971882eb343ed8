"""Figures of the unicycle runs (Ch. 3): paths, the hijack, navigation, encounters."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def plot_unicycle_paths(
    ax, res, *, labels=None, R_pz: float | None = None, title: str | None = None
):
    """Paths of a unicycle run, start marked, protected zones drawn at the end."""
    from matplotlib.patches import Circle

    P = res.poses
    for i in range(res.n):
        lab = labels[i] if labels else f"agent {i}"
        ax.plot(P[:, i, 0], P[:, i, 1], color=f"C{i}", lw=1.4, label=lab)
        ax.plot(P[0, i, 0], P[0, i, 1], "o", color=f"C{i}", ms=4)
        ax.quiver(
            P[-1, i, 0],
            P[-1, i, 1],
            np.cos(P[-1, i, 2]),
            np.sin(P[-1, i, 2]),
            color=f"C{i}",
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.006,
        )
        if R_pz:
            ax.add_patch(Circle(P[-1, i, :2], R_pz, fill=False, ls=":", color=f"C{i}"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)


def plot_hijack(res, *, title: str = "") -> Figure:
    """Fig. 3.7-3.10 style: paths; evader heading, its target β̂ and φ_T; separation."""
    p = res.parameters
    fig = Figure(figsize=(12, 4.2), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    plot_unicycle_paths(a, res, labels=["evader", "pursuer"], R_pz=p.get("R_pz"), title="paths")
    t = res.times
    b.plot(t, res.poses[:, 0, 2], color="C3", label="evader heading φ_e")
    b.plot(t, res.info["target"][:, 0], color="C0", lw=0.9, label="steered-to heading (φ0 or β̂)")
    b.axhline(p["phi_T"], color="k", ls="--", lw=0.8, label="φ_T")
    b.axhline(p["phi_E"], color="0.5", ls=":", lw=0.8, label="φ0")
    if p.get("approach") and "mode" in res.info and np.any(res.info["mode"][:, 1] == 1):
        ts = t[int(np.argmax(res.info["mode"][:, 1] == 1))]  # an approach that switched
        b.axvline(ts, color="C2", lw=0.8, label="approach → force")
    b.set_xlabel("t")
    b.set_ylabel("heading (rad)")
    b.legend(fontsize=8)
    b.set_title("headings")
    d = np.hypot(*(res.poses[:, 1, :2] - res.poses[:, 0, :2]).T)
    c.plot(t, d, color="C1", label="distance")
    c.axhline(p["R_pz"], color="k", ls="--", lw=0.8, label="R_pz")
    c.set_xlabel("t")
    c.set_ylabel("distance")
    c2 = c.twinx()
    c2.plot(t, 1e3 * res.info["solve_time"][:, 1], color="0.6", lw=0.7)
    c2.axhline(1e3 * p["dt"], color="0.6", ls=":", lw=0.8)
    c2.set_ylabel("MPC solve time (ms), Δt dotted")
    c.legend(fontsize=8)
    c.set_title("separation and solve time")
    note = (
        f"{res.status.value} at t = {t[-1]:.4g}; min distance over the run "
        f"{float(np.min(res.min_distance)):.3g} (R_pz = {p['R_pz']:g})"
    )
    fig.suptitle(f"{title}\n{note}" if title else note)
    return fig


def plot_navigation(herded, alone=None, *, title: str = "") -> Figure:
    """Fig. 3.11 style: the evader herded into T against its path without the pursuer."""
    from matplotlib.patches import Circle

    p = herded.parameters
    fig = Figure(figsize=(6.5, 4.5), layout="constrained")
    ax = fig.subplots()
    ax.add_patch(
        Circle(p["target_center"], p["target_radius"], color="C2", alpha=0.25, label="target set T")
    )
    ax.plot(*herded.evader.T, color="C0", label="evader, herded")
    ax.plot(*herded.pursuer.T, color="C3", lw=0.9, label="pursuer (piecewise linear)")
    alone = herded.baseline if alone is None else alone
    if alone is not None:
        ax.plot(*alone.evader.T, color="C0", ls=":", label="evader, no pursuer")
    ax.plot(*p["q_G"], "k*", ms=10, label="goal q_G")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    ax.set_title(title or "navigation-function evader (eq. 3.31)")
    return fig


def plot_encounter(res, *, title: str = "") -> Figure:
    """An avoidance encounter: the evader's and the intruders' paths, R_pz drawn at the end."""
    fig = Figure(figsize=(7, 4), layout="constrained")
    plot_unicycle_paths(
        fig.subplots(),
        res,
        labels=["evader"] + [f"intruder {i}" for i in range(1, res.n)],
        R_pz=res.parameters.get("R_pz"),
        title=title or "encounter",
    )
    return fig
