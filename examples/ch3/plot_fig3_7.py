r"""
fig3.7: approaching manoeuvre, then forcing
===========================================

Thesis §3.4.1, Figs. 3.7-3.8. The thesis gives φ_E(0) = 0.7 and φ_T = 1.25 only. R_pz =
1, v_e = 1, evader gain γ = 2, turn limit 1 rad/s, cone margin 5 %, pursuer v_p ≤ 1 and
\|ω_p\| ≤ 2, Δt = 0.1, N = 20 and the starts are our choice. The pursuer starts 6 ahead
and 3 to the right, parallel, at v_p = 0.5.

The same run as ``distswarm reproduce --only fig3.7``, which also writes the run file
(netCDF) and the figure.
"""

# %%
# Run the registered scenario on its embedded parameters and draw the run.
import pandas as pd

from distswarm.scenarios import get_scenario, run_pursuit_scenario
from distswarm.viz import plot_recorded

sc = get_scenario("fig3.7")
res, claims = run_pursuit_scenario(sc)
print(f"{res.status.value} at t = {res.times[-1]:.4g}: {res.message}")
fig = plot_recorded(res, title=f"{sc.name}: {sc.title}")

# %%
# The claims checked on this run: the statement, the thesis' reference, what was
# measured and whether it held. A "no" is a measured result, not a bug.
pd.DataFrame([c.as_dict() for c in claims])[["reference", "claim", "measured", "holds"]]
