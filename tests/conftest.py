"""Suite-wide: the longest test files are collected first, so that pytest-xdist (`--dist
loadfile --no-loadscope-reorder`, one file per worker at a time, in collection order) starts
them at once. Its default order, the files with the most tests first, left these three files of
one to four long tests to the end (session 10)."""

from __future__ import annotations

import pytest

# the end-to-end diagnoses, longest first (seconds in session 10's `./run test --durations`)
LONGEST_FIRST = (
    "tests/sim/loop/test_diagnosis.py",  # ~670
    "tests/sim/loop/test_diagnosis_two_effects.py",  # ~540
    "tests/sim/loop/test_diagnosis_controls.py",  # ~380
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        path = item.nodeid.split("::", 1)[0]
        return LONGEST_FIRST.index(path) if path in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: the rest keep their order
