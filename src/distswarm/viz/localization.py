"""Figures of the localization runs (Ch. 6): the track, cells, beliefs."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ._common import _panel


def plot_track(ax, widths, *, title: str | None = None):
    """The circular track of thesis Fig. 6.2: one annular sector per cell, sized by its width.

    Cell 0 starts at the top and the cells follow clockwise, each labelled with its
    index inside and its width outside.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    widths : array_like (M,)
        The cells' widths; each sector's angle is its width's share of the sum.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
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
    """True cell against the PMAP estimate over time (thesis Fig. 6.3), bumps as ticks.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    res : LocalizationResult
        The run: its true cells, bumps and filtered beliefs over T steps, M cells.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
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
    """The filtered belief δ_k (eq. 6.8) as a heat map, the true cell on top.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in; a colour bar (belief, 0 to 1) is added beside it.
    res : LocalizationResult
        The run: its true cells, bumps and filtered beliefs over T steps, M cells.
    title : str, optional, keyword-only
        The axes' title (default None: no title).
    """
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
    """Three panels: the track, true cell against the estimate, the belief.

    Parameters
    ----------
    res : LocalizationResult
        The run; ``parameters["widths"]`` gives the track.
    title : str, keyword-only
        Put before the second and third panels' titles (default ``""``: none).

    Returns
    -------
    matplotlib.figure.Figure
        One row of the three panels (:func:`plot_track`, :func:`plot_cells`,
        :func:`plot_beliefs`); a ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(15, 3.8), layout="constrained")
    a, b, c = fig.subplots(1, 3, width_ratios=[1, 2, 2])
    plot_track(a, res.parameters["widths"], title="track (cell: width)")
    plot_cells(b, res, title=_panel(title, "true cell and estimate"))
    plot_beliefs(c, res, title=_panel(title, "belief"))
    return fig


def localization_group_figure(runs) -> Figure:
    """Fig. 6.2-6.3: one row per run ``(scenario, result)``.

    Parameters
    ----------
    runs : list of tuple
        ``(Scenario, LocalizationResult)`` pairs, one a row, in order; the
        scenario's ``reference``, ``title`` and ``seed`` go in the titles.

    Returns
    -------
    matplotlib.figure.Figure
        ``len(runs)`` rows of the three panels of :func:`plot_localization`; a
        ``Figure`` not attached to pyplot.
    """
    fig = Figure(figsize=(15, 3.8 * len(runs)), layout="constrained")
    axes = fig.subplots(len(runs), 3, squeeze=False, width_ratios=[1, 2, 2])
    for row, (sc, res) in zip(axes, runs, strict=True):
        plot_track(row[0], res.parameters["widths"], title=f"{sc.reference}\n{sc.title}")
        plot_cells(row[1], res, title=f"true cell and PMAP estimate, seed {sc.seed}")
        plot_beliefs(row[2], res, title="filtered belief δ_k")
    return fig


#: (column stem, label, kind) of the panels of a sweep summary figure; kind is
#: "frac" (a fraction) or "spread" (mean with a ±1 std band), "median" (median, IQR band)
