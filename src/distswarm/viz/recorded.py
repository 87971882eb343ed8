"""The figure of any recorded run, from the run (or its file) alone."""

from __future__ import annotations

from matplotlib.figure import Figure

from .localization import plot_localization
from .pursuit import plot_encounter, plot_hijack, plot_navigation
from .swarm import plot_large, plot_leader_run, plot_run


def plot_recorded(res, *, behavior=None, title: str | None = None) -> Figure:
    """The figure ``distswarm run`` draws for a run, from the run (or its file) alone.

    ``behavior``: a leader-follower run's behaviour where the caller has it
    (default: rebuilt from the run's record); ``title`` defaults to
    :func:`distswarm.scenarios.recorded.run_title`.

    Parameters
    ----------
    res : RecordedRun
        The run, as returned by a run function or read back from its file; its
        ``system`` picks the figure.
    behavior : LeaderFollower, optional, keyword-only
        For a leader-follower run only, as above (default None: ``res.behavior()``).
    title : str, optional, keyword-only
        The figure's title, as above (default None: the run's own title).

    Returns
    -------
    matplotlib.figure.Figure
        The system's figure (:func:`~distswarm.viz.swarm.plot_run`,
        :func:`~distswarm.viz.localization.plot_localization`,
        :func:`~distswarm.viz.pursuit.plot_hijack` and so on); a ``Figure`` not
        attached to pyplot.

    Raises
    ------
    ParameterError
        If no figure is drawn for the run's system.
    """
    from ..scenarios.recorded import run_title

    title = run_title(res) if title is None else title
    system = res.system
    if system == "leader-follower":
        return plot_leader_run(res, behavior or res.behavior(), title=title)
    if system in ("aggregation", "swarm", "consensus"):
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
    if system in ("vicsek", "flocking", "guidance", "track-guidance"):
        from . import baselines

        return getattr(baselines, "plot_" + system.replace("-", "_"))(res, title=title)
    from ..errors import ParameterError

    raise ParameterError(f"no figure for a run of system {system!r}")
