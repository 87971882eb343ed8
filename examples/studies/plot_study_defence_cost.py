"""
Study: defence-cost
===================

The evader flies to a goal 40 R_pz ahead through 1 or 3 straight-line intruders, each on
a collision course (distswarm.avoidance.encounters), under each policy: is separation
kept, and how much path and time does avoiding cost?

The whole study is one command, ``distswarm sweep --study defence-cost --out DIR``
(spec: ``src/distswarm/studies/defence_cost.toml``). Its results are committed in
``studies/defence-cost/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("defence-cost")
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
study = here.parents[1] / "studies" / "defence-cost"
summary = pd.read_csv(study / "summary.csv")
summary.filter(
    regex=r"^(policy|intruders|tasks|path_added_median|time_to_goal_median|separation_kept_frac)$"
)

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/defence-cost/summary.png
#    :alt: summary of the defence-cost study
