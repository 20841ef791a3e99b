"""Scissor kinematics: where every part, pin and contact point sits at a given platform height.

The stack is ideal (thesis Table 2): four levels of equal pin length L. Inner frame 1's foot is the
fixed pin at the rear (bushings to the base), outer frame 1's foot rolls at the front (contact 4);
the fixed-side pins of all levels stay on one vertical line, the platform is pinned at the rear
(joint 11) to inner frame 4 and rests on outer frame 4's rollers at the front (contact 5).

Pitch angles are rotations about +Y (PyBullet convention: +pitch turns +X toward -Z). An arm
that rises toward the front at arm angle theta has pitch -theta.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.params import LiftParams

# +1: the arm rises toward the rear from its foot (pitch +theta); -1: rises toward the front
ARM_SENSE = {
    "inner_scissor_frame_1": -1,
    "outer_scissor_frame_1": +1,
    "inner_scissor_frame_2": +1,
    "outer_scissor_frame_2": -1,
    "inner_scissor_frame_3": -1,
    "outer_scissor_frame_3": +1,
    "inner_scissor_frame_4": +1,
    "outer_scissor_frame_4": -1,
}


def arm_level(name: str) -> int:
    return int(name[-1])


@dataclass(frozen=True)
class Pose:
    """World pose of one part: CM position (x, y, z) and pitch relative to its Table 1 pose."""

    cm: tuple[float, float, float]
    pitch: float


def rot_y(angle: float, x: float, z: float) -> tuple[float, float]:
    """Rotate the XZ vector (x, z) about +Y by angle (PyBullet sense)."""
    c, s = math.cos(angle), math.sin(angle)
    return c * x + s * z, -s * x + c * z


class Kinematics:
    """Closed-form positions of the ideal stack for an arm angle theta."""

    def __init__(self, params: LiftParams):
        g = params.geometry
        self.params = params
        self.L = float(g["arm_pin_length_m"])
        self.h0 = float(g["level_height_stowed_m"])
        self.z0 = float(g["bottom_pin_z_m"])
        self.floor_offset = float(g["platform_floor_above_top_pin_m"])
        self.theta0 = math.asin(self.h0 / self.L)
        self.x_fixed = float(g["scissor_centre_x_m"]) - 0.5 * self.L * math.cos(self.theta0)
        self.cyl_pin0 = tuple(g["actuator_cylinder_pin_m"])
        self.boom_pin0 = tuple(g["actuator_boom_pin_m"])

    # --- height <-> angle ---------------------------------------------------------------------
    def theta_for_height(self, platform_height: float) -> float:
        rise = (platform_height - self.floor_offset - self.z0) / 4.0
        if not 0.0 < rise < self.L:
            raise ValueError(f"platform height {platform_height} m is not reachable")
        return math.asin(rise / self.L)

    def height_for_theta(self, theta: float) -> float:
        return self.z0 + 4.0 * self.L * math.sin(theta) + self.floor_offset

    # --- pins ---------------------------------------------------------------------------------
    def level_pins(self, level: int, theta: float) -> dict[str, tuple[float, float]]:
        """XZ of the fixed-side foot/head, roller-side foot/head and centre pin of a level."""
        rise = self.L * math.sin(theta)
        x_fix, x_roll = self.x_fixed, self.x_fixed + self.L * math.cos(theta)
        zb, zt = self.z0 + (level - 1) * rise, self.z0 + level * rise
        return {
            "rear_bottom": (x_fix, zb),
            "rear_top": (x_fix, zt),
            "front_bottom": (x_roll, zb),
            "front_top": (x_roll, zt),
            "centre": (0.5 * (x_fix + x_roll), 0.5 * (zb + zt)),
        }

    def arm_ends(self, name: str, theta: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """(foot, head) XZ of an arm."""
        pins = self.level_pins(arm_level(name), theta)
        if ARM_SENSE[name] < 0:  # rises toward the front: foot at the rear
            return pins["rear_bottom"], pins["front_top"]
        return pins["front_bottom"], pins["rear_top"]

    def arm_pitch(self, name: str, theta: float) -> float:
        """Pitch of an arm relative to its Table 1 (stowed) orientation."""
        return ARM_SENSE[name] * (theta - self.theta0)

    def actuator_pins(self, theta: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """XZ of the cylinder pin (on inner frame 1) and the boom pin (on inner frame 3)."""
        out = []
        for arm, pin0 in (
            ("inner_scissor_frame_1", self.cyl_pin0),
            ("inner_scissor_frame_3", self.boom_pin0),
        ):
            c0 = self.level_pins(arm_level(arm), self.theta0)["centre"]
            c = self.level_pins(arm_level(arm), theta)["centre"]
            dx, dz = rot_y(self.arm_pitch(arm, theta), pin0[0] - c0[0], pin0[1] - c0[1])
            out.append((c[0] + dx, c[1] + dz))
        return out[0], out[1]

    def actuator_length(self, theta: float) -> float:
        a, b = self.actuator_pins(theta)
        return math.hypot(b[0] - a[0], b[1] - a[1])

    # --- part poses ---------------------------------------------------------------------------
    def poses(self, theta: float) -> dict[str, Pose]:
        """World CM and pitch of every part at arm angle theta (base and wheels undeflected)."""
        parts = self.params.parts
        out: dict[str, Pose] = {}
        lift = 4.0 * self.L * (math.sin(theta) - math.sin(self.theta0))
        a, b = self.actuator_pins(theta)
        a0, b0 = self.actuator_pins(self.theta0)
        act_pitch = math.atan2(-(b[1] - a[1]), b[0] - a[0]) - math.atan2(
            -(b0[1] - a0[1]), b0[0] - a0[0]
        )
        for name, part in parts.items():
            x, y, z = part["cm_m"]
            if name in ARM_SENSE:
                lvl = arm_level(name)
                c0 = self.level_pins(lvl, self.theta0)["centre"]
                c = self.level_pins(lvl, theta)["centre"]
                pitch = self.arm_pitch(name, theta)
                dx, dz = rot_y(pitch, x - c0[0], z - c0[1])
                out[name] = Pose((c[0] + dx, y, c[1] + dz), pitch)
            elif name == "actuator_cylinder":
                dx, dz = rot_y(act_pitch, x - a0[0], z - a0[1])
                out[name] = Pose((a[0] + dx, y, a[1] + dz), act_pitch)
            elif name == "actuator_boom":
                dx, dz = rot_y(act_pitch, x - b0[0], z - b0[1])
                out[name] = Pose((b[0] + dx, y, b[1] + dz), act_pitch)
            elif name == "base":
                out[name] = Pose((x, y, z), 0.0)
            else:  # platform and its loads translate with the top pin
                out[name] = Pose((x, y, z + lift), 0.0)
        return out

    def centre_of_gravity(self, theta: float) -> tuple[float, float, float]:
        poses = self.poses(theta)
        parts = self.params.parts
        mass = sum(p["mass_kg"] for p in parts.values())
        return tuple(  # type: ignore[return-value]
            sum(parts[n]["mass_kg"] * poses[n].cm[i] for n in parts) / mass for i in range(3)
        )
