"""
Study: comparison
=================

Aggregation (thesis eq. 4.6), consensus (eq. 2.6) and Olfati-Saber's flocking without
(Algorithm 1) and with a gamma-agent (Algorithm 2), each from the aggregation runs'
random connected start (r = 1, s = 1.2 r) at each seed: collisions below the footprint
0.05 r, the closest pair, connectivity of the s-disk graph, the cohesion radius, the
deviation energy (regularity), the control effort and what each agent senses.

The whole study is one command, ``distswarm sweep --study comparison --out DIR``
(spec: ``src/distswarm/studies/comparison.toml``). Its results are committed in
``studies/comparison/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("comparison")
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
study = here.parents[1] / "studies" / "comparison"
summary = pd.read_csv(study / "summary.csv")
summary.filter(regex=r"^(n|method|tasks|.*_median)$")

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/comparison/summary.png
#    :alt: summary of the comparison study
