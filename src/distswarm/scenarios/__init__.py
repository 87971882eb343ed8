"""Registered thesis scenarios and the checks of their claims."""

from .claims import TOLERANCES, Claim, check_claims, group_claims
from .registry import SCENARIOS, Scenario, get_scenario, make_behavior, run_scenario

__all__ = [
    "SCENARIOS",
    "TOLERANCES",
    "Claim",
    "Scenario",
    "check_claims",
    "get_scenario",
    "group_claims",
    "make_behavior",
    "run_scenario",
]
