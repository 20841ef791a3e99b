"""A candidate whose fit sat on a recalibration that had absorbed it is refitted together with
the recalibration before it is turned down (sim.loop.diagnose.refit_with_recalibration).

Structural mode, seed 2 (session 8): recalibration, run before any effect is known, took the
arm's mode for a 7.6 % softer scissor (stiffness-ratio factor 0.924, tyre damping 1.096, for a
true 0.986 and 1.019); the mode, fitted with the factors held, explained the fitted blocks but
its held-out improvement's interval reached down to 0.002, and the record came out "no missing
effect"."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sim.loop import diagnose
from sim.loop.dataset import load_dataset
from sim.loop.synth import synthesize

pytestmark = pytest.mark.slow

ABSORBED = (0.9235, 1.0075, 1.0964)  # session 8's recalibration of this record
HELD_FIT = (29.70, 3.547)  # the mode fitted with the nominal factors held (kg, Hz)


def test_a_mode_absorbed_by_recalibration_passes_once_refitted_with_it(tmp_path: Path):
    out = tmp_path / "structural_mode_2"
    path = synthesize("curb", "structural_mode", 2, out)
    truth = json.loads((out / "truth.json").read_text())
    true_f = truth["parameter_factors"]
    true_mode = truth["effects"][0]["parameters"]
    problem = diagnose.ResponseProblem(load_dataset(path))
    try:
        problem.correct_time_step(ABSORBED)
        problem.align(ABSORBED, ())
        base = problem.predict(ABSORBED, ()).accel
        mode = (("structural_mode", HELD_FIT),)
        problem.align(diagnose.NOMINAL, mode)
        held = diagnose._heldout(problem, base, problem.predict(diagnose.NOMINAL, mode).accel)
        # the held fit does not carry over to the held-out blocks with the required margin
        assert held["improvement_ci95"][0] < diagnose.MIN_HELDOUT_IMPROVEMENT

        problem.align(ABSORBED, ())
        cand = diagnose.Candidate(
            "structural_mode",
            0.8,
            parameters={"modal_mass_kg": HELD_FIT[0], "frequency_hz": HELD_FIT[1]},
        )
        cand.factors = diagnose.NOMINAL
        diagnose.refit_with_recalibration(problem, cand, base)
    finally:
        problem.close()
    print(cand.as_dict())
    assert all(cand.checks.values()), cand.checks
    assert cand.heldout["improvement_ci95"][0] > 0.3
    # the factors go back to the truth, within the few per cent a recalibration is good for
    for got, want in zip(
        cand.factors,
        (
            true_f["stiffness_ratio"],
            true_f["wheel_stiffness_factor"],
            true_f["wheel_damping_factor"],
        ),
        strict=True,
    ):
        assert got == pytest.approx(want, abs=0.02)
    lo, hi = cand.intervals["frequency_hz"]
    assert lo <= true_mode["frequency_hz"] <= hi
    assert cand.parameters["modal_mass_kg"] == pytest.approx(true_mode["modal_mass_kg"], rel=0.15)
