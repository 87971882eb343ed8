"""Named tolerances for the test suite, in one place."""

#: Two implementations of the same formula in float64 (vectorised vs naive loops).
EXACT = 1e-12
#: Central finite differences with step 1e-6 on O(1) quantities.
FINITE_DIFF = 1e-6
#: A continuous-time run against a closed-form solution (solver rtol 1e-9 / 1e-10).
ODE = 1e-7
#: Monotonicity allowance for a potential recorded along an ODE solution.
MONOTONE = 1e-10
