"""Simulation: the runner, events and recorded results."""

from .result import Event, EventKind, SimulationResult, Status, load
from .runner import DisconnectedStartWarning, StepSizeWarning, simulate

__all__ = [
    "DisconnectedStartWarning",
    "Event",
    "EventKind",
    "SimulationResult",
    "Status",
    "StepSizeWarning",
    "load",
    "simulate",
]
