"""
fig2.2-fixed: consensus on the start's graph, fixed
===================================================

Thesis §2.4.3, eq. (2.7), Fig. 2.2. The thesis gives Fig. 2.2's caption only: n = 12,
s/r = 1.2, the aggregation runs' random connected start and footprint 0.05 r are ours
(the same as Fig. 4.4's).

The same run as ``distswarm reproduce --only fig2.2-fixed``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario
from distswarm.scenarios.baselines import run_baseline_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("fig2.2-fixed")
res, claims = run_baseline_scenario(sc)
print(f"{res.status.value}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
