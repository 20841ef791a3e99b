"""The lift's parameters: thesis Tables 1, 2, 5 and the estimated geometry, validated in one place.

`LiftParams` is immutable and JSON-able. Any value can be overridden by a dotted path
(`{"geometry.track_m": 0.7, "stiffness_ratio": 2}`); the result is validated again and hashed, so
every result can name exactly the parameters that produced it.

Units are SI inside. Table 5's contact stiffnesses are stored as printed (the thesis labels them
N/m) and converted by `contact_law` according to `contact_stiffness_units` (see docs/model.md:
"mmks", the default, reads them as ADAMS MMKS values N/mm^e).
"""

from __future__ import annotations

import copy
import csv
import hashlib
import json
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from typing import Any

from sim.limits import MODEL_TIME_STEP_S, PLATFORM_HEIGHT_M, STIFFNESS_RATIO, InputError

PART_NAMES = (
    "base",
    "inner_scissor_frame_1",
    "outer_scissor_frame_1",
    "inner_scissor_frame_2",
    "outer_scissor_frame_2",
    "inner_scissor_frame_3",
    "outer_scissor_frame_3",
    "inner_scissor_frame_4",
    "outer_scissor_frame_4",
    "actuator_cylinder",
    "actuator_boom",
    "main_platform_and_extension",
    "load_on_main_platform",
    "load_on_extension",
)
LOAD_PARTS = ("load_on_main_platform", "load_on_extension")


def _data(name: str) -> str:
    return resources.files("sim").joinpath("data", name).read_text()


def _load_parts() -> dict[str, dict[str, Any]]:
    lines = [ln for ln in _data("parts.csv").splitlines() if ln and not ln.startswith("#")]
    parts = {}
    for row in csv.DictReader(lines):
        parts[row["name"]] = {
            "cm_m": [float(row["x_mm"]) / 1e3, float(row["y_mm"]) / 1e3, float(row["z_mm"]) / 1e3],
            "mass_kg": float(row["mass_kg"]),
            # Table 1 gives kg mm^2 about the CM (global axes; actuator: local Y along its axis)
            "inertia_kg_m2": [
                float(row[k]) * 1e-6 for k in ("Ixx_kg_mm2", "Iyy_kg_mm2", "Izz_kg_mm2")
            ],
        }
    return parts


def _load_joints() -> list[dict[str, Any]]:
    lines = [ln for ln in _data("joints.csv").splitlines() if ln and not ln.startswith("#")]
    return [dict(row) for row in csv.DictReader(lines)]


def _defaults() -> dict[str, Any]:
    connections = json.loads(_data("connections.json"))
    geometry = {k: v["value"] for k, v in json.loads(_data("geometry.json")).items() if k[0] != "_"}
    return {
        "parts": _load_parts(),
        "joints": _load_joints(),
        "contacts": {str(c["id"]): _strip(c) for c in connections["contacts"]},
        "bushing": _strip(connections["bushings"][0]),
        "actuator": _strip(connections["spring_dampers"][0]),
        "geometry": geometry,
        "contact_stiffness_units": "mmks",
        "stiffness_ratio": 1.0,
        "loads_on": True,
        "gravity_m_per_s2": 9.81,
        # ADAMS contact friction transition velocities (ADAMS defaults: 100 and 1000 mm/s)
        "friction": {"stiction_velocity_m_per_s": 0.1, "transition_velocity_m_per_s": 1.0},
        # stop at stowed: platform rests on the folded stack (linear penalty contact)
        "stowed_stop": {"k_N_per_m": 2.0e7, "c_N_s_per_m": 2.0e4},
        "road_friction_override": None,
        # wheel-road stick spring (N/m per wheel) anchoring each tyre while |F_t| < mu*N: a true
        # static friction for the tilt table and lateral push, where the velocity-based law creeps
        "road_stick_stiffness_N_per_m": None,
    }


def _strip(entry: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in entry.items() if k not in ("note", "location", "count")}


class ParamError(InputError):
    """A parameter override that is unknown or out of range."""


@dataclass(frozen=True)
class ContactLaw:
    """One IMPACT contact in SI: F = k*pen**e + STEP(pen,0,0,d,cmax)*pen_rate (ADAMS IMPACT)."""

    k: float
    exponent: float
    cmax: float
    depth: float
    mu_static: float
    mu_dynamic: float


class LiftParams:
    """Validated, immutable parameter set: `LiftParams.default().with_overrides({...})`."""

    def __init__(self, data: dict[str, Any]):
        self._data = copy.deepcopy(data)
        self._validate()

    @classmethod
    def default(cls) -> LiftParams:
        return cls(_defaults())

    def with_overrides(self, overrides: dict[str, Any] | None = None, **kw: Any) -> LiftParams:
        data = copy.deepcopy(self._data)
        for path, value in {**(overrides or {}), **kw}.items():
            node = data
            keys = path.split(".")
            for key in keys[:-1]:
                if not isinstance(node, dict) or key not in node:
                    raise ParamError(path, value, "a known parameter path")
                node = node[key]
            if not isinstance(node, dict) or keys[-1] not in node:
                raise ParamError(path, value, "a known parameter path")
            node[keys[-1]] = value
        return LiftParams(data)

    def _validate(self) -> None:
        d = self._data
        STIFFNESS_RATIO.check("stiffness_ratio", float(d["stiffness_ratio"]))
        if d["contact_stiffness_units"] not in ("mmks", "si"):
            raise ParamError("contact_stiffness_units", d["contact_stiffness_units"], "mmks or si")
        for name, part in d["parts"].items():
            if part["mass_kg"] <= 0 or min(part["inertia_kg_m2"]) <= 0:
                raise ParamError(f"parts.{name}", part["mass_kg"], "positive mass and inertia")
        for key, value in d["geometry"].items():
            values = value if isinstance(value, list) else [value]
            if any(not isinstance(v, int | float) or v != v for v in values):
                raise ParamError(f"geometry.{key}", value, "finite numbers")
        g = d["geometry"]
        if (
            g["arm_pin_length_m"]
            <= g["level_height_stowed_m"] + (PLATFORM_HEIGHT_M.high - 0.99) / 4
        ):
            raise ParamError(
                "geometry.arm_pin_length_m", g["arm_pin_length_m"], "long enough for 5.8 m"
            )

    # --- access -------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return copy.deepcopy(self._data)

    @cached_property
    def hash(self) -> str:
        blob = json.dumps(self._data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    @property
    def stiffness_ratio(self) -> float:
        return float(self._data["stiffness_ratio"])

    @property
    def loads_on(self) -> bool:
        return bool(self._data["loads_on"])

    @property
    def gravity(self) -> float:
        return float(self._data["gravity_m_per_s2"])

    @property
    def geometry(self) -> dict[str, Any]:
        return self._data["geometry"]

    @property
    def parts(self) -> dict[str, dict[str, Any]]:
        """Parts present in the model (platform loads only when loads_on)."""
        return {
            n: p for n, p in self._data["parts"].items() if self.loads_on or n not in LOAD_PARTS
        }

    @property
    def friction(self) -> dict[str, float]:
        return self._data["friction"]

    @property
    def road_stick_stiffness(self) -> float | None:
        k = self._data.get("road_stick_stiffness_N_per_m")
        return None if k is None else float(k)

    @property
    def stowed_stop(self) -> dict[str, float]:
        return self._data["stowed_stop"]

    def contact_law(self, contact_id: int) -> ContactLaw:
        """Table 5 contact `contact_id` in SI, with the stiffness ratio applied to id 4 (eq. 27)."""
        c = self._data["contacts"][str(contact_id)]
        e = float(c["exponent"])
        k = float(c["k_N_per_m_pow_e"])
        if self._data["contact_stiffness_units"] == "mmks":
            # the table prints k*1000 as if linear (N/mm -> N/m); ADAMS held k in N/mm^e
            k = (k / 1000.0) * 1000.0**e
        cmax = float(c["cmax_N_s_per_m"])
        if contact_id == 4:
            k *= self.stiffness_ratio
            cmax *= self.stiffness_ratio
        mu_s, mu_d = float(c["mu_static"]), float(c["mu_dynamic"])
        override = self._data.get("road_friction_override")
        if contact_id == 1 and override is not None:
            mu_s = mu_d = float(override)
        return ContactLaw(k, e, cmax, float(c["penetration_depth_m"]), mu_s, mu_d)

    def bushing_gains(self) -> tuple[list[float], list[float]]:
        """Eq. 14 diagonal stiffness and damping [x, y, z, rx, ry, rz] in SI (N/m, N m/rad, ...).

        Stiffness ratio scales the Z stiffness and Z damping (thesis 3.8, eq. 27)."""
        b = self._data["bushing"]
        deg = 180.0 / 3.141592653589793
        k = [b["k_trans_N_per_m"][a] for a in "xyz"] + [
            b["k_rot_N_m_per_deg"][a] * deg for a in "xyz"
        ]
        c = [b["c_trans_N_s_per_m"][a] for a in "xyz"] + [
            b["c_rot_N_m_s_per_deg"][a] * deg for a in "xyz"
        ]
        k[2] *= self.stiffness_ratio
        c[2] *= self.stiffness_ratio
        return k, c

    def actuator_gains(self) -> tuple[float, float]:
        a = self._data["actuator"]
        return float(a["k_N_per_m"]), float(a["c_N_s_per_m"])


def check_time_step(dt: float) -> float:
    return MODEL_TIME_STEP_S.check("time_step_s", dt)
