"""The loop's controls end to end on synthetic curb data (issue 6, done-when 2-3 at reduced seed
counts): clean data and a stiffness error give no effect, and an effect outside the library is
an unexplained residual. Two effects at once: test_diagnosis_two_effects.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.sim.loop.synthetic import diagnose_synthetic

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("loop_controls")


def test_no_effect_is_invented_in_clean_data(tmp: Path):
    report, _truth = diagnose_synthetic(tmp, "none", 3)
    assert report["selected"] == []
    assert report["verdict"] == "no_missing_effect"
    assert report["after"]["metrics"]["unexplained_residual_remaining"] is False


def test_a_stiffness_error_is_not_blamed_on_missing_physics(tmp: Path):
    report, truth = diagnose_synthetic(tmp, "none", 4, "--stiffness-error", "0.07")
    assert truth["parameter_factors"]["stiffness_ratio"] > 1.06  # the error is in the data
    assert report["selected"] == []
    assert report["verdict"] != "effect_found"
    recal = report["baseline"]["metrics"]["recalibration"]
    assert set(recal["parameters"]) == {
        "stiffness_ratio_factor",
        "wheel_stiffness_factor",
        "wheel_damping_factor",
    }
    # the error is recovered: until session 8 the 1 ms model's step error, and the sensor's
    # filter modelled as zero-phase, outweighed the pitch channel's preference for the truth;
    # until session 13 the step correction stayed at the nominal model for the recalibration
    # (1.1123 for 1.0984 once the generator ran at 1/16 ms; repeated from its point, 1.0989)
    true_factor = truth["parameter_factors"]["stiffness_ratio"]
    assert recal["parameters"]["stiffness_ratio_factor"] == pytest.approx(true_factor, rel=0.005)
    assert "first_pass" in recal


def test_an_effect_outside_the_library_is_unexplained_never_misnamed(tmp: Path):
    report, _truth = diagnose_synthetic(tmp, "time_delay", 5)
    assert report["selected"] == []
    assert report["verdict"] == "unexplained_residual"
    assert report["after"]["metrics"]["unexplained_residual_remaining"] is True
