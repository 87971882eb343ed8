"""
Your own pair potential
=======================

Write your own pair potential: a Lennard-Jones-like law that forms a triangular lattice.

Subclass :class:`distswarm.PairPotential` with ``energy`` and ``derivative`` (vectorised in
the distance d) and a ``cutoff`` (the sensing radius); keep each ``__init__`` argument under
its own name, and a run with it records the potential so that it rebuilds from the file.
Give its gain as a scalar ``compiled_gain`` and the field runs compiled.

Run:  python examples/02_custom_potential.py   (writes ./lattice.nc and ./lattice.png)
"""

import numpy as np

import distswarm as ds
from distswarm.viz import plot_recorded, save_figure


class SoftLennardJones(ds.PairPotential):
    """phi(d) = eps ((sigma/d)^12 - 2 (sigma/d)^6): minimum -eps at d = sigma."""

    def __init__(self, sigma: float, cutoff: float, eps: float = 1.0):
        self.sigma, self.cutoff, self.eps = sigma, cutoff, eps

    def energy(self, d):
        q = (self.sigma / d) ** 6
        return self.eps * (q * q - 2.0 * q)

    def derivative(self, d):
        q = (self.sigma / d) ** 6
        return 12.0 * self.eps * (q - q * q) / d

    # Optional: the gain k(d) = phi'(d)/d as a scalar function Numba compiles, with its
    # parameters; the field then runs compiled (distswarm checks it against derivative()
    # first, and says so with a CompiledPathWarning if it cannot use it).
    @staticmethod
    def compiled_gain(d, p):
        sigma, eps = p
        q = (sigma / d) ** 6
        return 12.0 * eps * (q - q * q) / (d * d)

    def gain_parameters(self):
        return (self.sigma, self.eps)


if __name__ == "__main__":
    behaviour = ds.Behavior(SoftLennardJones(sigma=1.0, cutoff=1.6, eps=0.05))
    rng = np.random.default_rng(3)
    x0 = ds.lattice(19, spacing=1.1) + rng.normal(scale=0.05, size=(19, 2))
    # a stiff law (the repulsion grows as d^-13): a small step keeps the Euler map stable
    res = ds.simulate(behaviour, x0, t_final=40.0, method="discrete", dt=0.01, seed=3)
    d = np.linalg.norm(
        res.final_positions[res.final_edges[:, 0]] - res.final_positions[res.final_edges[:, 1]],
        axis=1,
    )
    print(
        f"{res.status.value}; {len(d)} neighbour pairs at distance {d.mean():.3f} ± {d.std():.3f}"
    )
    res.save("lattice.nc")
    # the file names the class (this script's module) and its arguments; loading it here
    # rebuilds it, in another process it needs the class importable (not __main__)
    print("recorded as", res.parameters["behavior"]["args"]["potential"])
    save_figure(plot_recorded(res), "lattice.png")
    print("wrote lattice.nc, lattice.png")
