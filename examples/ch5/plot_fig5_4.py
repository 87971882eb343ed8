"""
fig5.4: distance-feedback leader, high step speed
=================================================

Thesis §5.3.2, Fig. 5.4. The thesis gives no speeds, s/r or start for Fig. 5.2 / 5.4:
s/r = 1.5, a start at rest (random connected, then aggregated), a random leader, heading
0 and the speeds 0.02 r and 0.2 r (per unit time) are our choice; the low-speed run is
500 long because the swarm's velocity error decays slowly (about e^(-t/100)).

The same run as ``distswarm reproduce --only fig5.4``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario, run_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("fig5.4")
res, claims, behavior = run_scenario(sc)
print(f"{res.status.value} at t = {res.times[-1]:.4g}: {res.message}")
fig = plot_recorded(res, behavior=behavior, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
