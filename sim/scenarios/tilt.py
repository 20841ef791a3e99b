"""Tilt table (thesis 3.8, 4.2): the road rotates about X until the high-side wheels lose contact.

Criterion: wheel lift-off. The threshold is the road angle at which the summed normal force of the
two high-side (+Y) wheels reaches zero; on a slope the rigid lift is then at its static tipping
point, and a compliant one already past it, so lift-off is where rollover begins.

Rotating the road about X at 0.2 deg/s is done by rotating gravity the other way in the road's
frame: the same loading for a quasi-static tilt (the table's own rotation rate, 3.5 mrad/s, adds
accelerations of ~1e-5 g). To spend the simulated time where it matters, the table is brought to a
pre-angle (60% of the rigid ISO angle) quasi-statically with settling damping on, then released and
tilted at the ramp rate; the threshold is read from that one slow ramp by a straight-line fit of
the high-side load against angle just before it reaches zero. The thesis's high wheel-road
friction is a coefficient of 1.0 with an elastic stick anchor per tyre, so the lift cannot creep
downhill.
"""

from __future__ import annotations

import math

import numpy as np

from sim import iso16368
from sim.assembly import SETTLE_DAMPING, set_damping, settle, settled_lift
from sim.model import LiftModel
from sim.scenarios.common import (
    Options,
    ThresholdResult,
    Timer,
    scenario_provenance,
)

RAMP_DEG_PER_S = {"coarse": 1.0, "normal": 0.2, "fine": 0.1}
PRE_ANGLE_FRACTION = 0.6
MAX_ANGLE_DEG = 15.0
CRITERION = "high-side (+Y) wheels' summed normal force reaches zero (wheel lift-off)"


def _tilt_gravity(model: LiftModel, angle_rad: float) -> None:
    g = model.params.gravity
    model.set_gravity((0.0, -g * math.sin(angle_rad), -g * math.cos(angle_rad)))


def ramp_to_lift_off(
    model: LiftModel, start_deg: float, rate_deg_per_s: float
) -> tuple[float, list[tuple[float, float]]]:
    """Tilt from start_deg at the given rate until the high-side load stays zero; return the
    lift-off angle (deg, from a line fitted to the last samples before zero) and the samples."""
    samples: list[tuple[float, float]] = []
    angle = math.radians(start_deg)
    rate = math.radians(rate_deg_per_s)
    every = max(1, int(round(0.01 / model.dt)))
    i = 0
    while math.degrees(angle) < MAX_ANGLE_DEG:
        angle += rate * model.dt
        _tilt_gravity(model, angle)
        model.step()
        i += 1
        if i % every:
            continue
        wf = model.last_wheel_forces
        high = wf[0] + wf[2]
        samples.append((math.degrees(angle), high))
        if high <= 0.0:
            break
    return lift_off_value(samples, 0.3), samples


def lift_off_value(samples: list[tuple[float, float]], window_width: float) -> float:
    """Control value (angle, force) where the high-side load reaches zero: a least-squares line
    through the positive-load samples of the last `window_width` (at least 5, else the last 20),
    extrapolated to zero load; NaN if the load never reached zero."""
    arr = np.array(samples)
    if len(arr) < 3 or arr[-1, 1] > 0.0:
        return float("nan")
    positive = arr[arr[:, 1] > 0.0]
    window = positive[positive[:, 0] >= positive[-1, 0] - window_width]
    if len(window) < 5:
        window = positive[-20:]
    slope, intercept = np.polyfit(window[:, 0], window[:, 1], 1)
    if slope >= 0:
        return float(arr[-1, 0])
    return float(-intercept / slope)


def run(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=True, high_friction=True)
    rigid_deg = iso16368.slope_overturning_deg(params, options.platform_height_m)
    rate = RAMP_DEG_PER_S[options.resolution]
    if "ramp_deg_per_s" in options.extra:
        rate = float(options.extra["ramp_deg_per_s"])
    model = settled_lift(params, options.platform_height_m, options.time_step_s)
    pre = PRE_ANGLE_FRACTION * rigid_deg
    # quasi-static pre-tilt: gravity turned in 2 s with settling damping on, then settle
    set_damping(model, SETTLE_DAMPING)
    steps = int(round(2.0 / model.dt))
    for i in range(1, steps + 1):
        _tilt_gravity(model, math.radians(pre) * i / steps)
        model.step()
    settle(model, 1.0)
    angle, samples = ramp_to_lift_off(model, pre, rate)
    simulated_s = model.steps_taken * model.dt
    model.close()
    prov = scenario_provenance(
        params, options, scenario="tilt", ramp_deg_per_s=rate, pre_angle_deg=pre
    )
    ok = math.isfinite(angle)
    return ThresholdResult(
        scenario="tilt",
        stiffness_ratio=options.stiffness_ratio,
        threshold=round(angle, 4) if ok else None,
        unit="deg",
        simulations=1,
        wall_s=timer.elapsed_s,
        iso16368_rigid=round(rigid_deg, 4),
        criterion=CRITERION,
        success=ok,
        message="ok" if ok else f"no lift-off up to {MAX_ANGLE_DEG} deg",
        details={
            "simulated_s": round(simulated_s, 3),
            "ramp_deg_per_s": rate,
            "pre_angle_deg": round(pre, 4),
        },
        provenance=prov,
    )
