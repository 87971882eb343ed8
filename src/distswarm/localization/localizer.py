"""The streaming collision localizer (thesis eq. 6.8) and the ring's cell distance.

Runs of it (:func:`distswarm.sim.localization.run_localization`) live in :mod:`distswarm.sim`.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .hmm import HMMFilter
from .model import CollisionModel

__all__ = ["CollisionLocalizer", "circular_error"]


class CollisionLocalizer:
    """Streaming collision localizer: the forward filter of eq. (6.8) on the model.

    ``step(bump)`` advances the model's occupancy ``μ`` one step (eq. 6.5),
    forms ``G[k]`` (eq. 6.7), updates the belief and returns it with its PMAP
    cell (eq. 6.9).

    Parameters
    ----------
    model : CollisionModel
        What the robot believes about the swarm (N, P, A, areas, μ[0]).
    prior : array_like (M,)
        Belief about its own cell at k = 0.
    """

    def __init__(self, model: CollisionModel, prior):
        self.model = model
        self.filter = HMMFilter(model.P, prior)
        self.mu = model.mu0.copy()

    @property
    def belief(self) -> np.ndarray:
        """The current belief about the robot's cell, shape (M,) (a copy)."""
        return self.filter.belief.copy()

    def step(self, bump) -> tuple[np.ndarray, int]:
        """One bump reading (0 or 1): the new belief and the PMAP estimate.

        Parameters
        ----------
        bump : int or bool
            The bump sensor's reading this step: 1 (or True) for a collision, 0 (or
            False) for none.

        Returns
        -------
        belief : ndarray, shape (M,)
            The updated belief (a copy); it sums to 1.
        estimate : int
            Its PMAP cell (eq. 6.9).
        """
        if bump not in (0, 1, True, False):
            raise ParameterError(f"a bump reading must be 0 or 1, got {bump!r}")
        self.mu = self.model.P @ self.mu
        m = self.model
        phi = -np.expm1(-self.mu * m.agents / m.areas * m.collision_area)
        return self.filter.step(int(bump), np.stack([1.0 - phi, phi]))


def circular_error(estimate, truth, M: int) -> np.ndarray:
    """Cell distance around a ring of M cells, ``min(|a − b|, M − |a − b|)``.

    Parameters
    ----------
    estimate : array_like of int
        Estimated cells, in ``[0, M)``.
    truth : array_like of int
        True cells, broadcastable against ``estimate``.
    M : int
        Number of cells on the ring.

    Returns
    -------
    ndarray of int
        The distance of each pair, in ``[0, M // 2]``.
    """
    d = np.abs(np.asarray(estimate) - np.asarray(truth)) % M
    return np.minimum(d, M - d)
