"""Registered thesis scenarios and the checks of their claims."""

from .claims import TOLERANCES, Claim, check_claims, group_claims
from .localization import LOCALIZATION_SCENARIOS, LocalizationScenario, run_localization_scenario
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
    "SCENARIOS",
    "TOLERANCES",
    "Claim",
    "LocalizationScenario",
    "Scenario",
    "all_scenarios",
    "check_claims",
    "get_scenario",
    "group_claims",
    "make_behavior",
    "run_localization_scenario",
    "run_scenario",
]
