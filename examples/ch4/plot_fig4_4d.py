"""
fig4.4d: aggregation, s/r = 1.51
================================

Thesis §4.2.2, Fig. 4.4(d). The thesis gives only s/r for Fig. 4.4; n = 12 and random
connected initial conditions (distswarm.random_connected) are our choice.

The same run as ``distswarm reproduce --only fig4.4d``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario, run_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("fig4.4d")
res, claims, behavior = run_scenario(sc)
print(f"{res.status.value} at t = {res.times[-1]:.4g}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
