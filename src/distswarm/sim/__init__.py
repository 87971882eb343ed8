"""Simulation: every run loop, the events and the recorded results.

The swarm runner (:func:`simulate`) loads with the package; the others load on
first use (the hijack brings in CasADi): :func:`run_hijack` (§3.3-3.4),
:func:`run_encounter` (Ch. 3 traffic), :func:`run_navigation` (§3.5),
:func:`run_localization` (Ch. 6), :func:`simulate_unicycles`,
:func:`simulate_large`.
"""

from .._compat import lazy
from .result import Event, EventKind, SimulationResult, Status, load
from .runner import DisconnectedStartWarning, StepSizeWarning, simulate

_LAZY = {
    "HIJACK_DEFAULTS": ".hijack",
    "hijack_metrics": ".hijack",
    "run_hijack": ".hijack",
    "encounter_metrics": ".encounters",
    "run_encounter": ".encounters",
    "NavigationRun": ".navigation",
    "run_navigation": ".navigation",
    "LocalizationResult": ".localization",
    "load_localization": ".localization",
    "localization_metrics": ".localization",
    "run_localization": ".localization",
    "UnicycleResult": ".unicycle",
    "load_unicycle": ".unicycle",
    "simulate_unicycles": ".unicycle",
    "LargeRunResult": ".large",
    "load_large": ".large",
    "simulate_large": ".large",
}


__getattr__ = lazy(__name__, _LAZY)


__all__ = [
    "HIJACK_DEFAULTS",
    "DisconnectedStartWarning",
    "Event",
    "EventKind",
    "LargeRunResult",
    "LocalizationResult",
    "NavigationRun",
    "SimulationResult",
    "Status",
    "StepSizeWarning",
    "UnicycleResult",
    "encounter_metrics",
    "hijack_metrics",
    "load",
    "load_large",
    "load_localization",
    "load_unicycle",
    "localization_metrics",
    "run_encounter",
    "run_hijack",
    "run_localization",
    "run_navigation",
    "simulate",
    "simulate_large",
    "simulate_unicycles",
]
