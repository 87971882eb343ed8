import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "default")


@pytest.fixture
def rng():
    return np.random.default_rng(20170101)


def random_swarm(rng, n, *, spread=None):
    """Uniform positions in a square sized for an average degree of about 6 at s = 1.5."""
    if spread is None:
        spread = np.sqrt(n * np.pi * 1.5**2 / 6.0)
    return rng.uniform(0.0, spread, size=(n, 2))


def clustered_swarm(rng, n, *, clusters=4):
    centres = rng.uniform(-20, 20, size=(clusters, 2))
    lab = rng.integers(clusters, size=n)
    return centres[lab] + rng.normal(scale=0.7, size=(n, 2))
