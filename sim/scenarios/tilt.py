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

from sim import iso16368
from sim.assembly import settled_lift
from sim.model import LiftModel
from sim.scenarios.common import (
    HIGH_SIDE_WHEELS,
    LOW_SIDE_WHEELS,
    Options,
    ThresholdResult,
    Timer,
    mirrored,
    ramp_result,
    ramp_threshold,
    scenario_provenance,
)

# coarse is 0.4 deg/s, not faster: a faster ramp sets the lightly damped roll ringing and reads
# one phase of it (1 deg/s read up to +2.5 % off the static lift-off, 0.4 deg/s at most +0.9 %;
# docs/model.md, numerical checks)
RAMP_DEG_PER_S = {"coarse": 0.4, "normal": 0.2, "fine": 0.1}
PRE_ANGLE_FRACTION = 0.6
MAX_ANGLE_DEG = 15.0
CRITERION = "high-side (+Y) wheels' summed normal force reaches zero (wheel lift-off)"


def _tilt_gravity(model: LiftModel, angle_rad: float, toward: float = -1.0) -> None:
    g = model.params.gravity
    model.set_gravity((0.0, toward * g * math.sin(angle_rad), -g * math.cos(angle_rad)))


def run(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=True, high_friction=True)
    rigid_deg = iso16368.slope_overturning_deg(params, options.platform_height_m)
    rate = RAMP_DEG_PER_S[options.resolution]
    if "ramp_deg_per_s" in options.extra:
        rate = float(options.extra["ramp_deg_per_s"])
    model = settled_lift(params, options.platform_height_m, options.time_step_s)
    pre = PRE_ANGLE_FRACTION * rigid_deg

    # `mirrored` (internal, a symmetry check): tilt toward +Y and read the -Y wheels' lift-off
    toward, wheels = (1.0, LOW_SIDE_WHEELS) if mirrored(options) else (-1.0, HIGH_SIDE_WHEELS)

    def tilt_to(angle_deg: float) -> None:
        _tilt_gravity(model, math.radians(angle_deg), toward)

    # a line through the last 0.3 deg
    angle, simulated_s = ramp_threshold(model, tilt_to, pre, rate, MAX_ANGLE_DEG, 0.3, wheels)
    details = {
        "simulated_s": round(simulated_s, 3),
        "ramp_deg_per_s": rate,
        "pre_angle_deg": round(pre, 4),
    }
    prov = scenario_provenance(
        params, options, scenario="tilt", ramp_deg_per_s=rate, pre_angle_deg=pre
    )
    return ramp_result(
        "tilt", options, angle, 4, "deg", rigid_deg, CRITERION, f"{MAX_ANGLE_DEG} deg", timer,
        details, prov,
    )  # fmt: skip
