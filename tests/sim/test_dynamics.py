"""Dynamic validation (thesis 4.1) and numerics: energy, time-step convergence, determinism."""

import hashlib
import json
import subprocess
import sys

import numpy as np
import pytest

from sim.assembly import settled_lift
from sim.model import ExternalLoad
from sim.params import LiftParams
from sim.validation import run_response

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def curb():
    return run_response("curb")


@pytest.fixture(scope="module")
def pothole():
    return run_response("pothole")


def test_curb_pitch_frequency_in_measured_range(curb):
    assert 1.08 <= curb.metrics["pitch_frequency_hz"] <= 1.25


def test_curb_vertical_content_between_4_and_7_hz(curb):
    """Calibrated (the actuator's lever, docs/model.md calibration 3), as the thesis calibrated
    its actuator on this bouncing response; the test keeps it there."""
    assert 4.0 <= curb.metrics["vertical_frequency_hz"] <= 7.0


def test_symmetric_curb_impact_has_no_lateral_response(curb):
    assert curb.metrics["lateral_to_longitudinal_peak_ratio"] < 1e-6


def test_curb_log_decrement_between_020_and_040(curb):
    """A prediction: nothing was tuned on it (docs/model.md). Undriven, the chassis slides under
    the rocking reaction and the road friction damps the pitch to 1.26."""
    assert 0.20 <= curb.metrics["log_decrement"] <= 0.40


def test_drive_holds_the_travel_speed_and_undriven_the_lift_coasts_to_rest(curb):
    """The drive equals the sliding wheels' friction at the travel speed (sim.assembly)."""
    from sim.assembly import set_travel_speed

    speeds = {}
    for driven in (True, False):
        model = settled_lift(LiftParams.default(), 5.8)
        set_travel_speed(model, 0.29, driven=driven)
        for _ in range(1500):
            model.step()
        speeds[driven] = model.base_state().v[0]
        if driven:
            force = model.drive.force_n
        model.close()
    assert speeds[True] == pytest.approx(0.29, rel=0.02)
    assert speeds[False] < 0.1  # friction ~0.038 g decelerates it by ~0.37 m/s^2
    assert force == pytest.approx(0.0389 * 1419.0 * 9.81, rel=0.01)  # mu(0.29) W
    assert curb.metrics["drive_force_N"] == pytest.approx(force, rel=1e-6)  # reported beside


def test_pothole_pitch_near_1hz(pothole):
    assert 0.85 <= pothole.metrics["pitch_frequency_hz"] <= 1.15


@pytest.mark.xfail(
    strict=True, reason="open: no lateral oscillation (the lift leans and stays) vs 0.53-0.61 Hz"
)
def test_pothole_lateral_frequency(pothole):
    assert 0.53 <= pothole.metrics["lateral_frequency_hz"] <= 0.61


def test_pitch_frequency_converges_when_time_step_halves(curb):
    fine = run_response("curb", time_step_s=5e-4)
    coarse_f, fine_f = curb.metrics["pitch_frequency_hz"], fine.metrics["pitch_frequency_hz"]
    assert abs(coarse_f - fine_f) / fine_f < 0.01


def test_accelerometer_reads_plus_g_at_rest(curb):
    az = curb.timeseries["accel_z_m_per_s2"]
    assert np.mean(az[-200:]) == pytest.approx(9.81, abs=0.05)


def _conservative_params() -> LiftParams:
    zero = {f"contacts.{i}.cmax_N_s_per_m": 0.0 for i in (1, 2, 3, 4, 5)}
    for i in (1, 4, 5):
        zero[f"contacts.{i}.mu_static"] = zero[f"contacts.{i}.mu_dynamic"] = 0.0
    for a in "xyz":
        zero[f"bushing.c_trans_N_s_per_m.{a}"] = zero[f"bushing.c_rot_N_m_s_per_deg.{a}"] = 0.0
    zero["actuator.c_N_s_per_m"] = zero["stowed_stop.c_N_s_per_m"] = 0.0
    return LiftParams.default().with_overrides(zero)


def test_energy_is_conserved_with_dampers_and_friction_off():
    """A 300 N lateral pulse on the platform, then 10 s free: the vibration energy stays within
    0.5% of what the pulse put in (at dt = 0.5 ms; 1 ms gives bounded 0.8% fluctuations)."""
    dt = 5e-4
    model = settled_lift(_conservative_params(), 5.8, dt)
    model.external_loads.append(
        ExternalLoad((0, 0, 1.0), lambda t: (0.0, 300.0 if t < 0.2 else 0.0, 0.0))
    )
    for _ in range(int(0.3 / dt)):
        model.step()
    e0 = model.kinetic_energy() + model.potential_energy()
    k0 = model.kinetic_energy()
    drift = []
    for i in range(int(10 / dt)):
        model.step()
        if i % int(0.5 / dt) == 0:
            drift.append(model.kinetic_energy() + model.potential_energy() - e0)
    model.close()
    assert k0 > 1.0
    assert max(abs(d) for d in drift) < 0.005 * k0


def test_same_inputs_give_bit_identical_outputs_in_two_processes():
    code = (
        "import hashlib,json,numpy as np;from sim.validation import run_response;"
        "r=run_response('curb',duration_s=1.5);"
        "print(hashlib.sha256(np.column_stack(list(r.timeseries.values())).tobytes()).hexdigest(),"
        "json.dumps(r.metrics,sort_keys=True))"
    )
    outs = [
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout
        for _ in range(2)
    ]
    assert outs[0] == outs[1] and len(outs[0]) > 64


def test_result_carries_its_provenance(curb):
    prov = curb.provenance
    assert prov["params_hash"] == LiftParams.default().hash
    assert prov["time_step_s"] == 1e-3
    assert prov["engine"].startswith("pybullet 3.2.7")
    assert "+" in prov["code_version"]
    assert LiftParams(prov["params"]).hash == prov["params_hash"]  # rebuildable from the row
    json.dumps(prov)
    assert hashlib.sha256(json.dumps(prov, sort_keys=True).encode()).hexdigest()
