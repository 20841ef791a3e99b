"""Fall arrest (thesis 3.8, 4.6): a lanyard force history pulls down on the top rail of the
unloaded platform. Outcome: the greatest rear-wheel lift height, mm, and whether the lift tipped.

The force acts along -Z at mid-span of the top rail at the deck's front end (deployed extension,
where a worker falling over the front rail hangs), 1.05 m above the floor. The histories are the
rebuilt 1.83 m and 3.35 m drops (sim.scenarios.lanyard) or a user's CSV; past its last sample the
history holds its last value (a hanging worker keeps pulling; dropping to zero would release the
rail with an impulse that never happened). Rear-wheel lift is the
clearance between each rear wheel's lowest point and the road, averaged over the two rear wheels
(the load is symmetric). Tip-over criterion: the CG passes over the front wheels' ground line.

The model steps at the scenario's time step / STEP_DIVISOR. A shipped pulse outweighs the unloaded
lift: at SR 10 all four wheels leave the road for a moment and outer frame 1's rollers strike
their hold-down across the 2 mm play, a train of impacts a fixed step resolves only to first
order. At 1 ms the rear-wheel lift moved 1.2-4 % when the step halved (SR 1 and 10; issue 3 allows
1 %), at 1/8 ms at most 0.9 % (session 15, benchmarks/time_step_halving.py). The other four
scenarios move far less than their allowance at 1 ms and keep it.
"""

from __future__ import annotations

import math

import numpy as np

from sim import analysis, iso16368
from sim.assembly import settled_lift
from sim.force_history import parse_force_csv
from sim.limits import InputError
from sim.model import ExternalLoad, Record
from sim.scenarios import lanyard
from sim.scenarios.common import (
    Options,
    ThresholdResult,
    Timer,
    TippingAxis,
    scenario_provenance,
)

AFTER_PULSE_S = 3.0
STEP_DIVISOR = 8  # the model's step is the scenario's time step / 8 (docstring)
OUTPUT_RATE_HZ = 200.0
CRITERION = "outcome: greatest rear-wheel lift; tipped if the CG passes over the front wheels' line"


def force_point(params: object) -> tuple[float, float, float]:
    g = params.geometry  # type: ignore[attr-defined]
    return (g["platform_front_end_x_m"], 0.0, g["guardrail_top_above_floor_m"])


def history(options: Options) -> tuple[np.ndarray, str]:
    """The force history: a user's CSV, the shipped elastic lanyard of the drop, or, given
    `absorber_force_n`, the same drop arrested through an energy absorber deploying at it."""
    text = options.extra.get("force_csv")
    absorber = options.extra.get("absorber_force_n")
    if text and absorber is not None:
        raise InputError("absorber_force_n", absorber, "none together with force_csv")
    if text:
        return parse_force_csv(str(text)), "user CSV"
    drop = float(options.extra.get("drop_height_m", 1.83))
    if absorber is None:
        return lanyard.shipped_history(drop), f"rebuilt {drop} m drop (sim.scenarios.lanyard)"
    a = lanyard.arrest(lanyard.check_shipped_drop(drop), float(absorber))
    return a.rows, (
        f"rebuilt {drop} m drop, energy absorber deploying at {float(absorber):.0f} N, "
        f"torn {a.torn_m:.3f} m (sim.scenarios.lanyard.arrest)"
    )


def run(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=False)
    rows, source = history(options)
    times, forces = rows[:, 0] - rows[0, 0], rows[:, 1]
    g = params.geometry
    x, y, above = force_point(params)
    model_dt = options.time_step_s / STEP_DIVISOR
    model = settled_lift(params, options.platform_height_m, model_dt)
    model.external_loads.append(
        ExternalLoad(
            model.platform_point_local(x, y, above),
            lambda t: (0.0, 0.0, -float(np.interp(t, times, forces, left=0.0, right=forces[-1]))),
        )
    )
    front_x = g["wheel_centre_x_m"] + g["wheelbase_m"] / 2
    axis = TippingAxis((front_x, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))
    radius = g["wheel_radius_m"]
    model.record = Record()
    duration = float(times[-1]) + AFTER_PULSE_S
    every = max(1, int(round(0.005 / model.dt)))
    lift_mm, tipped, least = 0.0, False, math.inf
    for i in range(1, int(round(duration / model.dt)) + 1):
        model.step()
        if i % every:
            continue
        wheels = model.wheel_points()
        clearance = 0.5 * ((wheels[2][2] - radius) + (wheels[3][2] - radius))
        lift_mm = max(lift_mm, clearance * 1e3)
        rise = axis.height_margin_m(model.centre_of_gravity())
        least = min(least, rise)
        if not math.isfinite(rise):
            break
        if rise < 0.0:
            tipped = True
            break
    series = model.record.arrays()
    gravity = np.array(model.gravity)
    simulated_s = model.steps_taken * model.dt
    model.close()
    ok = math.isfinite(least)
    timeseries = _timeseries(series, gravity) if ok else None
    h = options.platform_height_m
    rigid = iso16368.fall_arrest_rear_lift_mm(params, times, forces, (x, h + above), duration, h)
    return ThresholdResult(
        scenario="fall-arrest",
        stiffness_ratio=options.stiffness_ratio,
        threshold=round(lift_mm, 3) if ok else None,
        unit="mm",
        simulations=1,
        wall_s=timer.elapsed_s,
        iso16368_rigid=round(rigid, 3),
        criterion=CRITERION,
        success=ok,
        message="ok" if ok else "simulation diverged",
        details={
            "simulated_s": round(simulated_s, 3),
            "tipped": tipped,
            "least_cg_rise_to_tip_m": least,
            "force_source": source,
            "peak_force_N": float(forces.max()),
            "force_point_m": [x, y, above],
            "model_time_step_s": model_dt,
        },
        provenance=scenario_provenance(
            params,
            options,
            scenario="fall-arrest",
            force_source=source,
            model_time_step_s=model_dt,
        ),
        timeseries=timeseries,
    )


def _timeseries(series: dict[str, np.ndarray], gravity: np.ndarray) -> dict[str, list[float]]:
    """Platform accelerometer (specific force, sensor axes) and the input force, at 200 Hz."""
    t = series["t_s"]
    vel = np.column_stack([series["sensor_vx"], series["sensor_vy"], series["sensor_vz"]])
    quat = np.column_stack([series["qx"], series["qy"], series["qz"], series["qw"]])
    f = analysis.accelerometer(t, vel, quat, gravity)
    step = max(1, int(round(1.0 / (OUTPUT_RATE_HZ * (t[1] - t[0])))))
    return {
        "t_s": t[::step].tolist(),
        "accel_x_m_per_s2": f[::step, 0].tolist(),
        "accel_y_m_per_s2": f[::step, 1].tolist(),
        "accel_z_m_per_s2": f[::step, 2].tolist(),
        "input_force_N": (-series["ext_fz_N"][::step]).tolist(),
    }
