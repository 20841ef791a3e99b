"""The thesis's dynamic validation tests (section 4.1): direct curb impact and pothole depression.

Test conditions (thesis 3.2, 4.1): full height 5.8 m, rated loads at the test locations, travel at
0.29 m/s. The lift arrives at the feature already moving and driven: its wheels are rigid to the
base and slide (thesis 3.3), so a drive force equal to their friction at 0.29 m/s keeps the speed
(`model.Drive`). It stays on into the curb (the lift is driven into it) and cuts out when a front
wheel drops into the pothole. Curb height and pothole size are
estimates (docs/model.md); the accelerometer sits on the main platform floor.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim import analysis, terrain
from sim.assembly import set_travel_speed, settled_lift
from sim.limits import (
    RESPONSE_TESTS,
    SPEED_M_PER_S,
    STIFFNESS_RATIO,
    TIME_STEP_S,
    InputError,
    check_spec_keys,
)
from sim.model import LiftModel, Record
from sim.params import LiftParams
from sim.provenance import provenance

CURB_HEIGHT_M = 0.10
POTHOLE_SIZE_M = 0.60
POTHOLE_DEPTH_M = 0.10
PPD_HEIGHT_M = 0.025  # pothole protection device clearance used in the validation test
APPROACH_GAP_M = 0.005
SAMPLE_RATE_HZ = 200.0


@dataclass
class ResponseResult:
    test: str
    success: bool
    message: str
    metrics: dict[str, float]
    timeseries: dict[str, np.ndarray]
    provenance: dict[str, Any] = field(default_factory=dict)

    def to_dict(self, with_timeseries: bool = True) -> dict[str, Any]:
        out: dict[str, Any] = {
            "test": self.test,
            "success": self.success,
            "message": self.message,
            "metrics": self.metrics,
            "provenance": self.provenance,
        }
        if with_timeseries:
            cols = list(self.timeseries)
            data = np.column_stack([self.timeseries[c] for c in cols]) if cols else np.zeros((0, 0))
            out["timeseries"] = {"columns": cols, "data": np.round(data, 6).tolist()}
        return out


def ppd_points(params: LiftParams, clearance_m: float) -> list[tuple[float, float, float]]:
    """Pothole protection device: a bar under each chassis side rail between the wheels
    (geometry pothole_guard_half_width_m), sampled every 5 cm, `clearance_m` above the road
    (base-local, relative to the base CM)."""
    g = params.geometry
    base_cm = params.parts["base"]["cm_m"]
    half = g["wheelbase_m"] / 2 - g["wheel_radius_m"] - 0.05
    xs = np.arange(-half, half + 1e-9, 0.05) + g["wheel_centre_x_m"]
    y = g["pothole_guard_half_width_m"]
    return [
        (float(x) - base_cm[0], s * y - base_cm[1], clearance_m - base_cm[2])
        for x in xs
        for s in (1, -1)
    ]


def build_test(
    test: str,
    params: LiftParams,
    speed: float,
    time_step_s: float,
    ppd_clearance_m: float = PPD_HEIGHT_M,
    settle_ke_tol_j: float = 1e-4,
) -> LiftModel:
    g = params.geometry
    front_x = g["wheel_centre_x_m"] + g["wheelbase_m"] / 2
    if test == "curb":
        road = terrain.curb(front_x + g["wheel_radius_m"] + APPROACH_GAP_M, CURB_HEIGHT_M)
    else:  # right front wheel (y < 0) drops in
        road = terrain.pothole(
            front_x + APPROACH_GAP_M, POTHOLE_SIZE_M, POTHOLE_DEPTH_M, -g["track_m"] / 2
        )
    model = settled_lift(params, 5.8, time_step_s, road, ke_tol_j=settle_ke_tol_j)
    if test == "pothole":
        model.ppd_points_local = ppd_points(params, ppd_clearance_m)
    set_travel_speed(model, speed, release_on_front_drop=test == "pothole")
    return model


def record_test(
    model: LiftModel, duration_s: float, each_step: Callable[[int], None] | None = None
) -> dict[str, np.ndarray]:
    """Step a built test for `duration_s` (or until it diverges or collapses), calling
    `each_step(i)` after step i if given; the model's record as arrays."""
    model.record = Record()
    check_every = max(1, int(round(0.1 / model.dt)))
    for i in range(int(round(duration_s / model.dt))):
        model.step()
        if each_step is not None:
            each_step(i)
        if i % check_every == 0:
            height = model.platform_height()
            if not math.isfinite(height) or height < 0.5:  # diverged or collapsed
                break
    return model.record.arrays()


def run_response(
    test: str,
    params: LiftParams | None = None,
    speed_m_per_s: float = 0.29,
    time_step_s: float = 1e-3,
    duration_s: float = 8.0,
) -> ResponseResult:
    if test not in RESPONSE_TESTS:
        raise InputError("test", test, "curb or pothole")
    SPEED_M_PER_S.check("speed_m_per_s", speed_m_per_s)
    params = params or LiftParams.default()
    model = build_test(test, params, speed_m_per_s, time_step_s)
    drive_n = model.drive.force_n if model.drive is not None else 0.0
    series = record_test(model, duration_s)
    prov = provenance(
        params, time_step_s, test=test, speed_m_per_s=speed_m_per_s, duration_s=duration_s
    )
    model.close()
    result = analyse_response(test, series, np.array(model.gravity), prov)
    if result.success:
        result.metrics["drive_force_N"] = drive_n  # mu(v) x weight, sim.assembly.drive_force_n
    return result


def analyse_response(
    test: str, series: dict[str, np.ndarray], gravity: np.ndarray, prov: dict[str, Any]
) -> ResponseResult:
    t = series["t_s"]
    vel = np.column_stack([series["sensor_vx"], series["sensor_vy"], series["sensor_vz"]])
    quat = np.column_stack([series["qx"], series["qy"], series["qz"], series["qw"]])
    if not np.all(np.isfinite(vel)):
        return ResponseResult(test, False, "simulation diverged", {}, {}, prov)
    f = analysis.accelerometer(t, vel, quat, gravity)
    # resample to the output rate
    step = max(1, int(round(1.0 / (SAMPLE_RATE_HZ * (t[1] - t[0])))))
    t_out, f_out = t[::step], f[::step]
    fs = 1.0 / (t_out[1] - t_out[0])
    wheels = np.column_stack(
        [series[c] for c in ("wheel_fl_N", "wheel_fr_N", "wheel_rl_N", "wheel_rr_N")]
    )
    contact = np.where(np.abs(f_out[:, 0]) > 0.05)[0]
    i0 = int(contact[0]) if len(contact) else 0
    after = slice(i0, None)
    ax, ay, az = (f_out[after, i] for i in range(3))
    pitch_f = analysis.dominant_frequency(ax, fs, (0.3, 3.0))
    dec = analysis.log_decrement(ax, fs, pitch_f)
    fit = analysis.damped_sine_fit(t_out[after], ax, pitch_f)
    early = slice(i0, i0 + int(1.5 * fs))
    vertical_f = analysis.dominant_frequency(f_out[early, 2], fs, (3.0, 12.0))
    lateral_f = analysis.dominant_frequency(ay, fs, (0.2, 3.0))
    ax_peak = float(np.max(np.abs(ax - np.mean(ax))))
    ay_peak = float(np.max(np.abs(ay - np.mean(ay))))
    rear_lift = wheels[:, 2:].min(axis=1)
    metrics = {
        "pitch_frequency_hz": pitch_f,
        "log_decrement": dec.log_decrement,
        "log_decrement_cycles": float(dec.cycles),
        "log_decrement_fit": fit["log_decrement"],
        "pitch_frequency_fit_hz": fit["frequency_hz"],
        "vertical_frequency_hz": vertical_f,
        "lateral_frequency_hz": lateral_f,
        "longitudinal_peak_m_per_s2": ax_peak,
        "lateral_peak_m_per_s2": ay_peak,
        "lateral_to_longitudinal_peak_ratio": ay_peak / ax_peak if ax_peak > 0 else float("nan"),
        "min_rear_wheel_load_N": float(rear_lift.min()),
        "impact_time_s": float(t_out[i0]),
    }
    ts = {
        "t_s": t_out,
        "accel_x_m_per_s2": f_out[:, 0],
        "accel_y_m_per_s2": f_out[:, 1],
        "accel_z_m_per_s2": f_out[:, 2],
    }
    return ResponseResult(test, True, "ok", metrics, ts, prov)


def run_response_job(spec: dict[str, Any]) -> dict[str, Any]:
    """Job-contract wrapper (sim.jobs): spec = {"test", "stiffness_ratio", "options"}."""
    check_spec_keys(spec, ("test", "stiffness_ratio", "options"), "response")
    options = dict(spec.get("options") or {})
    ratio = STIFFNESS_RATIO.check("stiffness_ratio", float(spec.get("stiffness_ratio", 1.0)))
    params = LiftParams.default().with_overrides(
        {"stiffness_ratio": ratio, **options.pop("overrides", {})}
    )
    result = run_response(
        spec.get("test", "curb"),
        params,
        speed_m_per_s=float(options.get("speed_m_per_s", 0.29)),
        time_step_s=TIME_STEP_S.check("time_step_s", float(options.get("time_step_s", 1e-3))),
        duration_s=float(options.get("duration_s", 8.0)),
    )
    return result.to_dict()
