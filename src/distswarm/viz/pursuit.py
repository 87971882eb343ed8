"""Figures of the unicycle runs (Ch. 3): paths, the hijack, its snapshots (Figs. 3.7, 3.9), the
approach (Fig. 3.8), the guard set (Fig. 3.6), navigation, encounters."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def plot_unicycle_paths(
    ax, res, *, labels=None, R_pz: float | None = None, title: str | None = None
):
    """Paths of a unicycle run, start marked, protected zones drawn at the end.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in (equal aspect, with a legend).
    res : UnicycleResult
        The run: its ``poses`` (T, n, 3); each agent's last heading is drawn as a
        unit arrow.
    labels : list of str, optional, keyword-only
        The agents' legend labels, one an agent (default None: ``"agent i"``).
    R_pz : float, optional, keyword-only
        Radius of the protected zone drawn (dotted) about each agent's last
        position (default None: none drawn).
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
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
    """Fig. 3.7-3.10 style: paths; evader heading, its target β̂ and φ_T; separation.

    Parameters
    ----------
    res : UnicycleResult
        A hijack run (evader agent 0, pursuer agent 1); ``info`` holds ``target``
        and ``solve_time``, ``parameters`` ``R_pz``, ``phi_T``, ``phi_E`` and ``dt``.
    title : str, keyword-only
        Put above the note of how the run ended (default ``""``: the note alone).

    Returns
    -------
    matplotlib.figure.Figure
        Three panels: the paths; the evader's heading, the heading it steers to,
        φ_T and φ0 against t; the pair's distance against R_pz, with the MPC
        solve time (ms) against Δt; a ``Figure`` not attached to pyplot.
    """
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


def plot_snapshots(res, *, times=None, title: str = "") -> Figure:
    """Figs. 3.7 and 3.9: the pair at two times (default: the start and the end), with the
    evader's protected zone inflated by its margin, its heading and the heading it steers to.

    Parameters
    ----------
    res : UnicycleResult
        A hijack run (evader agent 0, pursuer agent 1).
    times : (float, float), optional
        The two times (keyword-only); the nearest records are drawn.
    title : str, optional
        Figure title (keyword-only).

    Returns
    -------
    matplotlib.figure.Figure
        Two panels (a) and (b), one a time, each with the paths so far, both
        headings, the circles R_pz and R_pz(1 + margin) about the pursuer, and
        the evader's steered-to heading; a ``Figure`` not attached to pyplot.
    """
    from matplotlib.patches import Circle

    p = res.parameters
    t = res.times
    times = (t[0], t[-1]) if times is None else times
    fig = Figure(figsize=(10, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    R = p["R_pz"] * (1.0 + p.get("margin", 0.0))
    for ax, when, tag in zip(axes, times, "ab", strict=True):
        k = int(np.argmin(np.abs(t - when)))
        P = res.poses[k]
        ax.plot(res.poses[: k + 1, 0, 0], res.poses[: k + 1, 0, 1], color="C0", lw=0.8)
        ax.plot(res.poses[: k + 1, 1, 0], res.poses[: k + 1, 1, 1], color="C1", lw=0.8)
        for i, (name, col) in enumerate((("evader", "C0"), ("pursuer", "C1"))):
            ax.quiver(
                *P[i, :2],
                np.cos(P[i, 2]),
                np.sin(P[i, 2]),
                color=col,
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.008,
                label=f"{name} heading",
            )
        ax.add_patch(Circle(P[1, :2], R, fill=False, ls="--", color="C1", label="R_pz(1 + margin)"))
        ax.add_patch(Circle(P[1, :2], p["R_pz"], fill=False, ls=":", color="C1", label="R_pz"))
        target = res.info["target"][k, 0] if "target" in res.info else np.nan
        if np.isfinite(target):
            ax.plot(
                *np.c_[P[0, :2], P[0, :2] + 2.0 * np.array([np.cos(target), np.sin(target)])],
                color="C2",
                lw=1.0,
                label="steered-to heading",
            )
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_title(f"({tag}) t = {t[k]:.1f}")
        ax.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    return fig


def plot_approach(res, *, title: str = "") -> Figure:
    """Fig. 3.8: the boundary β̂ of B_ep nearest φ0 approaching the evader's heading φ_E
    during the approaching manoeuvre, until the switching condition (the pair on C).

    Parameters
    ----------
    res : UnicycleResult
        A hijack run with an approach (``info`` holds ``beta_hat`` and ``mode``).
    title : str, optional
        Figure title (keyword-only).

    Returns
    -------
    matplotlib.figure.Figure
        One panel: β̂ and the evader's heading φ_E (rad) against t up to the switch
        (the whole run if there is none), the switch marked; a ``Figure`` not attached to pyplot.
    """
    t = res.times
    mode = res.info["mode"][:, 1]
    switched = np.any(mode == 1)
    k = int(np.argmax(mode == 1)) if switched else len(t) - 1
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    ax.plot(
        t[: k + 1],
        res.info["beta_hat"][: k + 1, 1],
        color="C0",
        label="β̂ (B_ep's boundary nearest φ0)",
    )
    ax.plot(t[: k + 1], res.poses[: k + 1, 0, 2], color="C3", label="evader heading φ_E")
    if switched:
        ax.axvline(t[k], color="C2", lw=0.8, label="switching condition (on C)")
    ax.set_xlabel("t")
    ax.set_ylabel("heading (rad)")
    ax.legend(fontsize=8)
    note = f"switch at t = {t[k]:.1f}" if switched else "no switch"
    fig.suptitle(f"{title}\n{note}" if title else note)
    return fig


def plot_guard_set(poses, *, title: str = "") -> Figure:
    """Fig. 3.6: poses ``(x', y', φ')`` of the guard set C in the evader's frame.

    Parameters
    ----------
    poses : array_like (k, 3)
        Poses of C (:func:`distswarm.scenarios.pursuit.guard_set_of`).
    title : str, optional
        Figure title (keyword-only).

    Returns
    -------
    matplotlib.figure.Figure
        One 3-D scatter of the poses coloured by φ', the evader at the origin;
        a ``Figure`` not attached to pyplot.
    """
    P = np.asarray(poses, dtype=np.float64)
    fig = Figure(figsize=(6.5, 5.5), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(P[:, 0], P[:, 1], P[:, 2], c=P[:, 2], cmap="twilight", s=4)
    ax.scatter([0], [0], [0], color="k", marker="^", s=30, label="evader (heading along x')")
    ax.set_xlabel("x'")
    ax.set_ylabel("y'")
    ax.set_zlabel("φ' (rad)")
    ax.legend(fontsize=8)
    fig.colorbar(sc, ax=ax, shrink=0.6, label="φ'")
    fig.suptitle(title or f"guard set C: {len(P)} poses")
    return fig


def plot_navigation(herded, alone=None, *, title: str = "") -> Figure:
    """Fig. 3.11 style: the evader herded into T against its path without the pursuer.

    Parameters
    ----------
    herded : NavigationRun
        The herded run: the evader's and the pursuer's paths, with the target set
        T (``target_center``, ``target_radius``) and the goal ``q_G`` in its
        ``parameters``.
    alone : NavigationRun, optional
        The evader's run without the pursuer, drawn dotted (default None:
        ``herded.baseline``, if it carries one).
    title : str, keyword-only
        The axes' title (default ``""``: ``"navigation-function evader (eq. 3.31)"``).

    Returns
    -------
    matplotlib.figure.Figure
        One panel: T, the paths and the goal, in the plane; a ``Figure`` not attached to pyplot.
    """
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
    """An avoidance encounter: the evader's and the intruders' paths, R_pz drawn at the end.

    Parameters
    ----------
    res : UnicycleResult
        An avoidance run: the evader agent 0, the intruders the others.
    title : str, keyword-only
        The axes' title (default ``""``: ``"encounter"``).

    Returns
    -------
    matplotlib.figure.Figure
        One panel of :func:`plot_unicycle_paths`; a ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(7, 4), layout="constrained")
    plot_unicycle_paths(
        fig.subplots(),
        res,
        labels=["evader"] + [f"intruder {i}" for i in range(1, res.n)],
        R_pz=res.parameters.get("R_pz"),
        title=title or "encounter",
    )
    return fig
