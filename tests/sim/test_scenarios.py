"""The five tip-over scenarios: the job contract, physics checks, and the thesis's Chapter 4.

Thesis comparisons the model does not meet are strict xfails with the reason (docs/model.md,
"Chapter 4 reproduced"): they fail the suite if the model starts meeting them unnoticed.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from sim import statics
from sim.assembly import settled_lift
from sim.limits import InputError
from sim.modes import held_params
from sim.scenarios import lateral, run_threshold
from sim.scenarios.common import Options
from tests.sim.scenario_runs import RATIOS, threshold

pytestmark = pytest.mark.slow

THESIS = {
    "tilt": {0.2: 6.55, 1.0: 7.21, 10.0: 7.39},
    "lateral": {0.2: 416.0, 1.0: 518.0, 10.0: 574.0},
    "curb": {1.0: 1.60, 10.0: 1.72},
    "pothole": {0.2: 21.0, 10.0: 28.5},
}
TOLERANCE = {"tilt": 0.03, "lateral": 0.05, "curb": 0.05, "pothole": 0.07}


# --------------------------------------------------------------------------- contract and input
def test_result_carries_the_contract_and_its_provenance() -> None:
    r = threshold("tilt", 1.0, resolution="coarse")
    assert set(r) >= {
        "scenario", "stiffness_ratio", "threshold", "unit", "simulations", "wall_s",
        "iso16368_rigid", "success", "message", "provenance", "criterion",
    }  # fmt: skip
    assert r["success"] and r["unit"] == "deg" and r["simulations"] == 1
    prov = r["provenance"]
    assert prov["time_step_s"] == 1e-3 and prov["params_hash"] and "pybullet" in prov["engine"]
    assert prov["params"]["stiffness_ratio"] == 1.0


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"scenario": "wobble", "stiffness_ratio": 1.0}, "scenario"),
        ({"scenario": "tilt", "stiffness_ratio": 50.0}, "stiffness_ratio"),
        (
            {"scenario": "tilt", "stiffness_ratio": 1.0, "options": {"resolution": "x"}},
            "resolution",
        ),
        (
            {"scenario": "tilt", "stiffness_ratio": 1.0, "options": {"time_step_s": 0.01}},
            "time_step_s",
        ),
        (
            {"scenario": "fall-arrest", "stiffness_ratio": 1.0, "options": {"drop_height_m": 2}},
            "drop_height_m",
        ),
        ({"scenario": "tilt", "stiffness_ratio": 1.0, "options": {"duration_s": 5}}, "duration_s"),
        (
            {"scenario": "curb", "stiffness_ratio": 1.0, "options": {"curb_height_m": 0.5}},
            "curb_height_m",
        ),
        (
            {"scenario": "lateral", "stiffness_ratio": 1.0, "options": {"platform_height_m": 9}},
            "platform_height_m",
        ),
        (  # overrides belong in options: outside them they were ignored without a word
            {
                "scenario": "tilt",
                "stiffness_ratio": 2.0,
                "overrides": {"road_friction_override": 5},
            },
            "overrides",
        ),
    ],
)
def test_bad_input_names_the_field(spec: dict, field: str) -> None:
    with pytest.raises(InputError) as err:
        run_threshold(spec)
    assert err.value.field == field


def test_a_lower_platform_is_more_stable_and_the_rigid_value_follows() -> None:
    low = threshold("tilt", 1.0, resolution="coarse", platform_height_m=3.0)
    high = threshold("tilt", 1.0, resolution="coarse")
    assert low["threshold"] > high["threshold"] + 1.0
    assert low["iso16368_rigid"] > high["iso16368_rigid"]
    assert low["provenance"]["conditions"]["platform_height_m"] == 3.0


# --------------------------------------------------------------------------- tilt
def test_tilt_threshold_at_the_thesis_ramp_rate_is_quasi_static() -> None:
    """Halving the thesis's 0.2 deg/s ramp moves the threshold by < 0.5 %. (Doubling it to
    0.4 deg/s moves it +0.7 %: 0.1 / 0.2 / 0.4 deg/s give 7.321 / 7.310 / 7.360 deg at SR 1,
    and 7.308 / 7.362 at 0.2 / 0.4 deg/s with the rollers' friction off, so it is not that.)"""
    thesis_rate = threshold("tilt", 1.0)["threshold"]  # 0.2 deg/s
    slower = threshold("tilt", 1.0, ramp_deg_per_s=0.1)["threshold"]
    assert slower == pytest.approx(thesis_rate, rel=0.005)


def test_tilt_threshold_converges_when_the_time_step_halves() -> None:
    full = threshold("tilt", 1.0)["threshold"]
    half = threshold("tilt", 1.0, time_step_s=5e-4)["threshold"]
    assert abs(half - full) < max(2 * 0.01, 0.01 * full)


@pytest.mark.parametrize("ratio", [0.2, 10.0])
def test_the_left_front_wheel_in_the_pothole_tips_at_the_right_ones_guard_height(
    ratio: float,
) -> None:
    """Mirror symmetry in the one asymmetric test: the pothole under the left front wheel (the
    internal mirrored option: the lift then stands on its left rear wheel and the left guard)
    gives the right front wheel's guard height. It involves the guards, the drive's cut-out and
    the terrain on one side only. Session 22: 20.54 / 25.247 / 26.041 mm at SR 0.2 / 1 / 10 both
    ways, in the same number of simulations; with the base's CM 5 mm to +Y, 25.545 and 24.95."""
    usual = threshold("pothole", ratio)
    mirrored = threshold("pothole", ratio, mirrored=True)
    assert mirrored["threshold"] == pytest.approx(usual["threshold"], abs=0.01)
    assert mirrored["simulations"] == usual["simulations"]


@pytest.mark.parametrize("push", ["ramp", "step"])
def test_pushed_from_the_other_rail_the_lift_rolls_over_at_the_same_force(push: str) -> None:
    """Mirror symmetry of the lateral force, SR 0.2 (the softest base connections): pushed from
    the -Y rail toward +Y (internal mirrored option; the -Y wheels lift, or the CG passes over
    the +Y wheels' line) it takes the force pushed from the +Y rail takes. Session 22: 561.37 /
    388.97 N (ramp / step) at SR 0.2 and 689.85 / 586.69 N at SR 10, both ways."""
    given = {} if push == "ramp" else {"push": push}  # as the thesis comparisons ask (cached)
    usual = threshold("lateral", 0.2, **given)
    mirrored = threshold("lateral", 0.2, mirrored=True, **given)
    assert mirrored["threshold"] == pytest.approx(usual["threshold"], abs=0.1)
    assert mirrored["details"]["force_point_m"][1] == -usual["details"]["force_point_m"][1] < 0


@pytest.mark.parametrize("ratio", [0.2, 10.0])
def test_tilting_the_other_way_tips_at_the_same_angle(ratio: float) -> None:
    """Mirror symmetry: the lift is symmetric about its XZ plane, so tilted toward +Y it lifts
    its -Y wheels at the angle at which, tilted toward -Y, it lifts its +Y wheels. It fails if a
    bushing, roller, hold-down or tyre differs from its mirror image, or if PyBullet's solver
    treats the two sides differently (at SR 0.2 the base connections carry most of the lean).
    Session 22: equal to the four digits reported at SR 0.2, 1 and 10."""
    usual = threshold("tilt", ratio)
    mirrored = threshold("tilt", ratio, mirrored=True)
    assert mirrored["threshold"] == pytest.approx(usual["threshold"], abs=1e-3)
    assert mirrored["success"] and usual["success"]
    with pytest.raises(InputError, match="mirrored"):
        threshold("tilt", ratio, mirrored="yes")


def test_tilt_rises_with_stiffness_and_flattens_above_two() -> None:
    values = [threshold("tilt", r)["threshold"] for r in (0.2, 1.0, 2.0, 10.0)]
    assert values == sorted(values)
    assert values[3] - values[2] < 0.5 * (values[2] - values[1]) + 0.5 * (values[1] - values[0])


@pytest.mark.parametrize("scenario", ["tilt", "lateral"])
def test_near_rigid_lift_approaches_the_iso_rigid_value(scenario: str) -> None:
    """Done-when 5: SR at its maximum and tyres 30x stiffer: within 2% of the rigid value."""
    stiff_tyres = {"contacts.1.k_N_per_m_pow_e": 30 * 1.39e6}
    r = threshold(scenario, 20.0, overrides=stiff_tyres)
    nominal = threshold(scenario, 1.0)
    assert r["threshold"] == pytest.approx(r["iso16368_rigid"], rel=0.02)
    assert abs(r["threshold"] - r["iso16368_rigid"]) < abs(
        nominal["threshold"] - nominal["iso16368_rigid"]
    )


# --------------------------------------------------------------------------- lateral
def test_lateral_threshold_does_not_depend_on_the_ramp_rate() -> None:
    slow = threshold("lateral", 1.0)["threshold"]  # 5 N/s
    fast = threshold("lateral", 1.0, ramp_n_per_s=10.0)["threshold"]
    assert fast == pytest.approx(slow, rel=0.01)


def test_lateral_force_and_tilt_share_the_roll_compliance() -> None:
    """Both load the same roll compliance: F H / (W h tan(phi)) stays near 1 (rigid: exactly 1).
    The thesis's own numbers give 0.79 at SR 1 (docs/model.md)."""
    tilt, lateral = threshold("tilt", 1.0), threshold("lateral", 1.0)
    ratio_ours = (lateral["threshold"] / lateral["iso16368_rigid"]) / (
        math.tan(math.radians(tilt["threshold"])) / math.tan(math.radians(tilt["iso16368_rigid"]))
    )
    assert ratio_ours == pytest.approx(1.0, abs=0.06)


def _static_lift_off(ratio: float) -> tuple[float, float]:
    """Tilt deg and lateral force N at lift-off, from sim.statics (no PyBullet step)."""
    params = held_params({"stiffness_ratio": ratio})  # as the tilt and lateral scenarios hold
    model = settled_lift(params, 5.8, 1e-3)
    tilt = statics.tilt_lift_off_deg(model)
    x, y, above = lateral.force_point(params)
    push = statics.lateral_lift_off_n(model, model.platform_point_local(x, y, above))
    model.close()
    return tilt.threshold, push.threshold


@pytest.mark.parametrize("ratio", [0.2, 1.0, 10.0])
def test_tilt_and_lateral_ramps_read_the_static_lift_off(ratio: float) -> None:
    """The ramp readings against the lift-off of a march through static equilibria of the
    two-rigid-body model (sim.statics): no joint, solver, time step, damping or ramp rate. Within
    0.5 %; at SR 1 a lateral ramp of 25 N/s reads 666.0 N, 0.7 % above the static 661.5 N, and
    would fail it."""
    tilt, push = _static_lift_off(ratio)
    assert tilt == pytest.approx(threshold("tilt", ratio)["threshold"], rel=0.005)
    assert push == pytest.approx(threshold("lateral", ratio)["threshold"], rel=0.005)


@pytest.mark.parametrize("ratio", [0.5, 2.0])
def test_coarse_ramps_read_the_static_lift_off_within_one_percent(ratio: float) -> None:
    """The coarse resolution's faster ramps (0.4 deg/s, 10 N/s) at the two ratios where the
    earlier coarse rates (1 deg/s, 25 N/s) read furthest off: tilt +2.24 / +2.50 % and lateral
    force +0.56 / +0.60 % at SR 0.5 / 2, which fail this."""
    tilt, push = _static_lift_off(ratio)
    assert threshold("tilt", ratio, resolution="coarse")["threshold"] == pytest.approx(
        tilt, rel=0.01
    )
    assert threshold("lateral", ratio, resolution="coarse")["threshold"] == pytest.approx(
        push, rel=0.0035
    )


# --------------------------------------------------------------------------- curb
def test_curb_threshold_converges_when_the_time_step_halves() -> None:
    full = threshold("curb", 1.0)
    half = threshold("curb", 1.0, time_step_s=5e-4)
    assert abs(half["threshold"] - full["threshold"]) < max(2 * 0.005, 0.01 * full["threshold"])
    details = full["details"]
    assert details["tipped_speed_m_per_s"] - details["stable_speed_m_per_s"] <= 0.0101
    assert full["simulations"] <= 12  # bracket + Brent, not ~8 bisections after a scan


def test_curb_dynamic_threshold_is_above_the_energy_method() -> None:
    """Eqs. 1-2 put all kinetic energy into the tipping rotation; at impact the lift keeps only
    its angular momentum about the edge, so the dynamic threshold lies above the rigid one."""
    r = threshold("curb", 1.0)
    assert r["threshold"] > r["iso16368_rigid"]


# --------------------------------------------------------------------------- pothole
@pytest.mark.parametrize("scenario", ["lateral", "pothole"])
def test_lateral_and_pothole_rise_with_stiffness_and_flatten_above_two(scenario: str) -> None:
    """Issue 3 done-when 2 over the six ratios: rising at every step, and the rise from SR 2 to
    10 less than half the rise from 0.2 to 2 (lateral 13 against 116 N, pothole 0.6 against
    4.9 mm)."""
    values = dict(zip(RATIOS, (threshold(scenario, r)["threshold"] for r in RATIOS), strict=True))
    rising = list(values.values())
    assert all(a < b for a, b in zip(rising[:-1], rising[1:], strict=True)), values
    assert values[10.0] - values[2.0] < 0.5 * (values[2.0] - values[0.2]), values


# --------------------------------------------------------------------------- the thesis's numbers
def _thesis_cases() -> list:
    known_misses = {
        (
            "tilt",
            0.2,
        ): "ours 6.28 deg, -4.1%: L = 1.54 m (the driven curb test's pitch calibration) "
        "softens the roll at SR 0.2 (6.38 deg at L = 1.50 m)",
        ("lateral", 0.2): "ours ~560 N, the slow ramp's static lift-off: the thesis's numbers "
        "read as a force applied at once (push=step, tested below)",
        ("lateral", 1.0): "ours ~662 N (ramp); push=step gives 525 N",
        ("lateral", 10.0): "ours ~690 N (ramp); push=step gives 587 N",
        ("curb", 1.0): "ours 1.687 m/s, +5.4% (limit 5%): the actuator-lever calibration of "
        "session 5 raised it from 1.675",
        ("pothole", 10.0): "ours ~26.0 mm, -8.6%: the curve flattens above SR 2 below the thesis",
    }
    cases = []
    for scenario, values in THESIS.items():
        for ratio, value in values.items():
            reason = known_misses.get((scenario, ratio))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            cases.append(
                pytest.param(scenario, ratio, value, marks=marks, id=f"{scenario}-{ratio}")
            )
    return cases


@pytest.mark.parametrize(("scenario", "ratio", "value"), _thesis_cases())
def test_threshold_against_the_thesis(scenario: str, ratio: float, value: float) -> None:
    ours = threshold(scenario, ratio)["threshold"]
    assert ours == pytest.approx(value, rel=TOLERANCE[scenario])


# --------------------------------------------------------------------------- lateral, held step
def _step_cases() -> list:
    miss = "ours 389 N, -6.5% (limit 5%): see docs/model.md, lateral force"
    return [
        pytest.param(r, THESIS["lateral"][r], marks=[pytest.mark.xfail(strict=True, reason=miss)])
        if r == 0.2
        else pytest.param(r, THESIS["lateral"][r])
        for r in sorted(THESIS["lateral"])
    ]


@pytest.mark.parametrize(("ratio", "value"), _step_cases())
def test_a_force_applied_at_once_and_held_rolls_the_lift_over_at_the_thesiss_force(
    ratio: float, value: float
) -> None:
    """push=step: the least force that, applied at once and held, rolls the lift over, which is
    how the thesis's wording reads ('increasing this force until rollover occurred', as for the
    searched curb and pothole; docs/model.md, lateral force). Its 416 / 518 / 574 N are within
    5% of this reading at SR 1 and 10; the slow ramp's lift-off is 20-35% above them."""
    assert threshold("lateral", ratio, push="step")["threshold"] == pytest.approx(value, rel=0.05)


def test_a_held_step_tips_below_the_static_lift_off_and_above_half_of_it() -> None:
    """The step swings the lift past the lean it would settle at, so less force tips it than a
    slow ramp lifts its wheels at; a step at most doubles a (damped, linear) response, so more
    than half of it. And it still rises with the stiffness ratio."""
    steps = [threshold("lateral", r, push="step") for r in (0.2, 1.0, 10.0)]
    for step in steps:
        ramp = threshold("lateral", step["stiffness_ratio"])["threshold"]
        assert 0.5 * ramp < step["threshold"] < 0.9 * ramp, (step["threshold"], ramp)
        d = step["details"]
        assert d["push"] == "step" and d["tipped_force_n"] - d["stable_force_n"] <= 1.01
        assert step["criterion"].startswith("the CG passes over the low-side")
    forces = [s["threshold"] for s in steps]
    assert forces == sorted(forces), forces


@pytest.mark.xfail(strict=True, reason="ours 1.57 vs 1.69 m/s: softening lowers it (thesis: not)")
def test_curb_below_unit_stiffness_does_not_change_the_threshold() -> None:
    assert threshold("curb", 0.2)["threshold"] == pytest.approx(
        threshold("curb", 1.0)["threshold"], rel=0.02
    )


# --------------------------------------------------------------------------- machinery
def test_restored_snapshot_continues_bit_identically() -> None:
    from sim.assembly import set_travel_speed
    from sim.scenarios.curb import CurbRig

    rig = CurbRig(Options(1.0, 1e-3, "coarse", {}, {}), 0.10)
    runs = []
    for _ in range(2):
        rig.model.restore(rig.snap)
        set_travel_speed(rig.model, 1.0)
        for _ in range(300):
            rig.model.step()
        runs.append((rig.model.centre_of_gravity(), tuple(rig.model.last_wheel_forces)))
    rig.model.close()
    assert runs[0] == runs[1]


def test_cli_threshold_json_prints_the_interface() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "cli.main", "threshold", "tilt", "--ratio", "1",
         "--resolution", "coarse", "--json"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert set(r) >= {
        "scenario", "stiffness_ratio", "threshold", "unit", "simulations", "wall_s",
        "iso16368_rigid", "provenance",
    }  # fmt: skip
    assert r["scenario"] == "tilt" and r["unit"] == "deg" and 5.0 < r["threshold"] < 9.0


def test_cli_threshold_rejects_a_bad_ratio_naming_it() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "cli.main", "threshold", "curb", "--ratio", "99", "--json"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 2
    assert "ratio" in out.stderr and "0.05..20" in out.stderr
