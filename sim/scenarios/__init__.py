"""The five tip-over scenarios of thesis 3.8 / 4.2-4.6, one module each, one entry point.

    run_threshold({"scenario": ..., "stiffness_ratio": ..., "options": {...}}) -> dict

returns the job contract of sim.jobs: scenario, stiffness_ratio, threshold, unit, simulations,
wall_s, iso16368_rigid, success, message, provenance (and details; timeseries for fall arrest).
"""

from __future__ import annotations

import importlib
from typing import Any

from sim.limits import SCENARIOS, InputError, check_spec_keys
from sim.scenarios.common import Options, ThresholdResult

MODULES = {
    "tilt": "sim.scenarios.tilt",
    "lateral": "sim.scenarios.lateral",
    "curb": "sim.scenarios.curb",
    "pothole": "sim.scenarios.pothole",
    "fall-arrest": "sim.scenarios.fall_arrest",
}
UNITS = {"tilt": "deg", "lateral": "N", "curb": "m/s", "pothole": "mm", "fall-arrest": "mm"}


def run_scenario(scenario: str, options: Options) -> ThresholdResult:
    if scenario not in SCENARIOS:
        raise InputError("scenario", scenario, "one of " + ", ".join(SCENARIOS))
    module = importlib.import_module(MODULES[scenario])
    result: ThresholdResult = module.run(options)
    return result


SPEC_KEYS = ("scenario", "stiffness_ratio", "options")


def run_threshold(spec: dict[str, Any]) -> dict[str, Any]:
    """Job-contract wrapper; bad input raises sim.limits.InputError naming the field."""
    check_spec_keys(spec, SPEC_KEYS, "threshold")
    scenario = spec.get("scenario")
    if scenario not in SCENARIOS:
        raise InputError("scenario", scenario, "one of " + ", ".join(SCENARIOS))
    return run_scenario(str(scenario), Options.from_spec(spec, str(scenario))).to_dict()
