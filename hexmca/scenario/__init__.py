"""Driving scenarios: the file format, validation and the shipped drive."""
from hexmca.scenario.io import (
    COLUMNS,
    Scenario,
    ScenarioError,
    read_scenario,
    validate_arrays,
    write_scenario,
)

__all__ = ["COLUMNS", "Scenario", "ScenarioError", "read_scenario", "validate_arrays", "write_scenario"]
