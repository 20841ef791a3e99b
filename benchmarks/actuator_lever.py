"""The actuator-lever calibration: curb-test vertical content against the pins' spacing.

    .venv/bin/python benchmarks/actuator_lever.py [--factors 1.0,1.1,1.2,1.25,1.3] [--jobs 2]

Both actuator pins sit on their arms' axes (inner frame 1 and inner frame 3). Session 1 put them
half the cylinder's and boom's lengths from the Table 1 CMs (0.561 m and 0.474 m from the arms'
centre pins); that estimate gave 7.66 Hz vertical content in the curb test, against the thesis's
4.08-6.75 Hz (measured, and seen in its model, 4.1). The thesis calibrated its actuator on this
bouncing response (Table 5); its actuator geometry is not given, so we calibrate the one unknown
that sets the actuator's lever, one factor on both pins' distances from the centre pins, and keep
Table 5's 9e7 N/m. Prints, per factor: the lever dl/dH at full height, the stroke from stowed to
5.8 m, and the curb metrics (8 s at 0.29 m/s, SR 1). The adopted factor is 1.25
(sim/data/geometry.json, docs/model.md).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from sim.geometry import Kinematics
from sim.params import LiftParams
from sim.validation import run_response

# session-1 estimate, [x, z] at stowed, m; the arms' centre pins are on x = 0
CYLINDER_PIN_ESTIMATE = (0.5608, 0.5582)  # on inner frame 1
BOOM_PIN_ESTIMATE = (-0.474, 0.7784)  # on inner frame 3


def pins(factor: float, params: LiftParams) -> dict[str, list[float]]:
    g = params.geometry
    z0, h0 = g["bottom_pin_z_m"], g["level_height_stowed_m"]
    c1, c3 = z0 + 0.5 * h0, z0 + 2.5 * h0  # centre pins of levels 1 and 3
    cx, cz = CYLINDER_PIN_ESTIMATE
    bx, bz = BOOM_PIN_ESTIMATE
    return {
        "geometry.actuator_cylinder_pin_m": [cx * factor, c1 + (cz - c1) * factor],
        "geometry.actuator_boom_pin_m": [bx * factor, c3 + (bz - c3) * factor],
    }


def run(factor: float) -> dict[str, Any]:
    params = LiftParams.default()
    params = params.with_overrides(pins(factor, params))
    kin = Kinematics(params)
    th, e = kin.theta_for_height(5.8), 1e-6
    lever = (kin.actuator_length(th + e) - kin.actuator_length(th - e)) / (
        kin.height_for_theta(th + e) - kin.height_for_theta(th - e)
    )
    m = run_response("curb", params, speed_m_per_s=0.29, duration_s=8.0).metrics
    return {
        "factor": factor,
        "lever_dl_dH_at_5p8m": lever,
        "stroke_m": kin.actuator_length(th) - kin.actuator_length(kin.theta0),
        "vertical_frequency_hz": m.get("vertical_frequency_hz", float("nan")),
        "pitch_frequency_hz": m.get("pitch_frequency_hz", float("nan")),
        "log_decrement": m.get("log_decrement", float("nan")),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", default="1.0,1.1,1.2,1.25,1.3")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    factors = [float(f) for f in args.factors.split(",")]
    print("factor  dl/dH@5.8m  stroke_m  vertical_Hz  pitch_Hz  log_dec")
    with ProcessPoolExecutor(args.jobs) as ex:
        for r in ex.map(run, factors):
            print(
                f"{r['factor']:6.3f}  {r['lever_dl_dH_at_5p8m']:10.4f}  {r['stroke_m']:8.3f}"
                f"  {r['vertical_frequency_hz']:11.3f}  {r['pitch_frequency_hz']:8.3f}"
                f"  {r['log_decrement']:7.3f}"
            )


if __name__ == "__main__":
    main()
