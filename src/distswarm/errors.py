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
    """Base class of every error distswarm raises on purpose.

    Examples
    --------
    >>> import distswarm as ds
    >>> try:
    ...     ds.Aggregation(r=1.0, s=0.5)
    ... except ds.DistswarmError as err:
    ...     print(type(err).__name__, err)
    ParameterError s must be > r, got s=0.5, r=1.0
    """


class ParameterError(DistswarmError, ValueError):
    """A parameter or input array is outside its documented domain.

    Also a :class:`ValueError`, so ``except ValueError`` catches it.

    Examples
    --------
    >>> import distswarm as ds
    >>> ds.lattice(0, spacing=1.0)
    Traceback (most recent call last):
    ...
    distswarm.errors.ParameterError: n must be >= 1, got n=0
    >>> issubclass(ds.ParameterError, ValueError)
    True
    """


class CoincidentAgentsError(DistswarmError, ValueError):
    """Two agents share a position, so the direction between them is undefined.

    The aggregation field (thesis eq. 4.6) has magnitude ``r`` but no defined
    direction at zero distance (reading notes on eq. 4.12). Attributes ``i`` and
    ``j`` name the pair.

    Parameters
    ----------
    message : str
        The error message, naming the pair and where it is.
    i, j : int, default -1
        The indices of the two coincident agents (−1: not known).
    """

    def __init__(self, message: str, i: int = -1, j: int = -1):
        super().__init__(message)
        self.i = i
        self.j = j


class SimulationError(DistswarmError, RuntimeError):
    """A simulation could not proceed (non-finite state, solver failure)."""


class EngineError(DistswarmError, RuntimeError):
    """The distributed engine could not be reached or used (e.g. a scheduler address)."""
