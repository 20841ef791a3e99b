"""Thresholds computed once per test process for the same inputs, shared by the scenario test
files (test_scenarios.py, test_fall_arrest.py: a file per share of the work, so that
pytest-xdist's workers split it)."""

from __future__ import annotations

import json

from sim.scenarios import run_threshold

RATIOS = (0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
_RESULTS: dict[str, dict] = {}


def threshold(scenario: str, ratio: float, **options: object) -> dict:
    """One threshold, computed once per test process for the same inputs."""
    spec = {"scenario": scenario, "stiffness_ratio": ratio, "options": options}
    key = json.dumps(spec, sort_keys=True)
    if key not in _RESULTS:
        _RESULTS[key] = run_threshold(spec)
    return _RESULTS[key]
