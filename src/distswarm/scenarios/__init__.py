"""Registered thesis scenarios and the checks of their claims."""

from .claims import TOLERANCES, Claim, check_claims, group_claims
from .localization import LOCALIZATION_SCENARIOS, LocalizationScenario, run_localization_scenario
from .pursuit import PURSUIT_SCENARIOS, PursuitScenario, run_pursuit_scenario
from .registry import (
    SCENARIOS,
    Scenario,
    all_scenarios,
    get_scenario,
    make_behavior,
    run_scenario,
)

__all__ = [
    "LOCALIZATION_SCENARIOS",
    "PURSUIT_SCENARIOS",
    "SCENARIOS",
    "TOLERANCES",
    "Claim",
    "LocalizationScenario",
    "PursuitScenario",
    "Scenario",
    "all_scenarios",
    "check_claims",
    "get_scenario",
    "group_claims",
    "make_behavior",
    "run_localization_scenario",
    "run_pursuit_scenario",
    "run_scenario",
]
