"""
Study: vicsek
=============

Vicsek's order parameter v_a (mean over the second half of 3,000 steps) against the
noise width eta, at density rho = 4, speed 0.03, radius 1 (the paper's Fig. 2a), for N =
40, 100, 400 and 4,000; three seeds a point.

The whole study is one command, ``distswarm sweep --study vicsek --out DIR``
(spec: ``src/distswarm/studies/vicsek.toml``). Its results are committed in
``studies/vicsek/`` (``results.parquet``, a row per task; ``summary.csv``, a row per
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

spec = study_spec("vicsek")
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
study = here.parents[1] / "studies" / "vicsek"
summary = pd.read_csv(study / "summary.csv")
summary.filter(regex=r"^(n|eta|tasks|.*_mean)$")

# %%
# The sweep's own figure of the whole study:
#
# .. image:: ../../../studies/vicsek/summary.png
#    :alt: summary of the vicsek study
