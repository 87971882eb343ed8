"""Figures of the swarm runs: aggregation (Ch. 4), leaders (Ch. 5), large swarms."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ._common import _time_axis, _value_axis


def plot_configuration(ax, x, edges, *, color="C0", label=None):
    """Agents as dots and the graph's edges as segments.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    x : array_like (n, 2)
        The agents' positions.
    edges : array_like (m, 2) of int
        The graph's edges as pairs of agent indices (drawn in grey).
    color : color, keyword-only
        The dots' matplotlib colour (default ``"C0"``).
    label : str, optional, keyword-only
        The dots' legend label (default None: none).
    """
    x = np.asarray(x)
    edges = np.asarray(edges).reshape(-1, 2)
    for i, j in edges:
        ax.plot(*x[[i, j]].T, color="0.6", lw=0.8, zorder=1)
    ax.scatter(x[:, 0], x[:, 1], s=28, color=color, zorder=3, label=label)
    ax.set_aspect("equal", adjustable="datalim")


def plot_trajectories(ax, result, *, title: str | None = None):
    """Trajectories from hollow initial points to the final graph.

    The initial centroid is marked with a red ``+``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    result : SimulationResult
        The run: its positions (T, n, 2), final graph and time series.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
    pos = result.positions
    for i in range(result.n):
        ax.plot(pos[:, i, 0], pos[:, i, 1], lw=0.9, color=f"C{i % 10}", alpha=0.8)
    ax.scatter(
        pos[0, :, 0],
        pos[0, :, 1],
        s=22,
        facecolors="none",
        edgecolors="0.3",
        zorder=3,
        label="initial",
    )
    plot_configuration(ax, pos[-1], result.final_edges, color="k", label="final")
    c = result.centroid[0]
    ax.plot(*c, marker="+", color="r", ms=10, mew=2, zorder=4, label="centroid")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="best", fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)


def _run_note(result) -> str:
    """Status and separation of a swarm run, for its figure."""
    return (
        f"{result.status.value} at t = {result.times[-1]:.4g}; min distance over the run "
        f"{float(np.min(result.min_distance)):.3g}, at the end {float(result.min_distance[-1]):.3g}"
    )


def plot_potentials(ax, result, *, title: str | None = None):
    """Both potentials over time, with the edge count on a second axis.

    Time runs on a symlog axis where the record spans decades (the dynamics is
    over early), and the potentials on a symlog axis where they span decades.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    result : SimulationResult
        The run: its ``potential`` (eq. 4.8), ``continuous_potential`` (drawn
        shifted to end on the same value) and ``edge_count`` over ``times``.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
    t = result.times
    ax.plot(t, result.potential, label="over current edges (eq. 4.8)", color="C0")
    # The all-pairs potential differs from the edge one by φ(s) per non-edge pair;
    # shifted to end on the same value so both fit one axis.
    shift = result.potential[-1] - result.continuous_potential[-1]
    ax.plot(
        t,
        result.continuous_potential + shift,
        label="all-pairs, continuous (shifted)",
        color="C1",
        ls="--",
    )
    ax.set_xlabel("time")
    ax.set_ylabel("total potential")
    _time_axis(ax, t)
    _value_axis(ax, np.concatenate([result.potential, result.continuous_potential + shift]))
    ax2 = ax.twinx()
    ax2.step(t, result.edge_count, where="post", color="0.5", lw=0.8, label="edges m")
    ax2.set_ylabel("edges m", color="0.4")
    ax2.yaxis.set_major_locator(MaxNLocator(integer=True))
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)


def plot_run(result, *, title: str = "") -> Figure:
    """Two panels: trajectories and potentials; the run's status and separation above.

    Parameters
    ----------
    result : SimulationResult
        The run: its positions (T, n, 2), final graph and time series.
    title : str, keyword-only
        Put above the note of the run's status and separation (default ``""``:
        the note alone).

    Returns
    -------
    matplotlib.figure.Figure
        The panels of :func:`plot_trajectories` and :func:`plot_potentials`; a
        ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    plot_trajectories(a, result, title="trajectories")
    plot_potentials(b, result, title="potentials")
    fig.suptitle(f"{title}\n{_run_note(result)}" if title else _run_note(result), fontsize=9)
    return fig


def plot_leader_trajectories(ax, result, behavior, *, title: str | None = None):
    """Followers' paths in grey, the leader's in red, the centroid's dashed; final graph.

    The leader's position at the first ``connectivity_lost`` event, if any, is
    marked with a cross.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    result : SimulationResult
        A leader-follower run.
    behavior : LeaderFollower
        The behaviour the run was made with: its ``leader`` index and, for the
        speeds, its reference and field, evaluated at every record.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
    pos = result.positions
    ell = behavior.leader
    for i in range(result.n):
        if i != ell:
            ax.plot(pos[:, i, 0], pos[:, i, 1], lw=0.7, color="0.6")
    ax.plot(pos[:, ell, 0], pos[:, ell, 1], lw=1.4, color="C3", label=f"leader {ell}")
    ax.plot(*result.centroid.T, lw=1.0, ls="--", color="k", label="centroid")
    plot_configuration(ax, pos[-1], result.final_edges, color="k")
    ax.scatter(*pos[-1, ell], s=60, color="C3", zorder=4)
    ax.scatter(pos[0, :, 0], pos[0, :, 1], s=16, facecolors="none", edgecolors="0.3", zorder=3)
    for ev in result.events_of("connectivity_lost")[:1]:
        k = int(np.searchsorted(result.times, ev.time))
        k = min(k, result.times.size - 1)
        ax.scatter(*pos[k, ell], marker="x", s=70, color="C1", zorder=5, label="first split")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="best", fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)


def plot_leader_speeds(ax, result, behavior, *, title: str | None = None, psi: bool = False):
    """‖ẋ_i‖ of every agent over time (thesis Fig. 5.2 c, d), with ‖u_ref‖ and ‖ẋ̂‖.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    result : SimulationResult
        A leader-follower run; its first ``connectivity_lost`` event, if any, is
        marked.
    behavior : LeaderFollower
        The behaviour the run was made with: its ``leader`` index and, for the
        speeds, its reference and field, evaluated at every record.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    psi : bool, keyword-only
        Also draw ψ (eq. 5.11) on a second axis (default False).
    """
    from ..sim.metrics import leader_series

    ser = leader_series(result, behavior)
    t = result.times
    speeds = np.linalg.norm(ser["velocities"], axis=2)
    for i in range(result.n):
        if i != behavior.leader:
            ax.plot(t, speeds[:, i], lw=0.6, color="0.6")
    ax.plot(t, speeds[:, behavior.leader], lw=1.2, color="C3", label="leader ‖ẋ_ℓ‖")
    ax.plot(t, np.linalg.norm(ser["centroid_velocity"], axis=1), color="k", label="centroid ‖ẋ̂‖")
    ax.plot(t, np.linalg.norm(ser["reference_velocity"], axis=1), "--", color="C0", label="‖u_ref‖")
    for ev in result.events_of("connectivity_lost")[:1]:
        ax.axvline(ev.time, color="C1", lw=0.8, ls=":", label=f"split at t={ev.time:.3g}")
    ax.set_xlabel("time")
    ax.set_ylabel("speed")
    if psi:
        ax2 = ax.twinx()
        ax2.plot(t, ser["psi"], color="C2", lw=0.8, label="ψ (eq. 5.11)")
        ax2.set_ylabel("ψ", color="C2")
        h2, l2 = ax2.get_legend_handles_labels()
    else:
        h2, l2 = [], []
    h1, l1 = ax.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="best", fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)


def plot_leader_run(result, behavior, *, title: str = "") -> Figure:
    """Two panels: trajectories and speeds of a leader-follower run; status above.

    Parameters
    ----------
    result : SimulationResult
        A leader-follower run.
    behavior : LeaderFollower
        The behaviour the run was made with: its ``leader`` index and, for the
        speeds, its reference and field, evaluated at every record.
    title : str, keyword-only
        Put above the note of the run's status and separation (default ``""``:
        the note alone).

    Returns
    -------
    matplotlib.figure.Figure
        The panels of :func:`plot_leader_trajectories` and
        :func:`plot_leader_speeds` (with ψ for a ``"feedback"`` leader); a
        ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    plot_leader_trajectories(a, result, behavior, title="trajectories")
    plot_leader_speeds(b, result, behavior, title="speeds", psi=behavior.mode == "feedback")
    fig.suptitle(f"{title}\n{_run_note(result)}" if title else _run_note(result), fontsize=9)
    return fig


def scenario_group_figure(group: str, runs) -> Figure:
    """The composite figure of a thesis figure group.

    ``runs`` holds ``(scenario, behavior, result)`` triples. Fig. 4.4: final
    configurations side by side; Fig. 4.7: trajectories over potentials;
    leader-follower groups (Fig. 5.2, 5.4, eq. 5.3): trajectories over speeds.

    Parameters
    ----------
    group : str
        The scenarios' group, e.g. ``"fig4.4"`` or ``"fig4.7"`` (a leader-follower
        group is told by its first scenario's ``behavior``).
    runs : list of tuple
        ``(Scenario, behavior, SimulationResult)`` triples, one a column, in order;
        the scenarios' fields go in the panel titles.

    Returns
    -------
    matplotlib.figure.Figure
        One column a run: two rows for the leader-follower groups and Fig. 4.7, one
        row of final configurations otherwise; a ``Figure`` not attached to pyplot.
    """
    k = len(runs)
    if runs and runs[0][0].behavior == "leader-follower":
        fig = Figure(figsize=(5.5 * k, 8.5), layout="constrained")
        axes = fig.subplots(2, k, squeeze=False)
        for col, (sc, b, res) in enumerate(runs):
            head = f"{sc.reference}: {sc.title}\n{sc.mode}, ‖u_ref‖ = {sc.speed:g}"
            plot_leader_trajectories(axes[0, col], res, b, title=head)
            plot_leader_speeds(
                axes[1, col],
                res,
                b,
                title=f"n = {sc.n}, s/r = {sc.s_over_r:g}",
                psi=sc.mode == "feedback",
            )
        return fig
    if group == "fig4.7":
        fig = Figure(figsize=(5.5 * k, 8.5), layout="constrained")
        axes = fig.subplots(2, k, squeeze=False)
        for col, (sc, _, res) in enumerate(runs):
            plot_trajectories(axes[0, col], res, title=f"{sc.reference}: {sc.title}")
            plot_potentials(axes[1, col], res, title=f"n = {sc.n}, s/r = {sc.s_over_r:g}")
        return fig
    fig = Figure(figsize=(3.6 * k, 3.8), layout="constrained")
    axes = fig.subplots(1, k, squeeze=False)[0]
    for ax, (sc, _, res) in zip(axes, runs, strict=True):
        plot_configuration(ax, res.final_positions, res.final_edges)
        ax.set_title(
            f"{sc.reference}\ns/r = {sc.s_over_r:g}, seed {sc.seed}, "
            f"m* = {res.final_edges.shape[0]}",
            fontsize=8,
        )
        ax.set_xticks([])
        ax.set_yticks([])
    return fig


def plot_large(res, *, title: str = "") -> Figure:
    """A large-swarm run: the last snapshot of positions; edges and speed over time.

    Parameters
    ----------
    res : LargeRunResult
        The run: its ``final_positions`` and the ``edge_count`` and ``max_speed``
        metrics over ``times``.
    title : str, keyword-only
        The figure's title (default ``""``: ``"large swarm"``).

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: the final positions, and the edge count with the max speed (log
        scale) against t; a ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(11, 4), layout="constrained")
    a, b = fig.subplots(1, 2)
    x = res.final_positions
    a.plot(x[:, 0], x[:, 1], ",", color="C0")
    a.set_aspect("equal", adjustable="datalim")
    a.set_title(f"final positions (n = {x.shape[0]})")
    b.plot(res.times, res.metrics["edge_count"], color="C0", label="edges")
    b.set_xlabel("t")
    b.set_ylabel("edges of the s-disk graph")
    b2 = b.twinx()
    b2.semilogy(res.times, np.maximum(res.metrics["max_speed"], 1e-300), color="C3")
    b2.set_ylabel("max speed (log)", color="C3")
    b.set_title("edges and max speed")
    fig.suptitle(title or "large swarm")
    return fig
