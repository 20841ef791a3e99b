"""Direct curb impact (thesis 3.8, 4.4; ISO 16368): both front wheels hit a curb at speed v.

Criterion: passing the tipping point. The lift tips over when its CG passes over the curb edge
(the line the front wheels pivot on); up to there it can still fall back. Each simulation's
margin (sim.search): if the CG never passed, the smallest remaining rise R - h of the CG above the
edge line, m; if it passed, minus the kinetic energy it carried over, as CG height KE/(m g). Both
shrink to zero at the threshold speed, which Brent's method then finds.

The lift arrives already moving, 5 mm from the curb, and driven: its wheels are rigid to the base
and slide (thesis 3.3), so a drive force equal to their friction at v keeps it at v, and stays on
through the impact (`model.Drive`; ISO 16368: the lift is driven into the curb).
"""

from __future__ import annotations

from sim import iso16368, terrain
from sim.assembly import set_travel_speed, settled_lift
from sim.limits import SPEED_M_PER_S
from sim.scenarios.common import (
    Options,
    Search,
    ThresholdResult,
    Timer,
    TippingAxis,
    lift_mass_kg,
    rock,
    scenario_provenance,
    searched_threshold,
)
from sim.search import Evaluation

CURB_HEIGHT_M = 0.10  # estimate; see docs/model.md (the thesis does not give the curb's height)
APPROACH_GAP_M = 0.005
RESOLUTION_M_PER_S = {"coarse": 0.05, "normal": 0.005, "fine": 0.0025}
MAX_DURATION_S = 6.0
CRITERION = "the CG passes over the curb edge the front wheels pivot on (tipping point passed)"


def curb_edge_x(params: object) -> float:
    g = params.geometry  # type: ignore[attr-defined]
    return g["wheel_centre_x_m"] + g["wheelbase_m"] / 2 + g["wheel_radius_m"] + APPROACH_GAP_M


class CurbRig:
    """One settled lift before the curb, restored for every speed the search tries."""

    def __init__(self, options: Options, curb_height_m: float):
        self.params = options.params(loads=True)
        x_face = curb_edge_x(self.params)
        road = terrain.curb(x_face, curb_height_m)
        self.model = settled_lift(self.params, options.platform_height_m, options.time_step_s, road)
        self.snap = self.model.snapshot()
        self.axis = TippingAxis((x_face, 0.0, curb_height_m), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))

    def simulate(self, speed_m_per_s: float) -> Evaluation:
        model, axis = self.model, self.axis
        model.restore(self.snap)
        mass, g = lift_mass_kg(model), self.params.gravity
        set_travel_speed(model, speed_m_per_s)
        return rock(model, axis, speed_m_per_s, mass * g, MAX_DURATION_S, 0.5)


def run(options: Options) -> ThresholdResult:
    timer = Timer()
    params = options.params(loads=True)
    curb_h = float(options.extra.get("curb_height_m", CURB_HEIGHT_M))
    rigid = iso16368.curb_tip_over_speed(params, curb_h, options.platform_height_m)
    prov = scenario_provenance(params, options, scenario="curb", curb_height_m=curb_h)
    search = Search(
        scenario="curb",
        unit="m/s",
        value_name="speed_m_per_s",
        guess=(0.9 * rigid, 1.3 * rigid),
        limits=(0.05, SPEED_M_PER_S.high),
        resolution=RESOLUTION_M_PER_S[options.resolution],
        digits=5,
        criterion=CRITERION,
    )
    rig = CurbRig(options, curb_h)
    return searched_threshold(search, options, rig, rigid, prov, timer, {"curb_height_m": curb_h})
