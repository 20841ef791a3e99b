"""Two effects at once end to end on synthetic curb data (issue 6, done-when 3): both found.
The longest diagnosis of the suite, in a file of its own so pytest-xdist runs it beside the
others."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.sim.loop.synthetic import diagnose_synthetic

pytestmark = pytest.mark.slow


def test_two_effects_at_once_are_both_found(tmp_path: Path):
    """Clearance and Coulomb friction, seed 4 as benchmarks/diagnosis.py makes it (6 s). Until
    session 7 the search stopped below a remaining error of 0.20 (0.178 here, Coulomb alone);
    then, searched, the gap did not make the second round's shortlist on the factors that had
    absorbed it (0.858 / 0.936). The second round now screens and fits on the nominal model
    too, with Coulomb friction refitted there (docs/loop.md, section 6, step 7)."""
    report, truth = diagnose_synthetic(tmp_path, "clearance,coulomb_friction", 4, duration="6")
    assert sorted(s["effect"] for s in report["selected"]) == ["clearance", "coulomb_friction"]
    assert report["after"]["metrics"]["unexplained_residual_remaining"] is False
    true = {e["effect"]: e["parameters"] for e in truth["effects"]}
    found = {s["effect"]: s["parameters"] for s in report["selected"]}
    gap, torque = found["clearance"]["gap_rad"], found["coulomb_friction"]["torque_N_m"]
    assert 0.7 < gap / true["clearance"]["gap_rad"] < 1.3
    assert 0.8 < torque / true["coulomb_friction"]["torque_N_m"] < 1.4
