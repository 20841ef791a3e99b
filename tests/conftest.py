"""Suite-wide: the longest test files are collected first, so that pytest-xdist (`--dist
loadfile --no-loadscope-reorder`, one file per worker at a time, in collection order) starts
them at once. Its default order, the files with the most tests first, left these three files of
one to four long tests to the end (session 10)."""

from __future__ import annotations

import pytest

# the longest files, longest first: pytest-xdist gives each free worker the next one
# (seconds in session 17's `./run test --durations`, on a machine a third slower than session
# 16's: the end-to-end diagnoses, then the scenarios; until session 16 test_scenarios.py, ~310 s
# in one file, was collected after most short files, and the suite took 1238 s on two workers
# for 2134 s of CPU; split in two since). test_diagnosis.py ran two diagnoses until session 17.
LONGEST_FIRST = (
    "tests/sim/loop/test_diagnosis_two_effects.py",  # ~640
    "tests/sim/loop/test_diagnosis_controls.py",  # ~560
    "tests/sim/loop/test_diagnosis.py",  # ~460
    "tests/sim/test_fall_arrest.py",  # ~190
    "tests/sim/test_scenarios.py",  # ~180
    "tests/sim/loop/test_refit_with_recalibration.py",  # ~70
    "tests/sim/loop/test_measurement_model.py",  # ~85
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        path = item.nodeid.split("::", 1)[0]
        return LONGEST_FIRST.index(path) if path in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: the rest keep their order
