"""A user's pair potential with a compiled gain, for the tests of the compiled paths."""

from __future__ import annotations

import distswarm as ds


class SpringPotential(ds.DistancePotential):
    """k(d) = a(d − r)/d + b: the aggregation law scaled by ``a`` with a pull ``b``
    (φ(d) = ½a(d − r)² + ½b d²), written as a user would: a scalar ``compiled_gain`` and
    its parameters."""

    def __init__(self, r: float, s: float, a: float = 1.5, b: float = 0.05):
        super().__init__(r, s)
        self.a, self.b = float(a), float(b)

    @staticmethod
    def compiled_gain(d, p):
        return p[1] * (d - p[0]) / d + p[2]

    def gain_parameters(self) -> tuple:
        return (float(self.r), self.a, self.b)

    def energy(self, d):
        return 0.5 * self.a * (d - self.r) ** 2 + 0.5 * self.b * d * d

    def derivative(self, d):
        return self.a * (d - self.r) + self.b * d

    def __repr__(self) -> str:
        return f"SpringPotential(r={self.r!r}, s={self.s!r}, a={self.a!r}, b={self.b!r})"
