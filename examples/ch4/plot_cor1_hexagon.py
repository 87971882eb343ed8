"""
cor1-hexagon: aggregation from a perturbed centred hexagon
==========================================================

Thesis §4.2.3, Corollary 1. Not a thesis figure: a test of Corollary 1's reading that
equal separation needs m <= 2n − 3. A hexagon with its centre (a patch of the α-lattice)
has n = 7, m = 12 > 11 edges of length r, all within s = 1.2 r and none of the √3 r
diagonals.

The same run as ``distswarm reproduce --only cor1-hexagon``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario, run_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("cor1-hexagon")
res, claims, behavior = run_scenario(sc)
print(f"{res.status.value} at t = {res.times[-1]:.4g}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
