"""Figures. The only module of distswarm that imports matplotlib.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot
state, no GUI backend) and written atomically as PNG.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ._io import atomic_write

__all__ = [
    "localization_group_figure",
    "plot_beliefs",
    "plot_cells",
    "plot_configuration",
    "plot_encounter",
    "plot_hijack",
    "plot_large",
    "plot_leader_run",
    "plot_leader_speeds",
    "plot_leader_trajectories",
    "plot_localization",
    "plot_localization_study",
    "plot_navigation",
    "plot_potentials",
    "plot_recorded",
    "plot_run",
    "plot_sweep_summary",
    "plot_track",
    "plot_trajectories",
    "plot_unicycle_paths",
    "save_figure",
    "scenario_group_figure",
]


def save_figure(fig: Figure, path, *, dpi: int = 130):
    """Save ``fig`` as PNG, atomically."""
    return atomic_write(
        path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    )


def plot_configuration(ax, x, edges, *, color="C0", label=None):
    """Agents as dots and the graph's edges as segments."""
    x = np.asarray(x)
    edges = np.asarray(edges).reshape(-1, 2)
    for i, j in edges:
        ax.plot(*x[[i, j]].T, color="0.6", lw=0.8, zorder=1)
    ax.scatter(x[:, 0], x[:, 1], s=28, color=color, zorder=3, label=label)
    ax.set_aspect("equal", adjustable="datalim")


def plot_trajectories(ax, result, *, title: str | None = None):
    """Trajectories from hollow initial points to the final graph."""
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


def _panel(title: str, what: str) -> str:
    """A panel's title: ``"<title>: <what>"``, or ``what`` alone (never ``": what"``)."""
    return f"{title}: {what}" if title else what


def _time_axis(ax, t) -> None:
    """Symlog time where the record spans decades (most happens early), linear otherwise."""
    if t.size > 2 and t[1] > t[0] and (t[-1] - t[0]) / (t[1] - t[0]) > 100:
        lin = float(t[1] - t[0])
        ax.set_xscale("symlog", linthresh=lin, linscale=0.5)
        decades = 10.0 ** np.arange(np.ceil(np.log10(lin)), np.floor(np.log10(t[-1])) + 1)
        ax.set_xticks([0.0, *decades])  # no decade labelled inside the linear part


def _value_axis(ax, values) -> None:
    """Symlog values where the positive ones span more than two decades."""
    v = np.asarray(values, float)
    pos = v[np.isfinite(v) & (v > 0)]
    if pos.size and pos.max() > 100 * pos.min():
        ax.set_yscale("symlog", linthresh=max(float(pos.min()), 1e-12 * float(pos.max())))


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
    """Two panels: trajectories and potentials; the run's status and separation above."""
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    plot_trajectories(a, result, title="trajectories")
    plot_potentials(b, result, title="potentials")
    fig.suptitle(f"{title}\n{_run_note(result)}" if title else _run_note(result), fontsize=9)
    return fig


def plot_leader_trajectories(ax, result, behavior, *, title: str | None = None):
    """Followers' paths in grey, the leader's in red, the centroid's dashed; final graph."""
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
    """‖ẋ_i‖ of every agent over time (thesis Fig. 5.2 c, d), with ‖u_ref‖ and ‖ẋ̂‖."""
    from .sim.metrics import leader_series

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
    """Two panels: trajectories and speeds of a leader-follower run; status above."""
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


def plot_track(ax, widths, *, title: str | None = None):
    """The circular track of thesis Fig. 6.2: one annular sector per cell, sized by its width."""
    from matplotlib.patches import Wedge

    w = np.asarray(widths, dtype=float)
    edges = np.concatenate([[0.0], np.cumsum(w)]) / w.sum() * 360.0
    for j in range(w.size):
        ax.add_patch(
            Wedge(
                (0, 0),
                1.0,
                90 - edges[j + 1],
                90 - edges[j],
                width=0.3,
                facecolor=f"C{j % 10}",
                alpha=0.55,
                edgecolor="k",
            )
        )
        mid = np.deg2rad(90 - 0.5 * (edges[j] + edges[j + 1]))
        ax.text(
            0.85 * np.cos(mid), 0.85 * np.sin(mid), str(j), ha="center", va="center", fontsize=8
        )
        ax.text(
            1.18 * np.cos(mid),
            1.18 * np.sin(mid),
            f"{w[j]:g}",
            ha="center",
            va="center",
            fontsize=6,
            color="0.3",
        )
    ax.set_xlim(-1.35, 1.35)
    ax.set_ylim(-1.35, 1.35)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)


def plot_cells(ax, res, *, title: str | None = None):
    """True cell against the PMAP estimate over time (thesis Fig. 6.3), bumps as ticks."""
    k = np.arange(1, res.observations.size + 1)
    ax.step(k, res.cells[1:], where="post", color="k", lw=1.2, label="true cell")
    ax.plot(k, res.estimate, ".", color="C3", ms=3, label="PMAP estimate (eq. 6.9)")
    bumps = k[res.observations == 1]
    ax.plot(bumps, np.full(bumps.size, -0.7), "|", color="C0", ms=4, label="bump")
    ax.set_ylim(-1.2, res.M - 0.4)
    ax.set_xlabel("step k")
    ax.set_ylabel("cell")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="upper left", fontsize=7, ncol=3)
    if title:
        ax.set_title(title, fontsize=9)


def plot_beliefs(ax, res, *, title: str | None = None):
    """The filtered belief δ_k (eq. 6.8) as a heat map, the true cell on top."""
    T = res.observations.size
    im = ax.imshow(
        res.beliefs.T,
        aspect="auto",
        origin="lower",
        cmap="viridis",
        extent=(0.5, T + 0.5, -0.5, res.M - 0.5),
        vmin=0,
        vmax=1,
    )
    ax.step(np.arange(1, T + 1), res.cells[1:], where="mid", color="w", lw=0.8)
    ax.set_xlabel("step k")
    ax.set_ylabel("cell")
    ax.figure.colorbar(im, ax=ax, label="belief")
    if title:
        ax.set_title(title, fontsize=9)


def plot_localization(res, *, title: str = "") -> Figure:
    """Three panels: the track, true cell against the estimate, the belief."""
    fig = Figure(figsize=(15, 3.8), layout="constrained")
    a, b, c = fig.subplots(1, 3, width_ratios=[1, 2, 2])
    plot_track(a, res.parameters["widths"], title="track (cell: width)")
    plot_cells(b, res, title=_panel(title, "true cell and estimate"))
    plot_beliefs(c, res, title=_panel(title, "belief"))
    return fig


def localization_group_figure(runs) -> Figure:
    """Fig. 6.2-6.3: one row per run ``(scenario, result)``."""
    fig = Figure(figsize=(15, 3.8 * len(runs)), layout="constrained")
    axes = fig.subplots(len(runs), 3, squeeze=False, width_ratios=[1, 2, 2])
    for row, (sc, res) in zip(axes, runs, strict=True):
        plot_track(row[0], res.parameters["widths"], title=f"{sc.reference}\n{sc.title}")
        plot_cells(row[1], res, title=f"true cell and PMAP estimate, seed {sc.seed}")
        plot_beliefs(row[2], res, title="filtered belief δ_k")
    return fig


#: (column stem, label, kind) of the panels of a sweep summary figure; kind is
#: "frac" (a fraction) or "spread" (mean with a ±1 std band), "median" (median, IQR band)
SWEEP_PANELS = (
    ("connected_kept", "fraction of runs that keep connectivity", "frac"),
    ("final_potential", "equilibrium potential φ* (eq. 4.8)", "spread"),
    ("edges_minus_2n3", "edges at equilibrium − (2n − 3)", "spread"),
    ("min_distance", "minimum distance over the run", "spread"),
    ("time_to_converge", "time to converge (median, IQR)", "median"),
    ("rigid", "fraction infinitesimally rigid at equilibrium", "frac"),
)


#: panels of the leader studies' summary figures (same layout as SWEEP_PANELS)
CRITICAL_PANELS = (
    ("critical_speed", "stubborn leader's critical step speed (median, IQR)", "median"),
    ("feedback_kept_1x", "feedback keeps connectivity at 1× the failing speed", "frac"),
    ("feedback_kept_2x", "… at 2×", "frac"),
    ("feedback_kept_4x", "… at 4×", "frac"),
    ("broken_at_leader", "first broken edge touches the leader", "frac"),
    ("time_to_disconnect", "time to split just above it (median, IQR)", "median"),
)
STEP_PANELS = (
    ("kept_stubborn", "stubborn (eq. 5.6): fraction keeping connectivity", "frac"),
    ("kept_feedback", "feedback (eq. 5.12): fraction keeping connectivity", "frac"),
    ("kept_mixed", "mixed (eq. 5.2): fraction keeping connectivity", "frac"),
    ("followers_with_leader_stubborn", "stubborn: followers still with the leader", "spread"),
    ("feedback_speed_ratio", "feedback leader's final speed / ‖u_ref‖", "median"),
    ("velocity_error_feedback", "feedback: final ‖ẋ̂ − u_ref‖ (median, IQR)", "median"),
)
HIJACK_PANELS = (
    ("captured", "hijack held: heading within 0.05 of φ_T, last 5 s", "frac"),
    ("mean_heading_error_hold", "mean |φ_e − φ_T| over the last 5 s (median, IQR)", "median"),
    ("separation_kept", "evader kept separation", "frac"),
    ("min_distance", "closest approach to the pursuer", "spread"),
    ("failed_solves", "failed MPC solves per run", "spread"),
    ("forcing_fraction", "fraction of the run in forcing mode", "spread"),
)
COST_PANELS = (
    ("separation_kept", "separation kept against straight-line traffic", "frac"),
    ("min_distance", "closest approach to an intruder", "spread"),
    ("path_added", "path added by avoiding (median, IQR)", "median"),
    ("time_to_goal", "time to the goal 40 ahead (median, IQR)", "median"),
    ("time_avoiding", "time spent avoiding (median, IQR)", "median"),
    ("max_heading_excursion", "largest heading excursion (rad)", "spread"),
)
STUDY_PANELS = {
    "critical-speed": CRITICAL_PANELS,
    "leader-step": STEP_PANELS,
    "countermeasures": HIJACK_PANELS,
    "defence-cost": COST_PANELS,
}


def plot_sweep_summary(
    summary, *, x: str, line: str | None = None, panels=SWEEP_PANELS, title: str = ""
) -> Figure:
    """Mean and spread of sweep metrics against ``x``, one line per value of ``line``.

    ``summary`` is the output of :func:`distswarm.experiments.summarize`;
    panels whose columns are missing are skipped.
    """
    panels = [p for p in panels if f"{p[0]}_frac" in summary or f"{p[0]}_mean" in summary]
    cols = 3 if len(panels) > 4 else 2
    rows = int(np.ceil(len(panels) / cols))
    fig = Figure(figsize=(5.0 * cols, 3.6 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    groups = [(None, summary)] if line is None else list(summary.groupby(line, sort=True))
    for ax, (stem, label, kind) in zip(axes, panels, strict=False):
        for k, (val, df) in enumerate(groups):
            df = df.sort_values(x)
            xs = df[x].to_numpy(dtype=float)
            lab = None if val is None else f"{line} = {val}"
            c = f"C{k % 10}"
            if kind == "frac":
                ax.plot(xs, df[f"{stem}_frac"].to_numpy(dtype=float), "o-", color=c, label=lab)
                ax.set_ylim(-0.03, 1.03)
            elif kind == "spread":
                m = df[f"{stem}_mean"].to_numpy(dtype=float)
                sd = df[f"{stem}_std"].to_numpy(dtype=float)
                ax.plot(xs, m, "o-", color=c, label=lab)
                ax.fill_between(xs, m - sd, m + sd, color=c, alpha=0.15)
            else:
                ax.plot(xs, df[f"{stem}_median"].to_numpy(dtype=float), "o-", color=c, label=lab)
                ax.fill_between(
                    xs,
                    df[f"{stem}_p25"].to_numpy(dtype=float),
                    df[f"{stem}_p75"].to_numpy(dtype=float),
                    color=c,
                    alpha=0.15,
                )
        ax.set_xlabel(x)
        ax.set_title(label, fontsize=9)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    if line is not None:
        axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


_LOC_LABELS = {
    "agents": "number of agents N",
    "robot_radius": "footprint radius r (A = π(2r)²)",
    "epsilon": "ε (P(i, i) = ε / w_i)",
    "filter_agents": "N the filter believes (true N = 45)",
    "filter_epsilon": "ε the filter believes (true ε = 0.07)",
}


def plot_localization_study(summary, *, base: dict, title: str = "") -> Figure:
    """Accuracy against each factor varied alone around ``base``, per measurement kind.

    Solid: PMAP accuracy (mean ± std); dashed: the prior alone; dotted: chance.
    The last panel tests the mean field: the microscopic bump rate against the
    rate the model predicts, at every point of the study.
    """
    from matplotlib.ticker import NullLocator, ScalarFormatter

    factors = [f for f in _LOC_LABELS if f in summary]
    fig = Figure(figsize=(14, 8), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    for ax, f in zip(axes, factors, strict=False):
        others = [k for k in base if k != f and k in summary]
        sel = summary
        for k in others:
            sel = sel[sel[k] == base[k]]
        if f.startswith("filter_"):  # the truth (0) sits at the true value
            truth = base["agents"] if f == "filter_agents" else base["epsilon"]
            sel = sel.assign(**{f: sel[f].where(sel[f] != 0, truth)})
        for k, (meas, df) in enumerate(sel.groupby("measurements", sort=True)):
            df = df.sort_values(f)
            xs = df[f].to_numpy(dtype=float)
            m = df["accuracy_mean"].to_numpy(dtype=float)
            sd = df["accuracy_std"].to_numpy(dtype=float)
            c = f"C{k}"
            ax.plot(xs, m, "o-", color=c, label=f"PMAP, {meas}")
            ax.fill_between(xs, m - sd, m + sd, color=c, alpha=0.15)
            prior = df["prior_accuracy_mean"].to_numpy(dtype=float)
            ax.plot(xs, prior, "--", color=c, label=f"prior alone, {meas}")
        ax.axhline(float(summary["chance_mean"].iloc[0]), color="0.5", ls=":", label="chance")
        if f in ("agents", "robot_radius", "filter_agents"):
            ax.set_xscale("log")
            ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xticks(np.unique(sel[f].to_numpy(dtype=float)))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.set_xlabel(_LOC_LABELS[f])
        ax.set_ylabel("fraction of steps in the right cell")
        ax.set_ylim(0, 1)
    axes[0].legend(fontsize=7)
    ax = axes[len(factors)] if len(factors) < axes.size else None
    if ax is not None:
        micro = summary[summary["measurements"] == "microscopic"]
        for k in ("filter_agents", "filter_epsilon"):  # a filter that believes the truth
            if k in micro:
                micro = micro[micro[k] == 0]
        ax.plot([0, 1], [0, 1], color="0.5", lw=0.8, label="mean field exact")
        ax.scatter(micro["model_bump_rate_mean"], micro["bump_rate_mean"], s=18, color="C0")
        ax.set_xlabel("bump rate the mean-field model predicts (eq. 6.2)")
        ax.set_ylabel("bump rate of the simulated robots")
        ax.set_title("mean-field test (microscopic points)", fontsize=9)
        ax.legend(fontsize=7)
        for extra in axes[len(factors) + 1 :]:
            extra.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


# -- Ch. 3: avoidance and pursuit ---------------------------------------------------------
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


def plot_large(res, *, title: str = "") -> Figure:
    """A large-swarm run: the last snapshot of positions; edges and speed over time."""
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


def plot_recorded(res, *, behavior=None, title: str | None = None) -> Figure:
    """The figure ``distswarm run`` draws for a run, from the run (or its file) alone.

    ``behavior``: a leader-follower run's behaviour where the caller has it
    (default: rebuilt from the run's record); ``title`` defaults to
    :func:`distswarm.scenarios.recorded.run_title`.
    """
    from .scenarios.recorded import run_title

    title = run_title(res) if title is None else title
    system = res.system
    if system == "leader-follower":
        return plot_leader_run(res, behavior or res.behavior(), title=title)
    if system in ("aggregation", "swarm"):
        return plot_run(res, title=title)
    if system == "localization":
        return plot_localization(res, title=title)
    if system == "pursuit":
        return plot_hijack(res, title=title)
    if system == "avoidance":
        return plot_encounter(res, title=title)
    if system == "navigation":
        return plot_navigation(res, title=title)
    if system == "large":
        return plot_large(res, title=title)
    from .errors import ParameterError

    raise ParameterError(f"no figure for a run of system {system!r}")
