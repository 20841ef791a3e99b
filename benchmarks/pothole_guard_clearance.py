"""The pothole validation test against the guard's height above the road, which the thesis does
not give (issue 2, done-when 3's open lateral frequency; docs/model.md, "Open: the pothole's
lateral oscillation").

    .venv/bin/python benchmarks/pothole_guard_clearance.py [--clearances-mm 10,15,19,22,25]
        [--ratio 1] [--duration 8] [--dt 1e-3]

For each guard clearance: the pothole response of sim.validation (full height, rated load,
0.29 m/s, the right front wheel into the pothole); its lateral and pitch frequency metrics as
`scissorlift response pothole` reports them, and its logarithmic decrement (thesis 4.1: 0.26
model, 0.17 measured, "similar"); the greatest base roll; the least summed load on the left
(+Y) wheels (zero: both off the road); the platform's greatest sideways excursion.

The estimate in use is 25 mm (sim.validation.PPD_HEIGHT_M). It sits on the model's own pothole
tip-over threshold at SR 1 (25.25 mm, `scissorlift threshold pothole --ratio 1`): the base
leans onto the guard, and the record shows a lean, not an oscillation. The lateral frequency is
a prediction, so the estimate is not chosen on this table. What the table shows is that the
guard's height decides whether the test has an oscillation to measure.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sim.params import LiftParams
from sim.provenance import provenance
from sim.validation import PPD_HEIGHT_M, analyse_response, build_test, record_test


def roll_deg(q: np.ndarray) -> np.ndarray:
    """Roll about the body X axis from (x, y, z, w) quaternions, deg."""
    x, y, z, w = q.T
    return np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))


def run(clearance_m: float, ratio: float, duration_s: float, dt: float) -> dict[str, float]:
    params = LiftParams.default().with_overrides({"stiffness_ratio": ratio})
    model = build_test("pothole", params, 0.29, dt, ppd_clearance_m=clearance_m)
    base_roll: list[float] = []

    def sample_roll(i: int) -> None:
        if i % 10 == 0:
            q = model.p.getBasePositionAndOrientation(model.base_id)[1]
            base_roll.append(float(roll_deg(np.array([q]))[0]))

    series = record_test(model, duration_s, sample_roll)
    gravity = np.array(model.gravity)
    model.close()
    result = analyse_response("pothole", series, gravity, provenance(params, dt))
    left = series["wheel_fl_N"] + series["wheel_rl_N"]  # both off the road: zero
    y = series["platform_y_m"]
    return {
        "lateral_frequency_hz": result.metrics.get("lateral_frequency_hz", float("nan")),
        "pitch_frequency_hz": result.metrics.get("pitch_frequency_hz", float("nan")),
        "log_decrement": result.metrics.get("log_decrement", float("nan")),
        "max_base_roll_deg": float(np.max(np.abs(base_roll))),
        "min_left_wheels_load_N": float(left.min()),
        "max_platform_y_excursion_m": float(np.max(np.abs(y - y[0]))),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clearances-mm", default="10,15,19,22,25")
    ap.add_argument("--ratio", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=8.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    args = ap.parse_args()
    print(f"pothole test, SR {args.ratio:g}, {args.duration:g} s at dt {args.dt:g} s; "
          f"the estimate in use: {PPD_HEIGHT_M * 1e3:g} mm; bands: lateral 0.53-0.61 Hz, "
          "pitch near 1.0 Hz")  # fmt: skip
    print(f"{'guard_mm':>8s} {'lateral_hz':>10s} {'pitch_hz':>8s} {'base_roll_deg':>13s} "
          f"{'min_left_wheels_N':>17s} {'platform_y_m':>12s} {'log_dec':>7s} "
          f"{'wall_s':>6s}")  # fmt: skip
    for mm in (float(c) for c in args.clearances_mm.split(",")):
        started = time.perf_counter()
        r = run(mm / 1e3, args.ratio, args.duration, args.dt)
        wall_s = time.perf_counter() - started
        print(f"{mm:8.1f} {r['lateral_frequency_hz']:10.3f} {r['pitch_frequency_hz']:8.3f} "
              f"{r['max_base_roll_deg']:13.2f} {r['min_left_wheels_load_N']:17.0f} "
              f"{r['max_platform_y_excursion_m']:12.3f} {r['log_decrement']:7.3f} "
              f"{wall_s:6.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
