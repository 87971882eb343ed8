"""
Study: aggregation
==================

How often does the aggregation protocol keep connectivity, and what equilibrium does it
reach, against s/r and n? Random connected starts (distswarm.random_connected);
continuous time, eq. (4.4), with located topology switches; stop when the largest speed
falls below 1e-5 or at t = 300. dt is the recording interval (min_distance is taken over
the records).

The whole study is one command, ``distswarm sweep --study aggregation --out DIR``
(spec: ``src/distswarm/studies/aggregation.toml``). Its results are committed in
``studies/aggregation/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("aggregation")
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
study = here.parents[1] / "studies" / "aggregation"
summary = pd.read_csv(study / "summary.csv")
summary.filter(
    regex=r"^(n|s_over_r|tasks|converged_frac|connected_frac|rigid_frac|edges_mean|.*collision.*_frac)$"
)

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/aggregation/summary.png
#    :alt: summary of the aggregation study
