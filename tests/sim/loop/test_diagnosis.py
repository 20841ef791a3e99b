"""The loop end to end on synthetic curb data (issue 6, done-when 1-3 at reduced seed counts).

Each case synthesizes a dataset with `scissorlift synth` (finer step, higher-fidelity effect,
perturbed parameters, sensor chain) and diagnoses it with `scissorlift diagnose --json`; only
these tests read truth.json. benchmarks/diagnosis.py runs the full 10 seeds.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli.main import app

pytestmark = pytest.mark.slow
runner = CliRunner()
TOP_KEYS = {"verdict", "baseline", "candidates", "selected", "after", "heldout"}


def diagnose_synthetic(
    tmp: Path, effect: str, seed: int, *extra: str, duration: str = "5"
) -> tuple[dict, dict]:
    out = tmp / f"{effect}_{seed}"
    made = runner.invoke(
        app, ["synth", "--test", "curb", "--effect", effect, "--seed", str(seed),
              "--out", str(out), "--duration", duration, *extra],
    )  # fmt: skip
    assert made.exit_code == 0, made.output
    dataset = Path(made.output.strip().splitlines()[-1])
    assert "truth" not in dataset.read_text() and effect not in dataset.read_text()
    result = runner.invoke(app, ["diagnose", str(dataset), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output[result.output.index("{") :])
    return report, json.loads((out / "truth.json").read_text())


@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("loop")


@pytest.fixture(scope="module")
def clearance_case(tmp: Path) -> tuple[dict, dict]:
    return diagnose_synthetic(tmp, "clearance", 7)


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


def test_the_clearance_is_found_with_its_size(clearance_case: tuple[dict, dict]):
    """Recalibration runs first and took this gap's softening for a -10 % stiffness error; the
    gap then fitted at 0.25-0.36 of its size until the final fit got a second start from the
    nominal model (docs/loop.md, section 6)."""
    report, truth = clearance_case
    factors = report["after"]["metrics"]["recalibration_factors"]
    assert factors["stiffness_ratio_factor"] == pytest.approx(1.0, abs=0.04)  # truth: 1.0075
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


def test_an_effect_absorbed_by_recalibration_is_still_fitted(tmp: Path):
    """Clearance seed 2 as benchmarks/diagnosis.py makes it (6 s): recalibration takes the gap
    for factors 0.77 / 1.36, on which the gap screened fourth and was never fitted, and Coulomb
    friction was selected in its place (session 5). The first round now screens on the nominal
    model as well (docs/loop.md, section 6)."""
    report, _truth = diagnose_synthetic(tmp, "clearance", 2, duration="6")
    assert [s["effect"] for s in report["selected"]] == ["clearance"]
    assert report["candidates"][0]["effect"] == "clearance"


def test_no_effect_is_invented_in_clean_data(tmp: Path):
    report, _truth = diagnose_synthetic(tmp, "none", 3)
    assert report["selected"] == []
    assert report["verdict"] == "no_missing_effect"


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
    # filter modelled as zero-phase, outweighed the pitch channel's preference for the truth
    true_factor = truth["parameter_factors"]["stiffness_ratio"]
    assert recal["parameters"]["stiffness_ratio_factor"] == pytest.approx(true_factor, rel=0.01)


def test_an_effect_outside_the_library_is_unexplained_never_misnamed(tmp: Path):
    report, _truth = diagnose_synthetic(tmp, "time_delay", 5)
    assert report["selected"] == []
    assert report["verdict"] == "unexplained_residual"


def test_two_effects_at_once_are_both_found(tmp: Path):
    """Clearance and Coulomb friction, seed 4 as benchmarks/diagnosis.py makes it (6 s). Until
    session 7 the search stopped below a remaining error of 0.20 (0.178 here, Coulomb alone);
    then, searched, the gap did not make the second round's shortlist on the factors that had
    absorbed it (0.858 / 0.936). The second round now screens and fits on the nominal model
    too, with Coulomb friction refitted there (docs/loop.md, section 6, step 7)."""
    report, truth = diagnose_synthetic(tmp, "clearance,coulomb_friction", 4, duration="6")
    assert sorted(s["effect"] for s in report["selected"]) == ["clearance", "coulomb_friction"]
    assert report["after"]["metrics"]["unexplained_residual_remaining"] is False
    true = {e["effect"]: e["parameters"] for e in truth["effects"]}
    found = {s["effect"]: s["parameters"] for s in report["selected"]}
    gap, torque = found["clearance"]["gap_rad"], found["coulomb_friction"]["torque_N_m"]
    assert 0.7 < gap / true["clearance"]["gap_rad"] < 1.3
    assert 0.8 < torque / true["coulomb_friction"]["torque_N_m"] < 1.4
