"""What the five scenarios share: the lift they start from, the tipping margin, the result.

Every scenario starts from the lift at full height (5.8 m) with the rated load (thesis 3.8; fall
arrest unloaded), settled to static equilibrium with the pseudo-piston re-adjusted so the platform
is at full height whatever the stiffness ratio.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from sim.assembly import SETTLE_DAMPING, set_damping, settle
from sim.limits import (
    ABSORBER_FORCE_N,
    PLATFORM_HEIGHT_M,
    STIFFNESS_RATIO,
    TIME_STEP_S,
    InputError,
    Range,
)
from sim.model import LiftModel, Vec
from sim.params import LiftParams
from sim.provenance import provenance
from sim.search import Evaluation, SearchFailed, SearchResult, find_threshold

FULL_HEIGHT_M = 5.8
RESOLUTIONS = ("coarse", "normal", "fine")
# tyre-road friction for the scenarios that must not slide (tilt table, lateral push): the thesis
# assigned "a high coefficient of friction" (3.8) without a value; rubber on a rough table ~1.0
HIGH_ROAD_FRICTION = 1.0
# tyre tangential stick stiffness per wheel, N/m: solid rubber tyres of this size ~1e6 N/m laterally
# (the value only has to stop creep: lift-off does not depend on where the lift stands)
ROAD_STICK_STIFFNESS_N_PER_M = 1.0e6
# the tyres held as the tilt table and the lateral push hold them
HELD_TYRES = {
    "road_friction_override": HIGH_ROAD_FRICTION,
    "road_stick_stiffness_N_per_m": ROAD_STICK_STIFFNESS_N_PER_M,
}


@dataclass
class ThresholdResult:
    """A scenario's answer at one stiffness ratio, in the unit it names."""

    scenario: str
    stiffness_ratio: float
    threshold: float | None
    unit: str
    simulations: int
    wall_s: float
    iso16368_rigid: float | None
    criterion: str
    success: bool = True
    message: str = "ok"
    details: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    timeseries: dict[str, list[float]] | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {
            "scenario": self.scenario,
            "stiffness_ratio": self.stiffness_ratio,
            "threshold": self.threshold,
            "unit": self.unit,
            "simulations": self.simulations,
            "wall_s": round(self.wall_s, 3),
            "iso16368_rigid": self.iso16368_rigid,
            "criterion": self.criterion,
            "success": self.success,
            "message": self.message,
            "details": self.details,
            "provenance": self.provenance,
        }
        if self.timeseries is not None:
            cols = list(self.timeseries)
            rows = list(zip(*(self.timeseries[c] for c in cols), strict=True))
            out["timeseries"] = {"columns": cols, "data": [[round(v, 6) for v in r] for r in rows]}
        return out


# scenario-specific options and their ranges (None: checked by the scenario itself)
SCENARIO_OPTIONS: dict[str, dict[str, Range | None]] = {
    "tilt": {"ramp_deg_per_s": Range(0.01, 5.0, "deg/s"), "mirrored": None},
    "lateral": {"ramp_n_per_s": Range(0.5, 200.0, "N/s"), "push": None, "mirrored": None},
    "curb": {"curb_height_m": Range(0.01, 0.15, "m")},
    "pothole": {
        "pothole_size_m": Range(0.3, 1.5, "m"),
        "speed_m_per_s": Range(0.05, 2.5, "m/s"),
        "mirrored": None,
    },
    "fall-arrest": {"drop_height_m": None, "force_csv": None, "absorber_force_n": ABSORBER_FORCE_N},
}
DEFAULT_LOADS = {"tilt": True, "lateral": True, "curb": True, "pothole": True, "fall-arrest": False}


@dataclass(frozen=True)
class Options:
    """Validated scenario options: the common ones as fields, scenario-specific ones in `extra`."""

    stiffness_ratio: float
    time_step_s: float
    resolution: str
    overrides: dict[str, Any]
    extra: dict[str, Any]
    platform_height_m: float = FULL_HEIGHT_M
    loads: bool | None = None  # None: the scenario's own default (thesis 3.8)

    @classmethod
    def from_spec(cls, spec: dict[str, Any], scenario: str | None = None) -> Options:
        options = {k: v for k, v in dict(spec.get("options") or {}).items() if v is not None}
        ratio = STIFFNESS_RATIO.check("stiffness_ratio", float(spec.get("stiffness_ratio", 1.0)))
        dt = TIME_STEP_S.check("time_step_s", float(options.pop("time_step_s", 1e-3)))
        resolution = options.pop("resolution", "normal")
        if resolution not in RESOLUTIONS:
            raise InputError("resolution", resolution, "one of coarse, normal, fine")
        height = PLATFORM_HEIGHT_M.check(
            "platform_height_m", float(options.pop("platform_height_m", FULL_HEIGHT_M))
        )
        loads = options.pop("loads", None)
        overrides = dict(options.pop("overrides", None) or {})
        if scenario is not None:
            allowed = SCENARIO_OPTIONS[scenario]
            for key, value in options.items():
                if key not in allowed:
                    names = ", ".join(["time_step_s", "resolution", "platform_height_m", "loads"])
                    names += "".join(f", {k}" for k in allowed)
                    raise InputError(key, value, f"the options of {scenario} are {names}")
                check = allowed[key]
                if check is not None:
                    options[key] = check.check(key, float(value))
            if loads is None:
                loads = DEFAULT_LOADS[scenario]
        return cls(ratio, dt, resolution, overrides, options, height, loads)

    def params(self, loads: bool = True, high_friction: bool = False) -> LiftParams:
        if self.loads is not None:
            loads = bool(self.loads)
        over: dict[str, Any] = {"stiffness_ratio": self.stiffness_ratio, "loads_on": loads}
        if high_friction:
            over.update(HELD_TYRES)
        return LiftParams.default().with_overrides({**over, **self.overrides})


@dataclass(frozen=True)
class TippingAxis:
    """A ground line the lift tips about: a point on it, its direction, and the horizontal unit
    normal pointing to the stable side (where the support polygon lies)."""

    point: Vec
    direction: Vec
    stable_side: Vec

    def geometry(self, cg: Vec) -> tuple[float, float, float]:
        """(d, h, R) of the CG: horizontal distance to the axis toward the stable side, height
        above the axis, and distance from the axis, all in the plane normal to the axis."""
        c = tuple(cg[i] - self.point[i] for i in range(3))
        u = self.direction
        along = sum(c[i] * u[i] for i in range(3))
        perp = tuple(c[i] - along * u[i] for i in range(3))
        d = sum(perp[i] * self.stable_side[i] for i in range(3))
        up = _unit(_cross(self.stable_side, u))
        if up[2] < 0:
            up = (-up[0], -up[1], -up[2])
        h = sum(perp[i] * up[i] for i in range(3))
        return d, h, math.sqrt(d * d + h * h)

    def height_margin_m(self, cg: Vec) -> float:
        """How much higher the CG must rise to stand over the axis (R - h), signed: negative once
        it has passed over (thesis eqs. 1-2 use exactly this rise)."""
        d, h, r = self.geometry(cg)
        return math.copysign(r - h, d)


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(a: Vec) -> Vec:
    n = math.sqrt(sum(v * v for v in a))
    return (a[0] / n, a[1] / n, a[2] / n)


def axis_through(p1: Vec, p2: Vec, towards: Vec) -> TippingAxis:
    """The ground axis through p1 and p2 whose stable side contains the point `towards`."""
    u = _unit((p2[0] - p1[0], p2[1] - p1[1], 0.0))
    n = (-u[1], u[0], 0.0)
    if (towards[0] - p1[0]) * n[0] + (towards[1] - p1[1]) * n[1] < 0:
        n = (-n[0], -n[1], 0.0)
    return TippingAxis((p1[0], p1[1], p1[2]), u, n)


def lift_mass_kg(model: LiftModel, include_loads: bool = True) -> float:
    parts = model.params.parts
    return sum(p["mass_kg"] for n, p in parts.items() if include_loads or not n.startswith("load_"))


def scenario_provenance(params: LiftParams, options: Options, **conditions: Any) -> dict[str, Any]:
    merged = {
        "resolution": options.resolution,
        "platform_height_m": options.platform_height_m,
        "loads": params.loads_on,
        **options.extra,
        **conditions,
    }
    return provenance(params, options.time_step_s, **merged)


class Timer:
    def __init__(self) -> None:
        self.start = time.perf_counter()

    @property
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.start


# --------------------------------------------------------------------------- ramp scenarios
HIGH_SIDE_WHEELS = (0, 2)  # front-left and rear-left: +Y, the side that lifts
LOW_SIDE_WHEELS = (1, 3)  # the side that lifts when a scenario is mirrored (a symmetry check)


def mirrored(options: Options) -> bool:
    """The internal `mirrored` option of tilt, lateral and pothole: run the scenario from the
    lift's other side (a symmetry check; not offered by the API)."""
    value = options.extra.get("mirrored", False)
    if not isinstance(value, bool):
        raise InputError("mirrored", value, "true or false")
    return value


def preload_quasi_statically(
    model: LiftModel, apply: Callable[[float], None], target: float, duration_s: float = 2.0
) -> None:
    """Bring a load (angle, force) from 0 to `target` over `duration_s` with settling damping on,
    then settle: the static equilibrium the slow ramp starts from."""
    set_damping(model, SETTLE_DAMPING)
    steps = int(round(duration_s / model.dt))
    for i in range(1, steps + 1):
        apply(target * i / steps)
        model.step()
    settle(model, 1.0)


def ramp_until_lift_off(
    model: LiftModel,
    apply: Callable[[float], None],
    start: float,
    rate: float,
    limit: float,
    wheels: tuple[int, ...] = HIGH_SIDE_WHEELS,
) -> list[tuple[float, float]]:
    """Raise the load from `start` at `rate` per second until the high-side wheels carry nothing
    (or `limit`); samples (load, summed high-side normal force N) every 10 ms."""
    samples: list[tuple[float, float]] = []
    every = max(1, int(round(0.01 / model.dt)))
    value, i = start, 0
    while value < limit:
        value += rate * model.dt
        apply(value)
        model.step()
        i += 1
        if i % every:
            continue
        wf = model.last_wheel_forces
        samples.append((value, sum(wf[j] for j in wheels)))
        if samples[-1][1] <= 0.0:
            break
    return samples


def lift_off_value(samples: list[tuple[float, float]], window_width: float) -> float:
    """Load where the high-side force reaches zero: a least-squares line through the
    positive-force samples of the last `window_width` (at least 5, else the last 20),
    extrapolated to zero; NaN if the force never reached zero."""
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


def ramp_threshold(
    model: LiftModel,
    apply: Callable[[float], None],
    start: float,
    rate: float,
    limit: float,
    window_width: float,
    wheels: tuple[int, ...] = HIGH_SIDE_WHEELS,
) -> tuple[float, float]:
    """The ramp scenarios' one run: preload to `start` quasi-statically, ramp at `rate` until
    `wheels` lift off (or `limit`), read the lift-off load by a line through the last
    `window_width`, close the model. (value, NaN if no lift-off; simulated seconds, settling
    included)."""
    preload_quasi_statically(model, apply, start)
    samples = ramp_until_lift_off(model, apply, start, rate, limit, wheels)
    simulated_s = model.steps_taken * model.dt
    model.close()
    return lift_off_value(samples, window_width), simulated_s


def ramp_result(
    scenario: str,
    options: Options,
    value: float,
    digits: int,
    unit: str,
    rigid: float,
    criterion: str,
    limit_text: str,
    timer: Timer,
    details: dict[str, Any],
    provenance: dict[str, Any],
) -> ThresholdResult:
    """A ramp scenario's result: one simulation; failed, saying so, if no lift-off came."""
    ok = math.isfinite(value)
    return ThresholdResult(
        scenario=scenario,
        stiffness_ratio=options.stiffness_ratio,
        threshold=round(value, digits) if ok else None,
        unit=unit,
        simulations=1,
        wall_s=timer.elapsed_s,
        iso16368_rigid=round(rigid, digits),
        criterion=criterion,
        success=ok,
        message="ok" if ok else f"no lift-off up to {limit_text}",
        details=details,
        provenance=provenance,
    )


# --------------------------------------------------------------------------- searched scenarios
class Rig(Protocol):
    model: LiftModel

    def simulate(self, x: float) -> Evaluation: ...


@dataclass(frozen=True)
class Search:
    """What a searched scenario (curb, pothole) tells the shared search-and-report code."""

    scenario: str
    unit: str
    value_name: str  # the control value's name in the evaluations list, with its unit
    guess: tuple[float, float]
    limits: tuple[float, float]
    resolution: float
    digits: int
    criterion: str


def searched_threshold(
    search: Search,
    options: Options,
    rig: Rig,
    rigid: float,
    prov: dict[str, Any],
    timer: Timer,
    details: dict[str, Any],
) -> ThresholdResult:
    """Bracket and root-find the rig's margin, close the rig, report (or report the failure)."""
    found: SearchResult | None = None
    message = "ok"
    try:
        found = find_threshold(rig.simulate, *search.guess, search.resolution, *search.limits)
    except (SearchFailed, ValueError) as exc:
        message = str(exc)
    simulated_s = rig.model.steps_taken * rig.model.dt
    rig.model.close()
    out = ThresholdResult(
        scenario=search.scenario,
        stiffness_ratio=options.stiffness_ratio,
        threshold=None,
        unit=search.unit,
        simulations=0,
        wall_s=timer.elapsed_s,
        iso16368_rigid=round(rigid, search.digits),
        criterion=search.criterion,
        success=found is not None,
        message=message,
        details={"simulated_s": round(simulated_s, 3), **details},
        provenance=prov,
    )
    if found is not None:
        out.threshold = round(found.threshold, search.digits)
        out.simulations = found.simulations
        out.details.update(
            {
                f"stable_{search.value_name}": found.stable_below,
                f"tipped_{search.value_name}": found.tipped_at,
            },
            evaluations=[{search.value_name: e.x, "margin_m": e.margin} for e in found.evaluations],
        )
    return out


def rock(
    model: LiftModel, axis: TippingAxis, x: float, weight_n: float, duration_s: float, back_s: float
) -> Evaluation:
    """Run until the CG passes over `axis` (tipped: margin = -KE / weight) or has clearly swung
    back (`back_s` after its closest approach and half-way back): margin = least rise, m."""
    every = max(1, int(round(0.005 / model.dt)))
    start = axis.height_margin_m(model.centre_of_gravity())
    least, t_least = start, model.t
    t0 = model.t
    for i in range(1, int(round(duration_s / model.dt)) + 1):
        model.step()
        if i % every:
            continue
        m = axis.height_margin_m(model.centre_of_gravity())
        if not math.isfinite(m):
            return Evaluation(x, float("nan"), False, {"diverged": True})
        if m < 0.0:
            ke = model.kinetic_energy()
            return Evaluation(x, -ke / weight_n, True, {"tipped_after_s": model.t - t0})
        if m < least:
            least, t_least = m, model.t
        if model.t - t_least > back_s and m > least + 0.5 * (start - least):
            break  # swung back: the dangerous swing is over
    return Evaluation(x, least, False, {"least_rise_m": least, "at_s": t_least - t0})
