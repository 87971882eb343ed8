"""
flocking-alg2: flocking with a γ-agent
======================================

Thesis §2.4.4; Olfati-Saber (2006), Algorithm 2. Olfati-Saber's §VIII parameters (d = 7,
r = 1.2 d, ε = 0.1, a = b = 5, h = 0.2); n = 50 (theirs 150), Gaussian start of std 20,
c1 = 0.2, c2 = 2√c1, a γ-agent moving at 1 along x from the start's centroid, dt = 0.01
are ours.

The same run as ``distswarm reproduce --only flocking-alg2``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario
from distswarm.scenarios.baselines import run_baseline_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("flocking-alg2")
res, claims = run_baseline_scenario(sc)
print(f"{res.status.value}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
