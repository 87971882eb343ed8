"""
fig6.3: bumps sampled from the model
====================================

Thesis §6.3.1, Figs. 6.2-6.3. The thesis gives the widths, ε = 0.07, 45 agents and 300
iterations, but no footprint, track thickness, collision area or initial occupancy: r =
0.01, thickness 0.1 (cell area w_j · 0.1), A = π(2r)², μ[0] uniform, the robot's own
start drawn from μ[0] and known to the filter are our choice.

The same run as ``distswarm reproduce --only fig6.3``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario, run_localization_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("fig6.3")
res, claims = run_localization_scenario(sc)
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
