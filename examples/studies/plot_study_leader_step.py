"""
Study: leader-step
==================

Stubborn (eq. 5.6), distance-feedback (eqs. 5.10-5.12) and mixed-input (eq. 5.2) leaders
on the same aggregated random start (n = 12, s/r = 1.5, the Fig. 5.2 / 5.4 scenarios),
under a step of each speed for t = 100: how often is connectivity kept, and how well is
the reference tracked?

The whole study is one command, ``distswarm sweep --study leader-step --out DIR``
(spec: ``src/distswarm/studies/leader_step.toml``). Its results are committed in
``studies/leader-step/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("leader-step")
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
study = here.parents[1] / "studies" / "leader-step"
summary = pd.read_csv(study / "summary.csv")
summary.filter(
    regex=r"^(speed|tasks|kept_.*_frac|feedback_speed_ratio_median|steady_feedback_frac|steady_speed_ratio_feedback_(median|p25|p75))$"
)

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/leader-step/summary.png
#    :alt: summary of the leader-step study
