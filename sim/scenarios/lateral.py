"""Lateral force (thesis 3.8, 4.3): a horizontal -Y force at mid-span of the top guardrail.

Two ways to load the lift (option `push`):

- "ramp" (default; what issue 3 specifies): one slow ramp, read at wheel lift-off, the static
  threshold, independent of the ramp rate.
- "step": the least force that, applied at once to the settled lift and then held, rolls it
  over. The thesis "determined [it] by increasing this force until rollover occurred", the words
  it uses for the curb speed and the guard height, which are searched over repeated runs, and
  not the tilt table's "slowly rotated (0.2 deg/sec) ... until the wheels ... lost contact". A
  force applied at once swings the lift past its static deflection, so less force rolls it over
  than a slow ramp needs. The thesis's 416 / 518 / 574 N match this reading, not the ramp's
  (docs/model.md, "Lateral force").

Ramp criterion: wheel lift-off. The force is raised until the summed normal force of the +Y wheels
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
from sim.limits import PUSHES, InputError
from sim.model import ExternalLoad
from sim.scenarios.common import (
    HIGH_SIDE_WHEELS,
    LOW_SIDE_WHEELS,
    Options,
    Search,
    ThresholdResult,
    Timer,
    TippingAxis,
    lift_mass_kg,
    mirrored,
    ramp_result,
    ramp_threshold,
    rock,
    scenario_provenance,
    searched_threshold,
)
from sim.search import Evaluation

# coarse is 10 N/s: 25 N/s read up to +1.1 % off the static lift-off, 10 N/s at most +0.23 %
RAMP_N_PER_S = {"coarse": 10.0, "normal": 5.0, "fine": 2.5}
PRELOAD_FRACTION = 0.4
MAX_FORCE_N = 3000.0
CRITERION = (
    "high-side (+Y) wheels' summed normal force reaches zero under the held lateral force "
    "(lift-off; past it the required force falls, so the lift rolls over)"
)
STEP_CRITERION = (
    "the CG passes over the low-side (-Y) wheels' line under a force applied at once and held "
    "(tipping point passed)"
)
STEP_RESOLUTION_N = {"coarse": 10.0, "normal": 1.0, "fine": 0.5}
STEP_DURATION_S = 8.0  # near the threshold the lift lingers near the tipping point for ~5 s


def force_point(params: object, side: float = 1.0) -> tuple[float, float, float]:
    """(x, y, height above the floor) of the push: side top rail, mid-span, +Y side (side -1:
    the -Y rail, for the mirror check)."""
    g = params.geometry  # type: ignore[attr-defined]
    x = 0.5 * (g["platform_rear_end_x_m"] + g["platform_front_end_x_m"])
    return (x, side * g["platform_half_width_m"], g["guardrail_top_above_floor_m"])


def side_of(options: Options) -> float:
    """+1: pushed from the +Y rail toward -Y (the scenario); -1 mirrored: from the -Y rail toward
    +Y, the +Y wheels carrying it."""
    return -1.0 if mirrored(options) else 1.0


def run(options: Options) -> ThresholdResult:
    push = options.extra.get("push", "ramp")
    if push not in PUSHES:
        raise InputError("push", push, "one of " + ", ".join(PUSHES))
    if push == "step" and "ramp_n_per_s" in options.extra:
        raise InputError("ramp_n_per_s", options.extra["ramp_n_per_s"], "none with push step")
    return run_step(options) if push == "step" else run_ramp(options)


class StepPushRig:
    """The settled lift with its tyres held (as for the ramp), restored for every force tried;
    each run holds the force from t = 0 and watches the CG against the low-side wheels' line.
    `held_tyres=False` leaves the road's own friction (benchmarks/lateral_step.py's probe, which
    then follows the sliding wheels with its own line)."""

    def __init__(self, options: Options, held_tyres: bool = True):
        self.params = options.params(loads=True, high_friction=held_tyres)
        g = self.params.geometry
        side = side_of(options)
        self.force_point = x, y, above = force_point(self.params, side)
        self.model = settled_lift(self.params, options.platform_height_m, options.time_step_s)
        self.state = {"force": 0.0}
        self.model.external_loads.append(
            ExternalLoad(
                self.model.platform_point_local(x, y, above),
                lambda t: (0.0, -side * self.state["force"], 0.0),
            )
        )
        self.snap = self.model.snapshot()
        # the held tyres do not slide, so the line through the low-side contacts stays put
        low_side = (g["wheel_centre_x_m"], -side * g["track_m"] / 2, 0.0)
        self.axis = TippingAxis(low_side, (1.0, 0.0, 0.0), (0.0, side, 0.0))
        self.weight_n = lift_mass_kg(self.model) * self.params.gravity

    def simulate(self, force_n: float) -> Evaluation:
        self.model.restore(self.snap)
        self.state["force"] = force_n
        return rock(self.model, self.axis, force_n, self.weight_n, STEP_DURATION_S, 0.5)


def run_step(options: Options) -> ThresholdResult:
    timer = Timer()
    rig = StepPushRig(options)
    x, y, above = rig.force_point
    rigid_n = iso16368.lateral_overturning_n(rig.params, above, options.platform_height_m)
    prov = scenario_provenance(rig.params, options, scenario="lateral", push="step")
    search = Search(
        scenario="lateral",
        unit="N",
        value_name="force_n",
        guess=(0.6 * rigid_n, 0.85 * rigid_n),
        limits=(50.0, MAX_FORCE_N),
        resolution=STEP_RESOLUTION_N[options.resolution],
        digits=2,
        criterion=STEP_CRITERION,
    )
    details = {"push": "step", "force_point_m": [x, y], "max_duration_s": STEP_DURATION_S}
    return searched_threshold(search, options, rig, rigid_n, prov, timer, details)


def run_ramp(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=True, high_friction=True)
    side = side_of(options)
    x, y, above = force_point(params, side)
    rigid_n = iso16368.lateral_overturning_n(params, above, options.platform_height_m)
    rate = float(options.extra.get("ramp_n_per_s", RAMP_N_PER_S[options.resolution]))
    model = settled_lift(params, options.platform_height_m, options.time_step_s)
    state = {"force": 0.0}
    model.external_loads.append(
        ExternalLoad(
            model.platform_point_local(x, y, above), lambda t: (0.0, -side * state["force"], 0.0)
        )
    )
    preload = PRELOAD_FRACTION * rigid_n

    def push(force_n: float) -> None:
        state["force"] = force_n

    wheels = HIGH_SIDE_WHEELS if side > 0 else LOW_SIDE_WHEELS
    force, simulated_s = ramp_threshold(model, push, preload, rate, MAX_FORCE_N, 20.0, wheels)
    details = {
        "push": "ramp",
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
