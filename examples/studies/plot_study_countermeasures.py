"""
Study: countermeasures
======================

How often does the forcing MPC (LTV, N = 10, qpOASES) turn the evader to φ_T = 1.25 and
hold it (within 0.05 rad over the last 5 of 15 s), against the deterministic cone policy
of the thesis, the stochastic ones (random boundary, random margin, both) and ORCA-style
reciprocal avoidance, for pursuer top speeds 0.8, 1.0, 1.2 and 1.5 times the evader's?
Each seed draws the start: a pose of the guard set C at a distance in [2, 5] R_pz and a
relative heading on the circle. The pursuer's model assumes the deterministic policy
(boundary closest to the current heading); its safety filter keeps it out of the
evader's cone radius whatever the evader does.

The whole study is one command, ``distswarm sweep --study countermeasures --out DIR``
(spec: ``src/distswarm/studies/countermeasures.toml``). Its results are committed in
``studies/countermeasures/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("countermeasures")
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
study = here.parents[1] / "studies" / "countermeasures"
summary = pd.read_csv(study / "summary.csv")
summary.filter(regex=r"^(policy|v_p_max|tasks|captured_frac|separation_kept_frac)$")

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/countermeasures/summary.png
#    :alt: summary of the countermeasures study
