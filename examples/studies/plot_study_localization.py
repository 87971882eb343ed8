"""
Study: localization
===================

PMAP accuracy and mean circular cell error of the forward filter (eqs. 6.8-6.9) against
the number of agents N, the footprint radius r (collision area pi (2r)^2), epsilon, a
filter that believes the wrong N or epsilon (filter_agents / filter_epsilon, 0 = the
truth), and an unknown start (uniform prior); bumps sampled from the mean-field model or
from a microscopic simulation of N robots with real footprints. Baselines in every row:
the prior alone and chance (1/M).

The whole study is one command, ``distswarm sweep --study localization --out DIR``
(spec: ``src/distswarm/studies/localization.toml``). Its results are committed in
``studies/localization/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("localization")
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
study = here.parents[1] / "studies" / "localization"
summary = pd.read_csv(study / "summary.csv")
summary.filter(
    regex=r"^(measurements|agents|robot_radius|epsilon|filter_agents|filter_epsilon|start|tasks|accuracy_mean|prior_accuracy_mean|chance_mean)$"
)

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/localization/summary.png
#    :alt: summary of the localization study
