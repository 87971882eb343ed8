"""
Study: critical-speed
=====================

The largest step speed a stubborn leader (eq. 5.6) can take without splitting the s-disk
graph within t = 200, by doubling and bisection to 5 %, from an aggregated random start
with a uniformly random leader, heading 0. At 1, 2 and 4 times the slowest failing
speed, does the distance-feedback leader (eqs. 5.10-5.12) keep connectivity? The extra
point (n = 12, s/r = 1.35) also finds the critical speed of the most central leader by
degree, closeness and eigenvector centrality on the same starts.

The whole study is one command, ``distswarm sweep --study critical-speed --out DIR``
(spec: ``src/distswarm/studies/critical_speed.toml``). Its results are committed in
``studies/critical-speed/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
grid point;
``summary.png``). This page runs one of its tasks in process, as a worker would, and
reads the committed results back with pandas.
"""

# %%
# One task of the study, in process: the first grid point's first replica. The row
# is what the sweep stores for it (same seed, same values).
from pathlib import Path

import pandas as pd

from distswarm.experiments import execute_task, study_spec

pd.set_option("display.max_rows", 500)  # the tables below in full

spec = study_spec("critical-speed")
task = spec.tasks()[0]
row = execute_task(spec.task, task, spec.swept)
pd.Series(row).to_frame("value")

# %%
# The committed results: a row per grid point
# (statistics over its replicas), read with pandas.
try:
    here = Path(__file__).resolve().parent
except NameError:  # sphinx-gallery runs an example in its own folder, without __file__
    here = Path.cwd()
study = here.parents[1] / "studies" / "critical-speed"
summary = pd.read_csv(study / "summary.csv")
summary.filter(
    regex=r"^(n|s_over_r|compare_centrality|tasks|critical_speed_median|critical_speed_p25|critical_speed_p75|feedback_kept_.*)$"
)

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/critical-speed/summary.png
#    :alt: summary of the critical-speed study
