"""Saving figures and the axis helpers every domain uses."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .._io import atomic_write


def save_figure(fig: Figure, path, *, dpi: int = 130):
    """Save ``fig`` as PNG, atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, saved with a tight bounding box.
    path : str or path-like
        The PNG file; its folder is created if missing, and an existing file is
        replaced only once the new one is complete.
    dpi : int, keyword-only
        Resolution, dots per inch (default 130).

    Returns
    -------
    Path
        The file written, ``path``.
    """
    return atomic_write(
        path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    )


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
