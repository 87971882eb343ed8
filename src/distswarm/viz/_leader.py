"""Where a leader's reference has gone (thesis §5.3), for the animation and the viewer.

The reference is a velocity ``u_ref(t)`` and its path is relative: the leader is asked
to move by ``∫₀ᵗ u_ref`` from wherever it starts
(:class:`~distswarm.behaviors.references.Reference`). So the reference point at time t
is ``x_ℓ(0) + displacement(t)``: a leader that tracked ``u_ref`` exactly would be there.
"""

from __future__ import annotations

import numpy as np

__all__ = ["leader_reference"]


def leader_reference(res, behavior=None):
    """The leader and its reference points at the run's records, or None.

    Parameters
    ----------
    res : SimulationResult
        A swarm run.
    behavior : Behavior, optional
        The run's behaviour (default ``res.behavior()``).

    Returns
    -------
    (int, ndarray (T, 2)) or None
        The leader's index and ``x_ℓ(0) + ∫₀^{t_k} u_ref`` at each record; None for a
        run without a leader with a reference (or whose behaviour does not rebuild).
    """
    if behavior is None:
        try:
            behavior = res.behavior()
        except Exception:  # a user's behaviour that does not rebuild
            return None
    leader, ref = getattr(behavior, "leader", None), getattr(behavior, "reference", None)
    if leader is None or ref is None:
        return None
    x0 = np.asarray(res.positions[0, int(leader)], dtype=float)
    return int(leader), np.array([x0 + ref.displacement(float(t)) for t in res.times])
