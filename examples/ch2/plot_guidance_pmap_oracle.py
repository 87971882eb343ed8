"""
guidance-pmap-oracle: the same without slips, filters told the true occupancy (a bound)
=======================================================================================

Thesis §2.4.2 with Ch. 6 (beyond the thesis). Not in the thesis: §2.4.2 says guidance
needs each agent to know its bin; here each robot of the Ch. 6 track acts on its PMAP
cell. The target exp(cos(2πj/10)), the stay/next/previous proposal, 200 robots, slip
0.1, the unknown uniform start and the filters' expected occupancy are ours.

The same run as ``distswarm reproduce --only guidance-pmap-oracle``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario
from distswarm.scenarios.baselines import run_baseline_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("guidance-pmap-oracle")
res, claims = run_baseline_scenario(sc)
print(f"{res.status.value}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
