"""
fig2.1: probabilistic guidance to a ring around a wall
======================================================

Thesis §2.4.2, eqs. (2.2)-(2.5), Fig. 2.1. The thesis gives Fig. 2.1's caption only (an
inhomogeneous chain): a 10 × 10 grid, a ring target, a wall of keep-out bins, 10⁵ agents
from one corner bin and the homogeneous M-H chain of Açıkmeşe and Bayard are ours; at
step 250 the agents in the top half are removed.

The same run as ``distswarm reproduce --only fig2.1``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario
from distswarm.scenarios.baselines import run_baseline_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("fig2.1")
res, claims = run_baseline_scenario(sc)
print(f"{res.status.value}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
