"""Exception hierarchy of distswarm.

Every error raised on purpose by distswarm derives from :class:`DistswarmError`
and from the built-in exception a user would catch anyway (``ValueError`` for
bad input, ``RuntimeError`` for a failure while computing), so
``except ValueError`` keeps working. Messages name the parameter, the bound and
the value received.
"""

from __future__ import annotations

__all__ = [
    "CoincidentAgentsError",
    "DistswarmError",
    "EngineError",
    "ParameterError",
    "SimulationError",
]


class DistswarmError(Exception):
    """Base class of every error distswarm raises on purpose."""


class ParameterError(DistswarmError, ValueError):
    """A parameter or input array is outside its documented domain."""


class CoincidentAgentsError(DistswarmError, ValueError):
    """Two agents share a position, so the direction between them is undefined.

    The aggregation field (thesis eq. 4.6) has magnitude ``r`` but no defined
    direction at zero distance (reading notes on eq. 4.12). Attributes ``i`` and
    ``j`` name the pair.
    """

    def __init__(self, message: str, i: int = -1, j: int = -1):
        super().__init__(message)
        self.i = i
        self.j = j


class SimulationError(DistswarmError, RuntimeError):
    """A simulation could not proceed (non-finite state, solver failure)."""


class EngineError(DistswarmError, RuntimeError):
    """The distributed engine could not be reached or used (e.g. a scheduler address)."""
