"""The candidate-effect library: what an ideal model may lack, as small objects with one contract.

Every effect has a `name`, bounded `parameters` (each with a null value, a screening probe and a
physically plausible range), says how it `changes` the model and which residual `signature` it
predicts, and turns parameter values into a model change through exactly one of:

- `elements(values, context)`: force elements for the full model (sim.loop.elements, library
  fidelity), for effects that leave the static equilibrium alone;
- `params(base, values)`: a parameter change (LiftParams.with_overrides), which needs a new settle;
- `sensor(accel, values)`: a post-processing of the accelerometer signal.

`context` gives what an effect's law needs from the model it is added to (the stack's tilt
stiffness). Parameter names carry their units.

Each law fixes some shape the data cannot pin down (how sharp a gap's edges are, where an extra
mass sits). `forms` names stated alternatives to that shape, each physically argued (docs/loop.md,
"Form uncertainty"); the diagnosis refits a selected effect under each and widens its interval to
cover them, because a parameter of the wrong law shape is biased by more than its statistical
interval says. An effect is named `name/form` in a model's effect list to use a form.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sim.loop import elements
from sim.params import LiftParams


@dataclass(frozen=True)
class Parameter:
    name: str
    low: float
    high: float
    probe: float  # typical size, used to screen
    plausible: tuple[float, float]
    null: float = 0.0  # the value at which the effect vanishes
    size: bool = True  # a size parameter (its interval must exclude `null` to accept)
    # the finite-difference step of the fits' Jacobian in this parameter's units, where the
    # fits' default (a fixed share of the bounds) would step across the law's nonlinearity
    fd_step: float | None = None


@dataclass
class EffectContext:
    """What effect laws need from the model they are added to."""

    tilt_stiffness: Callable[[], float]


class CandidateEffect:
    name: ClassVar[str]
    changes: ClassVar[str]
    signature: ClassVar[str]
    parameters: ClassVar[tuple[Parameter, ...]]
    kind: ClassVar[str] = "elements"  # elements | params | sensor
    # True when `signature_present` is a sharp test of its own (a spectral peak the model
    # lacks): such a candidate is fitted whenever it shows, whatever its screening score
    sharp_signature: ClassVar[bool] = False
    data_kinds: ClassVar[tuple[str, ...]] = ("accelerometer",)
    # the law's stated alternative shapes: form name -> what it changes (and why it is plausible)
    forms: ClassVar[dict[str, str]] = {}

    def parameters_for(self, data_kind: str) -> tuple[Parameter, ...]:
        return self.parameters

    def elements(
        self, values: dict[str, float], context: EffectContext, form: str = ""
    ) -> list[Any]:
        return []

    def params(self, base: LiftParams, values: dict[str, float], form: str = "") -> LiftParams:
        return base

    def sensor(self, accel: np.ndarray, values: dict[str, float]) -> np.ndarray:
        return accel

    def signature_present(self, metrics: dict[str, Any]) -> bool:
        """Whether the residual shows this effect's signature where it is a sharp test (most
        signatures are judged by the screening fit itself; see StructuralModeEffect)."""
        return True

    def describe(self) -> dict[str, Any]:
        return {
            "effect": self.name,
            "changes": self.changes,
            "signature": self.signature,
            "parameters": [
                {
                    "name": p.name,
                    "bounds": [p.low, p.high],
                    "plausible": list(p.plausible),
                    "null": p.null,
                }
                for p in self.parameters
            ],
            "forms": dict(self.forms),
        }


class Clearance(CandidateEffect):
    name = "clearance"
    changes = (
        "free play of +-gap in the stack's tilt (worn scissor pins and rollers): the tilt "
        "stiffness is lost inside the gap (a dead zone with corners rounded over 0.2 gap)"
    )
    signature = (
        "pitch frequency falls as the amplitude decays (softening at small amplitude); "
        "a slow tail that the ideal model damps"
    )
    parameters = (Parameter("gap_rad", 0.0, 5e-3, 1e-3, (5e-5, 4e-3)),)
    forms = {
        "sharp": "corners rounded over 0.05 gap (a nearly hard stop: steel pin on steel bore)",
        "gradual": "corners rounded over 0.5 gap (the contact stiffens gradually: worn, "
        "oval bores, compliant bushings)",
    }
    _smoothing = {"": elements.SMOOTHING, "sharp": 0.05, "gradual": 0.5}

    def elements(self, values, context, form=""):  # type: ignore[no-untyped-def]
        return [
            elements.SmoothClearance(
                gap_rad=values["gap_rad"],
                tilt_stiffness_N_m_per_rad=context.tilt_stiffness(),
                smoothing=self._smoothing[form],
            )
        ]


class CoulombFriction(CandidateEffect):
    name = "coulomb_friction"
    changes = "dry friction torque on the stack's tilt (pins, rollers): -T tanh(rate/2e-3 rad/s)"
    signature = (
        "amplitude decays linearly rather than exponentially: the log decrement grows as the "
        "amplitude falls; the motion stops early"
    )
    parameters = (Parameter("torque_N_m", 0.0, 3000.0, 300.0, (5.0, 2500.0)),)
    forms = {
        "stiction": "a static peak 1.3 times the sliding torque, decaying over 10 mrad/s "
        "(steel pins: static friction 1.1-1.5 times kinetic)",
        "soft": "the transition to sliding over 8 mrad/s instead of 2 (pre-sliding "
        "compliance of the pin and its bushing)",
    }

    def elements(self, values, context, form=""):  # type: ignore[no-untyped-def]
        if form == "stiction":
            return [elements.TanhCoulomb(torque_N_m=values["torque_N_m"], static_ratio=1.3)]
        if form == "soft":
            return [elements.TanhCoulomb(torque_N_m=values["torque_N_m"], rate_eps_rad_per_s=8e-3)]
        return [elements.TanhCoulomb(torque_N_m=values["torque_N_m"])]


class QuadraticDampingEffect(CandidateEffect):
    name = "quadratic_damping"
    changes = "amplitude-dependent damping of the tilt: -c2 rate |rate| (orifice-like)"
    signature = "the log decrement is larger at large amplitude (early cycles), ideal later"
    parameters = (Parameter("c2_N_m_s2_per_rad2", 0.0, 2e6, 2e5, (1e3, 1.5e6)),)
    forms = {
        "laminar": "plus a laminar (linear) term equal to the quadratic one at 5 mrad/s, about "
        "a third of the curb test's median tilt rate (an orifice's pressure drop is a Q + b Q^2)",
    }

    def elements(self, values, context, form=""):  # type: ignore[no-untyped-def]
        c2 = values["c2_N_m_s2_per_rad2"]
        c_lin = 5e-3 * c2 if form == "laminar" else 0.0
        return [elements.QuadraticDamping(c2_N_m_s2_per_rad2=c2, c_lin_N_m_s_per_rad=c_lin)]


# a loaded wheel: ~3.5 kN at the 2.5 mm static deflection of thesis 3.5 (issue 2, done-when 2);
# IMPACT's force grows as deflection^1.5, so its tangent is 1.5 x the secant
TYRE_TANGENT_STIFFNESS_N_PER_M = 1.5 * 3.5e3 / 2.5e-3


class TyreHysteresisEffect(CandidateEffect):
    name = "tyre_hysteresis"
    changes = (
        "hysteretic vertical force in each loaded solid tyre against its vertical velocity, "
        "-F tanh(vz/2 mm/s)"
    )
    signature = (
        "extra, amplitude-dependent damping of the vertical (4-7 Hz) bounce and of the rocking "
        "on the tyres; vertical channel first"
    )
    parameters = (Parameter("force_N", 0.0, 1500.0, 150.0, (5.0, 1200.0)),)
    forms = {
        "gradual": "an Iwan model (Iwan, 1966): 16 sliders, each behind a spring, in parallel, "
        "their stiffnesses adding up to the tyre's own tangent stiffness at the static load "
        "(2.1e6 N/m: 1.5 x 3.5 kN / 2.5 mm) and their slip spread up to 2 F / k: small bounces "
        "load it elastically and its loops bend over gradually, as a rubber's do",
        "exponential": "the same Iwan model with its slip travels spread exponentially (mean "
        "F / k): the virgin curve F (1 - exp(-k x / F)) of a filled rubber, reaching F more "
        "slowly than the even spread; the slider-strength distribution of a tyre is not known, "
        "and these two bracket its bend-over",
    }

    def elements(self, values, context, form=""):  # type: ignore[no-untyped-def]
        if form in ("gradual", "exponential"):
            return [
                elements.TyreHysteresis(
                    force_N=values["force_N"],
                    elastic_N_per_m=TYRE_TANGENT_STIFFNESS_N_PER_M,
                    iwan_sliders=16,
                    iwan_spread="exponential" if form == "exponential" else "uniform",
                )
            ]
        return [elements.TyreHysteresis(force_N=values["force_N"])]


class TrappedAirEffect(CandidateEffect):
    name = "trapped_air"
    changes = (
        "air in the lift cylinder: a gas spring in series with the oil; the dynamic actuator "
        "stiffness falls by `softening`, stiffer in compression (second-order gas law)"
    )
    signature = (
        "lower vertical-bounce frequency, asymmetric vertical response (compression peaks "
        "larger than extension); pitch nearly untouched"
    )
    parameters = (Parameter("softening", 0.0, 0.95, 0.5, (0.02, 0.9)),)

    def elements(self, values, context, form=""):  # type: ignore[no-untyped-def]
        return [elements.TrappedAir(softening=values["softening"])]


class StructuralModeEffect(CandidateEffect):
    name = "structural_mode"
    changes = (
        "arm flexibility: a secondary fore-aft oscillator on the platform (modal mass, "
        "frequency; damping ratio 2%)"
    )
    signature = "a spectral peak in the longitudinal channel that the model lacks"
    sharp_signature = True
    parameters = (
        Parameter("modal_mass_kg", 0.0, 150.0, 30.0, (1.0, 120.0)),
        # a 0.005 Hz step turns the mode's ringing (about 4 s at 1.5-2 % damping) by 0.13 rad
        # over its decay; the fits' default steps, 2 % and 0.5 % of the bounds (0.21 and 0.05
        # Hz), turned it by 5 and 1.3 rad: across the narrow minimum (session 11, seed 5)
        Parameter("frequency_hz", 1.5, 12.0, 3.0, (1.5, 12.0), size=False, fd_step=0.005),
    )

    forms = {
        "light": "damping ratio 1 % instead of 2 % (a welded steel arm ringing at small "
        "amplitude: 0.5-2 % is typical of welded steel)",
        "heavy": "damping ratio 4 % (pinned and bolted joints add friction damping: 2-5 % is "
        "typical of bolted steel frames)",
    }
    _damping_ratio = {"": 0.02, "light": 0.01, "heavy": 0.04}

    def signature_present(self, metrics: dict[str, Any]) -> bool:
        """An extra mode is a spectral peak the model lacks: without one it is not screened."""
        low, high = self.parameters[1].low, self.parameters[1].high
        peaks = metrics.get("accel_x", {}).get("missing_peaks", [])
        return any(low <= p["frequency_hz"] <= high for p in peaks)

    def elements(self, values, context, form=""):  # type: ignore[no-untyped-def]
        return [
            elements.StructuralMode(
                modal_mass_kg=values["modal_mass_kg"],
                frequency_hz=values["frequency_hz"],
                damping_ratio=self._damping_ratio[form],
            )
        ]


class SensorMisalignment(CandidateEffect):
    name = "sensor_misalignment"
    kind = "sensor"
    changes = (
        "the accelerometer is turned on its mount by roll, pitch and yaw angles (its bias is "
        "fitted with every model, as a nuisance)"
    )
    signature = (
        "the vertical bounce appears in the longitudinal and lateral channels, and the "
        "longitudinal response in the lateral one (cross-axis coupling in phase)"
    )
    # yaw since session 9: a mount turns about all three axes, and without it the fore-aft
    # response that a yawed sensor shows in its lateral channel went into the roll (seed 1 of
    # session 8: roll 12.7 mrad, 95 % 10.5-14.9, for a true 16.1 with 8.7 mrad of yaw); a
    # rotation of the output, so it costs no simulation. Probe 0: the screen scales the pitch
    parameters = (
        Parameter("pitch_rad", -0.06, 0.06, 0.02, (-0.05, 0.05)),
        Parameter("roll_rad", -0.06, 0.06, 0.02, (-0.05, 0.05)),
        Parameter("yaw_rad", -0.06, 0.06, 0.0, (-0.05, 0.05)),
    )

    def sensor(self, accel, values):  # type: ignore[no-untyped-def]
        return rotate_sensor(accel, values["roll_rad"], values["pitch_rad"], values["yaw_rad"])


class MassOffset(CandidateEffect):
    name = "mass_offset"
    kind = "params"
    data_kinds = ("accelerometer", "cg_table")
    changes = (
        "an unmodelled mass on the platform (tools, a different load), and for CG tables a "
        "vertical offset of the chassis's CM from Table 1"
    )
    signature = (
        "pitch and vertical frequencies both shift (not as a stiffness change does); CG error "
        "growing with height (platform mass) or constant (chassis CM)"
    )
    parameters = (Parameter("platform_mass_offset_kg", -100.0, 150.0, 40.0, (-90.0, 140.0)),)
    cg_parameters = (
        Parameter("platform_mass_offset_kg", -100.0, 150.0, 40.0, (-90.0, 140.0)),
        Parameter("chassis_cg_z_offset_m", -0.06, 0.06, -0.01, (-0.05, 0.05)),
    )

    forms = {
        "forward": "the mass sits 0.3 m ahead of the platform's CM (the deck runs 0.8 m behind "
        "to 1.7 m ahead of its centre; a load is rarely at the CM)",
        "rearward": "the mass sits 0.3 m behind the platform's CM",
    }
    _lever_m = {"": 0.0, "forward": 0.3, "rearward": -0.3}

    def parameters_for(self, data_kind: str) -> tuple[Parameter, ...]:
        return self.cg_parameters if data_kind == "cg_table" else self.parameters

    def params(self, base, values, form=""):  # type: ignore[no-untyped-def]
        parts = base.to_dict()["parts"]
        plat = parts["main_platform_and_extension"]
        dm = values.get("platform_mass_offset_kg", 0.0)
        scale = (plat["mass_kg"] + dm) / plat["mass_kg"]
        overrides: dict[str, Any] = {
            "parts.main_platform_and_extension.mass_kg": plat["mass_kg"] + dm,
            "parts.main_platform_and_extension.inertia_kg_m2": [
                i * scale for i in plat["inertia_kg_m2"]
            ],
        }
        lever = self._lever_m[form]
        if lever:
            cm = list(plat["cm_m"])
            cm[0] = (plat["mass_kg"] * cm[0] + dm * (cm[0] + lever)) / (plat["mass_kg"] + dm)
            overrides["parts.main_platform_and_extension.cm_m"] = cm
        dz = values.get("chassis_cg_z_offset_m", 0.0)
        if dz:
            cm = list(parts["base"]["cm_m"])
            cm[2] += dz
            overrides["parts.base.cm_m"] = cm
        return base.with_overrides(overrides)


def rotate_sensor(accel: np.ndarray, roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Specific force seen by a sensor rotated from the platform axes by Rz(yaw)Ry(pitch)Rx(roll):
    f_sensor = R^T f_platform."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    rot = rz @ ry @ rx
    return accel @ rot  # rows: (R^T f)^T = f^T R


def resolve(name: str) -> tuple[CandidateEffect, str]:
    """The library effect and form of an effect-list name (`name` or `name/form`)."""
    base, _sep, form = name.partition("/")
    effect = LIBRARY[base]
    if form and form not in effect.forms:
        raise KeyError(f"{base} has no form {form!r} (forms: {', '.join(effect.forms)})")
    return effect, form


LIBRARY: dict[str, CandidateEffect] = {
    e.name: e
    for e in (
        Clearance(),
        CoulombFriction(),
        QuadraticDampingEffect(),
        TyreHysteresisEffect(),
        TrappedAirEffect(),
        StructuralModeEffect(),
        SensorMisalignment(),
        MassOffset(),
    )
}
EFFECT_NAMES = tuple(LIBRARY)
