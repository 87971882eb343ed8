"""Figures of the sweeps and studies."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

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
    ("steady_speed_ratio_feedback", "feedback: the swarm's steady speed / ‖u_ref‖", "median"),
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


#: panels of the Ch. 2 baselines' sweeps, by task
BASELINE_PANELS = {
    "vicsek": (
        ("order_mean_second_half", "Vicsek v_a, mean over the second half", "spread"),
        ("order_std_second_half", "its fluctuation (std)", "spread"),
    ),
    "consensus": (
        ("connected_kept", "fraction of runs that keep connectivity", "frac"),
        ("min_distance", "minimum distance over the run", "spread"),
        ("final_spread", "largest distance from the average at the end", "spread"),
        ("collisions", "collisions begun (below 0.05 r)", "spread"),
    ),
    "flocking": (
        ("deviation_energy", "deviation energy at the end (over d²)", "spread"),
        ("connectivity", "relative connectivity at the end", "spread"),
        ("min_distance_over_run", "closest pair over the run", "spread"),
        ("effort", "control effort ∫ Σ‖u‖² dt", "median"),
    ),
    "guidance": (
        ("distance_final", "total variation to π at the end", "spread"),
        ("floor", "the 1/√N floor", "spread"),
    ),
    "comparison": (
        ("collisions", "pairs ever closer than 0.05 r", "spread"),
        ("min_distance", "closest pair over the run", "spread"),
        ("connected_kept", "fraction of runs that keep connectivity", "frac"),
        ("cohesion", "cohesion radius at the end (over r)", "median"),
        ("deviation", "deviation energy at the end (over r²)", "spread"),
        ("effort", "control effort ∫ Σ‖u‖² dt (median, IQR)", "median"),
    ),
}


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

    Parameters
    ----------
    summary : pandas.DataFrame
        One row a grid point, with the swept parameters and the metric columns
        ``<stem>_frac``, ``<stem>_mean``/``_std`` or ``<stem>_median``/``_p25``/``_p75``.
    x : str, keyword-only
        The swept parameter on the horizontal axis.
    line : str, optional, keyword-only
        A swept parameter drawn as one line per value (default None: one line).
    panels : sequence of tuple, keyword-only
        ``(column stem, label, kind)`` of each panel, kind ``"frac"`` (a fraction),
        ``"spread"`` (mean with a ±1 std band) or ``"median"`` (median with its IQR
        band); default ``SWEEP_PANELS``.
    title : str, keyword-only
        The figure's title (default ``""``: none).

    Returns
    -------
    matplotlib.figure.Figure
        A grid of the panels found, two or three a row; a ``Figure`` not attached to pyplot.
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

    Parameters
    ----------
    summary : pandas.DataFrame
        The localization study's summary (:func:`distswarm.experiments.summarize`):
        the factors, ``measurements``, ``accuracy_mean``/``_std``,
        ``prior_accuracy_mean``, ``chance_mean``, ``bump_rate_mean`` and
        ``model_bump_rate_mean``; a ``filter_agents`` or ``filter_epsilon`` of 0
        (the filter believes the truth) is drawn at the true value.
    base : dict, keyword-only
        Factor name to its base value (``agents``, ``epsilon``, ...): a factor's
        panel keeps the rows where every other factor is at its base value.
    title : str, keyword-only
        The figure's title (default ``""``: none).

    Returns
    -------
    matplotlib.figure.Figure
        A 2 × 3 grid: one panel a factor present in ``summary``, then the
        mean-field test; a ``Figure`` not attached to pyplot.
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
