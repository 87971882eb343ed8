"""Figures. The only package of distswarm that imports matplotlib.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot
state, no GUI backend) and written atomically as PNG.

One module a domain: ``viz.swarm`` (Ch. 4-5 and large swarms), ``viz.pursuit``
(Ch. 3), ``viz.localization`` (Ch. 6), ``viz.sweeps``, ``viz.recorded`` (the figure
of any run file).
"""

from ._common import save_figure
from .localization import (
    localization_group_figure,
    plot_beliefs,
    plot_cells,
    plot_localization,
    plot_track,
)
from .pursuit import (
    plot_approach,
    plot_encounter,
    plot_guard_set,
    plot_hijack,
    plot_navigation,
    plot_snapshots,
    plot_unicycle_paths,
)
from .recorded import plot_recorded
from .swarm import (
    plot_configuration,
    plot_large,
    plot_leader_run,
    plot_leader_speeds,
    plot_leader_trajectories,
    plot_potentials,
    plot_run,
    plot_trajectories,
    scenario_group_figure,
)
from .sweeps import (
    BASELINE_PANELS,
    COST_PANELS,
    CRITICAL_PANELS,
    HIJACK_PANELS,
    STEP_PANELS,
    STUDY_PANELS,
    SWEEP_PANELS,
    plot_localization_study,
    plot_sweep_summary,
)

__all__ = [
    "BASELINE_PANELS",
    "COST_PANELS",
    "CRITICAL_PANELS",
    "HIJACK_PANELS",
    "STEP_PANELS",
    "STUDY_PANELS",
    "SWEEP_PANELS",
    "localization_group_figure",
    "plot_approach",
    "plot_beliefs",
    "plot_cells",
    "plot_configuration",
    "plot_encounter",
    "plot_guard_set",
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
    "plot_snapshots",
    "plot_sweep_summary",
    "plot_track",
    "plot_trajectories",
    "plot_unicycle_paths",
    "save_figure",
    "scenario_group_figure",
]
