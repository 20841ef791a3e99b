"""Synthetic measurements with an undeclared effect (`scissorlift synth`), for testing the loop.

To avoid fitting the generator with itself, the generator differs from what the diagnosis fits:
- the full model at a finer step (1/16 ms; the diagnosis runs at 1 ms and extrapolates its step
  error to zero from 0.5 ms and, in the final fit, 0.25 ms simulations; the generator is finer
  than any of them, and nearer the step-free response than the diagnosis's extrapolation);
- higher-fidelity effect laws (sim.loop.elements: hard gap, LuGre, Dahl, exact gas law, a
  stiffening secondary mode, a three-axis sensor rotation, a mass offset that also moves the CM);
- nominal parameters perturbed by a few percent (stiffness ratio, tyre stiffness and damping);
- a sensor chain: slight misalignment, bias, noise, a causal 4th-order anti-alias filter,
  sampling with timing jitter, 12-bit quantisation, and an unknown trigger offset.

The dataset says nothing of the effect; the truth goes to `truth.json` beside it, which only tests
and the benchmark read.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from sim.limits import InputError
from sim.loop import elements
from sim.loop.dataset import write_dataset
from sim.loop.effects import LIBRARY, rotate_sensor
from sim.loop.residual import sensor_filter
from sim.loop.simulate import ResponseSimulator
from sim.params import LiftParams

# The model's step error is first order down to 1/16 ms (curb, session 13: rms against the
# step-free response, extrapolated from 1/8 and 1/16 ms, 0.088 / 0.043 / 0.022 / 0.011 / 0.0054
# m/s^2 in z at 1 / 0.5 / 0.25 / 0.125 / 0.0625 ms). The diagnosis aims at the step-free response;
# at 0.25 ms (until session 12) the generator sat a quarter of the 1 ms error from it, and the
# trapped air's and structural mode's intervals missed by that (docs/loop.md). At 1/16 ms it sits
# 0.0037 m/s^2 from it, below the diagnosis's own extrapolation error (0.0028-0.0075); a
# 6 s record costs 20 s.
GENERATOR_TIME_STEP_S = 6.25e-5
SAMPLE_RATE_HZ = 200.0
ANTI_ALIAS_HZ = 80.0
ANTI_ALIAS_ORDER = 4  # causal Butterworth, declared in the dataset's sensor block
NOISE_M_PER_S2 = 0.02
BIAS_M_PER_S2 = 0.03
LSB_M_PER_S2 = 4 * 9.80665 / 4096  # 12 bits over +-2 g
JITTER_S = 2e-4
# The generator's lift is settled to rest before the test starts. Until session 10 it settled to
# sim.assembly's 1e-4 J, and every record carried the residual of that settle, 0.0025 / 0.0071
# m/s^2 rms in x / z at nominal parameters (0.80 / 0.62 m/s^2 of signal): a deterministic
# transient no physical effect explains, which biased the vertical parameters (trapped air seeds
# 1 and 4: softening 0.5878 and 0.4141, intervals +-0.15-0.27 %, for 0.5897 and 0.4162; settled
# to rest, 0.5891 and 0.4152, both inside).
GENERATOR_SETTLE_KE_TOL_J = 1e-7
MISALIGNMENT_RAD = math.radians(0.1)
PERTURBATION = 0.03
OUTSIDE_LIBRARY = ("time_delay",)
SYNTH_EFFECTS = (*LIBRARY, *OUTSIDE_LIBRARY, "none")

# realistic sizes: each is noticeable but small against the response (docs/loop.md)
REALISTIC: dict[str, dict[str, float]] = {
    "clearance": {"gap_rad": 1.0e-3},
    "coulomb_friction": {"torque_N_m": 300.0},
    "quadratic_damping": {"c2_N_m_s2_per_rad2": 2.0e5},
    "tyre_hysteresis": {"force_N": 150.0},
    "trapped_air": {"softening": 0.5},
    "structural_mode": {"modal_mass_kg": 30.0, "frequency_hz": 3.2},
    "sensor_misalignment": {"pitch_rad": math.radians(1.5), "roll_rad": math.radians(1.0)},
    "mass_offset": {"platform_mass_offset_kg": 40.0},
    "time_delay": {"gain_N_m_per_rad": 2.0e5, "delay_s": 0.08},
}


def parse_effects(spec: str) -> list[str]:
    names = [n.strip() for n in spec.split(",") if n.strip()]
    for n in names:
        if n not in SYNTH_EFFECTS:
            raise InputError("effect", n, f"one of {', '.join(SYNTH_EFFECTS)}")
    if not names:
        raise InputError("effect", spec, f"one of {', '.join(SYNTH_EFFECTS)}")
    if "none" in names and len(names) > 1:
        raise InputError("effect", spec, "'none' alone, or a comma-separated list of effects")
    return [n for n in names if n != "none"]


def true_values(name: str, rng: np.random.Generator, size: float) -> dict[str, float]:
    """The effect's true parameters: the realistic size times `size`, varied +-20% by seed."""
    values = dict(REALISTIC[name])
    for key in values:
        if key == "frequency_hz":
            values[key] = float(rng.uniform(2.6, 4.2))
        elif key != "delay_s":
            values[key] *= size * float(rng.uniform(0.8, 1.2))
    return values


def _generator_elements(
    name: str, values: dict[str, float], sim: ResponseSimulator
) -> list[elements.Element]:
    if name == "clearance":
        return [elements.HardClearance(values["gap_rad"], sim.tilt_stiffness())]
    if name == "coulomb_friction":
        return [elements.LuGre(torque_N_m=values["torque_N_m"])]
    if name == "quadratic_damping":
        c2 = values["c2_N_m_s2_per_rad2"]
        return [elements.QuadraticDamping(c2, c_lin_N_m_s_per_rad=0.002 * c2)]
    if name == "tyre_hysteresis":
        return [elements.TyreHysteresis(force_N=values["force_N"], dahl_N_per_m=2e6)]
    if name == "trapped_air":
        return [elements.TrappedAir(softening=values["softening"], exact=True)]
    if name == "structural_mode":
        return [
            elements.StructuralMode(
                values["modal_mass_kg"],
                values["frequency_hz"],
                damping_ratio=0.015,
                stiffening_per_m2=200.0,
                substeps=4,
            )
        ]
    if name == "time_delay":
        return [elements.DelayedTiltStiffness(values["gain_N_m_per_rad"], values["delay_s"])]
    return []


def perturbed_params(
    rng: np.random.Generator, stiffness_error: float, loads_on: bool = True
) -> tuple[LiftParams, dict[str, float]]:
    base = LiftParams.default().with_overrides({"loads_on": loads_on})
    data = base.to_dict()
    wheel = data["contacts"]["1"]
    factors = {
        "stiffness_ratio": (1 + float(rng.uniform(-PERTURBATION, PERTURBATION)))
        * (1 + stiffness_error),
        "wheel_stiffness_factor": 1 + float(rng.uniform(-PERTURBATION, PERTURBATION)),
        "wheel_damping_factor": 1 + float(rng.uniform(-PERTURBATION, PERTURBATION)),
    }
    params = base.with_overrides(
        {
            "stiffness_ratio": factors["stiffness_ratio"],
            "contacts.1.k_N_per_m_pow_e": wheel["k_N_per_m_pow_e"]
            * factors["wheel_stiffness_factor"],
            "contacts.1.cmax_N_s_per_m": wheel["cmax_N_s_per_m"] * factors["wheel_damping_factor"],
        }
    )
    return params, factors


def synthesize(
    test: str,
    effect: str,
    seed: int,
    out: str | Path,
    stiffness_error: float = 0.0,
    size: float = 1.0,
    duration_s: float = 6.0,
) -> Path:
    """Write a synthetic accelerometer dataset (and truth.json) into `out`; return its JSON."""
    if not 0.0 <= abs(stiffness_error) <= 0.5:
        raise InputError("stiffness_error", stiffness_error, "-0.5..0.5")
    if not 0.0 < size <= 4.0:
        raise InputError("size", size, "0..4 (times the realistic size)")
    names = parse_effects(effect)
    rng = np.random.default_rng(seed)
    params, factors = perturbed_params(rng, stiffness_error)
    truth_effects: list[dict[str, Any]] = [
        {"effect": n, "parameters": true_values(n, rng, size)} for n in names
    ]
    for entry in truth_effects:
        if entry["effect"] == "mass_offset":
            params = _offset_mass(params, entry["parameters"]["platform_mass_offset_kg"])
    # settled to rest (GENERATOR_SETTLE_KE_TOL_J), as a measured test starts from rest
    sim = ResponseSimulator(
        test, params, 0.29, GENERATOR_TIME_STEP_S, duration_s + 0.1, GENERATOR_SETTLE_KE_TOL_J
    )
    model_elements: list[elements.Element] = []
    for entry in truth_effects:
        model_elements += _generator_elements(entry["effect"], entry["parameters"], sim)
    response = sim.run(model_elements)
    sim.close()
    if not response.success:
        raise RuntimeError(f"generator simulation failed: {response.message}")
    accel = response.accel_m_per_s2
    angles = rng.normal(0.0, MISALIGNMENT_RAD, 3)
    for entry in truth_effects:
        if entry["effect"] == "sensor_misalignment":
            v = entry["parameters"]
            angles += (v["roll_rad"], v["pitch_rad"], math.radians(0.5))
    accel = rotate_sensor(accel, *angles)
    fs_sim = 1.0 / GENERATOR_TIME_STEP_S
    accel = sensor_filter(accel, fs_sim, ANTI_ALIAS_HZ, ANTI_ALIAS_ORDER)
    trigger_s = float(rng.uniform(0.0, 0.01))
    n = int(duration_s * SAMPLE_RATE_HZ)
    t_nominal = np.arange(n) / SAMPLE_RATE_HZ
    t_actual = trigger_s + t_nominal + rng.normal(0.0, JITTER_S, n)
    t_actual = np.clip(t_actual, response.t_s[0], response.t_s[-1])
    bias = rng.normal(0.0, BIAS_M_PER_S2, 3)
    channels = {}
    for i, axis in enumerate("xyz"):
        y = np.interp(t_actual, response.t_s, accel[:, i]) + bias[i]
        y = y + rng.normal(0.0, NOISE_M_PER_S2, n)
        channels[f"accel_{axis}_m_per_s2"] = np.round(y / LSB_M_PER_S2) * LSB_M_PER_S2
    out = Path(out)
    meta = {
        "kind": "accelerometer",
        "title": f"synthetic {test} test, seed {seed}",
        "source": f"scissorlift synth (full model at {GENERATOR_TIME_STEP_S * 1e3:g} ms with an "
        "undeclared effect and a sensor model); see docs/loop.md",
        "conditions": {
            "test": test,
            "speed_m_per_s": 0.29,
            "platform_height_m": 5.8,
            "loads_on": True,
        },
        "sensor": {
            "location_on_platform_m": [0.0, 0.0, 0.0],
            "orientation_rpy_deg": [0.0, 0.0, 0.0],
            "sample_rate_hz": SAMPLE_RATE_HZ,
            "axes": "platform",
            "anti_alias_hz": ANTI_ALIAS_HZ,
            "anti_alias_order": ANTI_ALIAS_ORDER,
            "resolution_m_per_s2": LSB_M_PER_S2,
        },
    }
    path = write_dataset(out, test, meta, {"t_s": t_nominal, **channels})
    truth: dict[str, Any] = {
        "effects": truth_effects,
        "seed": seed,
        "stiffness_error": stiffness_error,
        "size": size,
        "parameter_factors": factors,
        "sensor": {
            "roll_pitch_yaw_rad": [float(a) for a in angles],
            "bias_m_per_s2": [float(b) for b in bias],
            "noise_m_per_s2": NOISE_M_PER_S2,
            "jitter_s": JITTER_S,
            "trigger_offset_s": trigger_s,
        },
        "generator_time_step_s": GENERATOR_TIME_STEP_S,
    }
    (out / "truth.json").write_text(json.dumps(truth, indent=2) + "\n")
    return path


def _offset_mass(params: LiftParams, dm: float) -> LiftParams:
    """Generator's mass offset: dm on the platform, its CM moved 0.1 m forward with it."""
    plat = params.to_dict()["parts"]["main_platform_and_extension"]
    m = plat["mass_kg"]
    cm = list(plat["cm_m"])
    cm[0] = (m * cm[0] + dm * (cm[0] + 0.1)) / (m + dm)
    return params.with_overrides(
        {
            "parts.main_platform_and_extension.mass_kg": m + dm,
            "parts.main_platform_and_extension.cm_m": cm,
            "parts.main_platform_and_extension.inertia_kg_m2": [
                i * (m + dm) / m for i in plat["inertia_kg_m2"]
            ],
        }
    )
