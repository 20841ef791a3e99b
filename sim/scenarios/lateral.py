"""Lateral force (thesis 3.8, 4.3): a horizontal -Y force at mid-span of the top guardrail.

Criterion: wheel lift-off. The force is raised until the summed normal force of the +Y wheels
reaches zero. Beyond lift-off the overturning moment the force must supply only falls (the CG
moves toward the tipping line as the lift rolls), so under a held force lift-off is rollover.

The force acts at the mid-length of the deck's side rail (main deck plus the deployed extension,
x = 0.45 m), at the rail top (1.05 m above the floor), on the +Y side, always horizontal. As for
the tilt table: a quasi-static preload (40% of the rigid ISO force) with settling damping, then a
slow ramp (5 N/s); the threshold is read from a line through the high-side load just before zero.
The tyres stick to the floor (friction 1.0 with a stick anchor): the thesis gives no value, and with
its default 0.04 the lift would slide sideways at ~560 N before tipping at high stiffness ratios.
"""

from __future__ import annotations

from sim import iso16368
from sim.assembly import settled_lift
from sim.model import ExternalLoad
from sim.scenarios.common import (
    Options,
    ThresholdResult,
    Timer,
    ramp_result,
    ramp_threshold,
    scenario_provenance,
)

# coarse is 10 N/s: 25 N/s read up to +1.1 % off the static lift-off, 10 N/s at most +0.23 %
RAMP_N_PER_S = {"coarse": 10.0, "normal": 5.0, "fine": 2.5}
PRELOAD_FRACTION = 0.4
MAX_FORCE_N = 3000.0
CRITERION = (
    "high-side (+Y) wheels' summed normal force reaches zero under the held lateral force "
    "(lift-off; past it the required force falls, so the lift rolls over)"
)


def force_point(params: object) -> tuple[float, float, float]:
    """(x, y, height above the floor) of the push: side top rail, mid-span, +Y side."""
    g = params.geometry  # type: ignore[attr-defined]
    x = 0.5 * (g["platform_rear_end_x_m"] + g["platform_front_end_x_m"])
    return (x, g["platform_half_width_m"], g["guardrail_top_above_floor_m"])


def run(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=True, high_friction=True)
    x, y, above = force_point(params)
    rigid_n = iso16368.lateral_overturning_n(params, above, options.platform_height_m)
    rate = float(options.extra.get("ramp_n_per_s", RAMP_N_PER_S[options.resolution]))
    model = settled_lift(params, options.platform_height_m, options.time_step_s)
    state = {"force": 0.0}
    model.external_loads.append(
        ExternalLoad(model.platform_point_local(x, y, above), lambda t: (0.0, -state["force"], 0.0))
    )
    preload = PRELOAD_FRACTION * rigid_n

    def push(force_n: float) -> None:
        state["force"] = force_n

    force, simulated_s = ramp_threshold(model, push, preload, rate, MAX_FORCE_N, 20.0)
    details = {
        "simulated_s": round(simulated_s, 3),
        "ramp_n_per_s": rate,
        "preload_n": round(preload, 2),
        "force_point_m": [x, y],
    }
    prov = scenario_provenance(params, options, scenario="lateral", ramp_n_per_s=rate)
    return ramp_result(
        "lateral", options, force, 2, "N", rigid_n, CRITERION, f"{MAX_FORCE_N} N", timer,
        details, prov,
    )  # fmt: skip
