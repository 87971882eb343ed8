"""
vicsek-fig2a: Vicsek's v_a against the noise η
==============================================

Thesis §2.1; Vicsek et al. (1995), Fig. 2a. Vicsek et al.'s Fig. 2a: ρ = 4, v = 0.03, R
= 1 as theirs; N = 40, 100, 400 (theirs to 10⁴), 1,500 steps a run with v_a averaged
over the second half and one seed a point are ours (N = 4,000 and the exponent:
docs/baselines.md).

The same run as ``distswarm reproduce --only vicsek-fig2a``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario
from distswarm.scenarios.baselines import run_baseline_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("vicsek-fig2a")
res, claims = run_baseline_scenario(sc)
print(f"{res.status.value}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
