"""
The aggregation protocol from start to finish
=============================================

The aggregation protocol of thesis Ch. 4 from start to finish, through the Python API.

Run:  python examples/01_aggregation.py      (writes ./aggregation.nc and ./aggregation.png)
"""

import numpy as np

import distswarm as ds
from distswarm.sim.metrics import run_metrics
from distswarm.viz import plot_recorded, save_figure

# 1. The behaviour: phi(d) = 1/2 (d - r)^2 over the s-disk graph (eqs. 4.5-4.6).
agg = ds.Aggregation(r=1.0, s=1.2)

# 2. A random connected start; the rng is explicit (a Generator, an int seed or None).
x0 = ds.random_connected(12, r=1.0, s=1.2, rng=np.random.default_rng(0))

# 3. Simulate in continuous time with the topology switches located exactly.
res = ds.simulate(agg, x0, t_final=90.0, seed=0)
print(f"{res.status.value}: {res.message}")

# 4. What happened: the graph and rigidity toolkit on the final configuration.
m = run_metrics(res)
x = res.final_positions
print(
    f"edges {m['edges']} (2n - 3 = {m['two_n_minus_3']}), rigid: "
    f"{ds.is_infinitesimally_rigid(x, res.final_edges)}, "
    f"min distance over the run {m['min_distance']:.3f}, connected throughout {m['connected']}"
)
lam2 = ds.graphs.algebraic_connectivity(x.shape[0], res.final_edges)
print(f"algebraic connectivity of the final graph {lam2:.3f}")

# 5. Save, load back (any file distswarm writes), redraw from the file alone.
res.save("aggregation.nc")
back = ds.load("aggregation.nc")
assert np.array_equal(back.positions, res.positions)
print("rebuilt behaviour:", back.behavior())
save_figure(plot_recorded(back), "aggregation.png")
print("wrote aggregation.nc, aggregation.png")
