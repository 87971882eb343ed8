"""
Run files in xarray and pandas
==============================

Recorded runs are netCDF-4 files: open them with xarray and pandas (or MATLAB, ncdump).

Run:  python examples/03_files_to_xarray_pandas.py   (writes ./leader.nc and ./leader.csv)
"""

import json

import numpy as np
import xarray as xr

import distswarm as ds
from distswarm.behaviors import LeaderFollower, Step

x0 = ds.random_connected(10, r=1.0, s=1.4, rng=np.random.default_rng(1))
leader = LeaderFollower(r=1.0, s=1.4, leader=0, mode="feedback", reference=Step.polar(0.05))
ds.simulate(leader, x0, t_final=20.0, seed=1).save("leader.nc")

with xr.open_dataset("leader.nc") as f:  # the file as it is, with its attributes
    print(f.attrs["format"], f.attrs["system"], f.attrs["status"])
    params = json.loads(f.attrs["parameters"])
    print("behaviour:", params["behavior"]["type"], params["behavior"]["args"]["mode"])
    # per-time series as a pandas table
    table = f[["potential", "edge_count", "min_distance", "max_speed"]].to_dataframe()
    centroid = f["centroid"].to_pandas()  # time x coord
print(table.tail(3))
print("centroid moved", float(np.hypot(*(centroid.iloc[-1] - centroid.iloc[0]))))
table.join(centroid.add_prefix("centroid_")).to_csv("leader.csv")

# the same file through distswarm: the run's own type, its behaviour rebuilt
run = ds.load("leader.nc")
print(type(run).__name__, run.behavior().mode, len(run.events), "events")
print("wrote leader.nc, leader.csv")
