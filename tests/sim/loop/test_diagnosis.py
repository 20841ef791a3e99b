"""The loop end to end on synthetic curb data (issue 6, done-when 1-3 at reduced seed counts):
a clearance found, with its size and its form uncertainty, also when recalibration absorbed it.

The case synthesizes a dataset with `scissorlift synth` (finer step, higher-fidelity effect,
perturbed parameters, sensor chain) and diagnoses it with `scissorlift diagnose --json`; only
these tests read truth.json. It is clearance seed 2, the case in which recalibration first takes
the gap for a stiffness error; until session 17 the interface, size and form checks ran on a
second diagnosis (seed 7, 5 s), which cost 440 s of the suite's CPU and checked nothing seed 2
does not. benchmarks/diagnosis.py runs the full 10 seeds. The controls are in
test_diagnosis_controls.py (a file per share of the work, so pytest-xdist's workers split it).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.sim.loop.synthetic import diagnose_synthetic

pytestmark = pytest.mark.slow
TOP_KEYS = {"verdict", "baseline", "candidates", "selected", "after", "heldout"}


@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("loop")


@pytest.fixture(scope="module")
def clearance_case(tmp: Path) -> tuple[dict, dict]:
    """Clearance seed 2 as benchmarks/diagnosis.py makes it (6 s)."""
    return diagnose_synthetic(tmp, "clearance", 2, duration="6")


def test_interface_and_a_clearance_is_found(clearance_case: tuple[dict, dict]):
    report, _truth = clearance_case
    assert set(report) == TOP_KEYS
    assert set(report["baseline"]) == {"error", "metrics"} == set(report["after"])
    assert set(report["heldout"]) == {"before", "after"}
    for c in report["candidates"]:
        assert set(c) == {"effect", "score", "parameters", "intervals"}
    assert report["verdict"] == "effect_found"
    assert report["candidates"][0]["effect"] == "clearance"
    selected = report["selected"][0]
    assert set(selected) == {"effect", "parameters", "intervals"}
    assert selected["effect"] == "clearance"
    assert report["heldout"]["after"]["improvement_ci95"][0] > 0.0
    lo, hi = selected["intervals"]["gap_rad"]
    assert 0.0 < lo < hi
    metrics = report["after"]["metrics"]
    # the work done: simulators settled at the fit's step and at the corrections' finer ones
    # (each at least the nominal model's), fewer than the simulations they served
    assert 1 <= metrics["time_step_correction"]["settles"] < metrics["settles"]
    assert metrics["settles"] < metrics["simulations"]


def test_the_clearance_is_found_with_its_size(clearance_case: tuple[dict, dict]):
    """Recalibration runs first and takes this gap's softening for a stiffness error (factor
    0.77 in session 5; seed 7 fitted its gap at 0.25-0.36 of its size until the final fit got a
    second start from the nominal model, docs/loop.md, section 6). The final fit ends on the
    true factors (0.9847 for 0.9857 in session 17)."""
    report, truth = clearance_case
    factors = report["after"]["metrics"]["recalibration_factors"]
    true_factor = truth["parameter_factors"]["stiffness_ratio"]
    assert factors["stiffness_ratio_factor"] == pytest.approx(true_factor, abs=0.02)
    true_gap = truth["effects"][0]["parameters"]["gap_rad"]
    # since session 8 (the sensor's filter and the step error modelled) within a few per cent
    assert 0.9 * true_gap < report["selected"][0]["parameters"]["gap_rad"] < 1.1 * true_gap


def test_the_interval_carries_the_form_uncertainty(clearance_case: tuple[dict, dict]):
    """The gap is refitted with sharper and more gradual edges, each with the recalibration
    (docs/loop.md, step 6b); the reported interval is the union of each law's own interval,
    and a form that fits decisively better is the one reported."""
    report, truth = clearance_case
    (forms,) = report["after"]["metrics"]["form_uncertainty"]
    assert forms["effect"] == "clearance"
    assert set(forms["estimates"]) == {"stated", "sharp", "gradual"} == set(forms["ssr_fit"])
    lo, hi = report["selected"][0]["intervals"]["gap_rad"]
    slo, shi = forms["intervals_statistical"]["gap_rad"]
    assert lo <= slo < shi <= hi
    stated = forms["estimates"]["stated"]["gap_rad"]
    own = forms["form_intervals"]
    assert set(own) == {"stated", "sharp", "gradual"}
    assert own["stated"]["gap_rad"] == [slo, shi]
    for form in ("sharp", "gradual"):
        estimate = forms["estimates"][form]["gap_rad"]
        assert estimate != stated  # each form was fitted, and moved the estimate
        flo, fhi = own[form]["gap_rad"]
        assert flo < estimate < fhi  # its own interval, about its own estimate
    assert lo == min(iv["gap_rad"][0] for iv in own.values())
    assert hi == max(iv["gap_rad"][1] for iv in own.values())
    reported = report["selected"][0]["parameters"]["gap_rad"]
    adopted = forms["adopted_form"]
    if adopted is None:
        assert reported == stated
    else:  # adopted only for a decisively lower SSE on the fitted blocks
        assert reported == forms["estimates"][adopted]["gap_rad"]
        assert forms["ssr_fit"][adopted] < forms["ssr_fit"]["stated"]
    assert forms["interval_excludes_null"] is True
    # the truth (a hard gap, at 0.25 ms, with perturbed parameters) is inside the interval
    assert lo <= truth["effects"][0]["parameters"]["gap_rad"] <= hi


def test_an_effect_absorbed_by_recalibration_is_still_fitted(clearance_case: tuple[dict, dict]):
    """Recalibration takes this gap for factors 0.77 / 1.36, on which the gap screened fourth
    and was never fitted, and Coulomb friction was selected in its place (session 5). The first
    round now screens on the nominal model as well (docs/loop.md, section 6)."""
    report, _truth = clearance_case
    assert [s["effect"] for s in report["selected"]] == ["clearance"]
    assert report["candidates"][0]["effect"] == "clearance"
