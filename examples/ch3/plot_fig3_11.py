"""
fig3.11: navigation-function evader herded into a target disc
=============================================================

Thesis §3.5, Fig. 3.11, eq. (3.31). Eq. (3.31) as read in the notes; gains, speeds,
goal, disc and the herding pursuer (distswarm.avoidance.navigation.herding_point) are
our choice.

The same run as ``distswarm reproduce --only fig3.11``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario, run_pursuit_scenario
from distswarm.viz import plot_navigation

sc = get_scenario("fig3.11")
(herded, alone), claims = run_pursuit_scenario(sc)
fig = plot_navigation(herded, alone, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
