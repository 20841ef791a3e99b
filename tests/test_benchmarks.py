"""The benchmark scripts are not run by the suite (they print figures, docs/model.md), but each
must still import against the code as it is: session 21 found benchmarks/dashboard_load.py
importing httpx, which the project had replaced with httpx2, so the README's screenshot command
failed at its first line. Each file is executed as a module, not as __main__, and does nothing
but its imports and definitions."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("*.py"))


def test_there_are_benchmarks() -> None:
    assert len(BENCHMARKS) >= 10, BENCHMARKS


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.name)
def test_a_benchmark_imports_and_has_a_main_guard(path: Path) -> None:
    assert 'if __name__ == "__main__":' in path.read_text()
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    try:
        spec.loader.exec_module(module)  # imports and definitions only
    finally:
        del sys.modules[spec.name]
