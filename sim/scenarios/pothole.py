"""Pothole depression (thesis 3.8, 4.5; ISO 16368): the right front wheel drops into a square
pothole at the elevated drive speed while the pothole protection device (PPD) meets the pothole's
leading edge. The control value is the device's height above the road; the threshold is the
height at which rollover begins, mm (the device must stay below it).

Criterion: passing the tipping point. With the right front wheel in the hole the lift stands on
its right rear wheel and the device's front end at the pothole edge; it rolls over once its CG
passes over the line through those two points. Margin as in the curb test (sim.search): the
smallest remaining rise of the CG over that line, or minus the kinetic energy carried over it.

The device is two steel bars under the chassis sides between the wheels (sim.validation.ppd_points)
with the thesis's contact 3 (steel on the road edge). The lift arrives driven (`model.Drive`, as in
the curb test); the drive cuts out when the right front wheel leaves the road.
"""

from __future__ import annotations

from sim import iso16368, terrain
from sim.assembly import set_travel_speed, settled_lift
from sim.params import LiftParams
from sim.scenarios.common import (
    Options,
    Search,
    ThresholdResult,
    Timer,
    axis_through,
    lift_mass_kg,
    mirrored,
    rock,
    scenario_provenance,
    searched_threshold,
)
from sim.search import Evaluation
from sim.validation import ppd_points

POTHOLE_SIZE_M = 0.60  # estimate (docs/model.md); square, as in the thesis's validation test
POTHOLE_DEPTH_M = 0.10
ELEVATED_SPEED_M_PER_S = 0.29  # the lift's top speed above 2.13 m (thesis 3.1)
APPROACH_GAP_M = 0.005
RESOLUTION_MM = {"coarse": 1.0, "normal": 0.1, "fine": 0.05}
MAX_DURATION_S = 4.0
CRITERION = (
    "the CG passes over the line through the right rear wheel and the device's front end at the "
    "pothole edge (tipping point passed)"
)


def layout(
    params: LiftParams, side: float = -1.0
) -> tuple[float, tuple[float, float, float], tuple[float, float]]:
    """(pothole leading-edge x, right rear wheel ground point, device front-right point (x, y));
    side +1 mirrors it: the left front wheel drops, the lift stands on its left rear wheel."""
    g = params.geometry
    x_lead = g["wheel_centre_x_m"] + g["wheelbase_m"] / 2 + APPROACH_GAP_M
    rear = (g["wheel_centre_x_m"] - g["wheelbase_m"] / 2, side * g["track_m"] / 2, 0.0)
    base_cm = params.parts["base"]["cm_m"]
    points = [(p[0] + base_cm[0], p[1] + base_cm[1]) for p in ppd_points(params, 0.0)]
    front = max((p for p in points if p[1] * side > 0), key=lambda p: p[0])
    return x_lead, rear, front


def side_of(options: Options) -> float:
    """-1: the right front wheel drops (the thesis's test); +1 mirrored: the left one."""
    return 1.0 if mirrored(options) else -1.0


class PotholeRig:
    """One settled lift before the pothole, restored for every device height tried."""

    def __init__(self, options: Options, size_m: float):
        self.params = params = options.params(loads=True)
        self.speed_m_per_s = float(options.extra.get("speed_m_per_s", ELEVATED_SPEED_M_PER_S))
        side = side_of(options)
        x_lead, rear, device = layout(params, side)
        road = terrain.pothole(
            x_lead, size_m, POTHOLE_DEPTH_M, side * params.geometry["track_m"] / 2
        )
        self.model = settled_lift(params, options.platform_height_m, options.time_step_s, road)
        self.snap = self.model.snapshot()
        self.axis = axis_through(rear, (x_lead, device[1], 0.0), towards=(0.0, 0.0, 0.0))

    def simulate(self, device_height_mm: float) -> Evaluation:
        model = self.model
        model.restore(self.snap)
        model.ppd_points_local = ppd_points(self.params, device_height_mm / 1e3)
        weight = lift_mass_kg(model) * self.params.gravity
        set_travel_speed(model, self.speed_m_per_s, release_on_front_drop=True)
        return rock(model, self.axis, device_height_mm, weight, MAX_DURATION_S, 0.8)


def run(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=True)
    size = float(options.extra.get("pothole_size_m", POTHOLE_SIZE_M))
    _, _, device = layout(params)
    device_plan = [(device[0], device[1]), (device[0], -device[1])]
    rigid = iso16368.pothole_device_height_mm(params, device_plan, options.platform_height_m)
    prov = scenario_provenance(params, options, scenario="pothole", pothole_size_m=size)
    search = Search(
        scenario="pothole",
        unit="mm",
        value_name="device_height_mm",
        guess=(15.0, 35.0),
        limits=(1.0, POTHOLE_DEPTH_M * 1e3),
        resolution=RESOLUTION_MM[options.resolution],
        digits=3,
        criterion=CRITERION,
    )
    rig = PotholeRig(options, size)
    details = {"pothole_size_m": size, "speed_m_per_s": rig.speed_m_per_s}
    return searched_threshold(search, options, rig, rigid, prov, timer, details)
