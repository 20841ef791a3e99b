"""The rigid-body stability calculations of ISO 16368 for the same lift and geometry.

The standard treats the lift as one rigid body on rigid wheels (thesis 2.1): static overturning on
a slope and under a lateral force (moment balance about the tipping line), and the curb-impact
energy method of thesis eqs. 1-2 (tip-over if m g dz exceeds 1/2 m v^2, dz the rise of the CG to
the tipping position). We add the same rigid reasoning for the pothole (the static tilt the device
allows against the static tipping line) and the fall arrest (a rigid body rocking on its front
wheels under the force history), so every dynamic result has its rigid value beside it.

The rigid lift is the ideal stack of `sim.geometry.Kinematics` at full height: undeflected tyres
(wheel centres at one radius), no joint play. Tipping lines run through the wheels' ground
contact points (track/2 either side, wheelbase/2 fore and aft of the wheel centre).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sim.geometry import Kinematics
from sim.params import LiftParams

FULL_HEIGHT_M = 5.8


@dataclass(frozen=True)
class RigidLift:
    mass_kg: float
    cg_m: tuple[float, float, float]
    half_track_m: float
    front_axle_x_m: float
    rear_axle_x_m: float
    floor_z_m: float
    pitch_inertia_cg_kg_m2: float  # about the Y axis through the CG


def rigid_lift(params: LiftParams, platform_height_m: float = FULL_HEIGHT_M) -> RigidLift:
    kin = Kinematics(params)
    theta = kin.theta_for_height(platform_height_m)
    poses = kin.poses(theta)
    parts = params.parts
    mass = sum(p["mass_kg"] for p in parts.values())
    cg = kin.centre_of_gravity(theta)
    iyy = 0.0
    for name, part in parts.items():
        c = poses[name].cm
        iyy += part["inertia_kg_m2"][1] + part["mass_kg"] * (
            (c[0] - cg[0]) ** 2 + (c[2] - cg[2]) ** 2
        )
    g = params.geometry
    return RigidLift(
        mass_kg=mass,
        cg_m=cg,
        half_track_m=g["track_m"] / 2,
        front_axle_x_m=g["wheel_centre_x_m"] + g["wheelbase_m"] / 2,
        rear_axle_x_m=g["wheel_centre_x_m"] - g["wheelbase_m"] / 2,
        floor_z_m=platform_height_m,
        pitch_inertia_cg_kg_m2=iyy,
    )


def slope_overturning_deg(params: LiftParams, platform_height_m: float = FULL_HEIGHT_M) -> float:
    """Road angle about X at which the high-side wheels unload: tan(phi) = (b - |y_cg|) / z_cg."""
    lift = rigid_lift(params, platform_height_m)
    return math.degrees(math.atan2(lift.half_track_m - abs(lift.cg_m[1]), lift.cg_m[2]))


def lateral_overturning_n(
    params: LiftParams, force_height_above_floor_m: float, platform_height_m: float = FULL_HEIGHT_M
) -> float:
    """Lateral force at the given height above the platform floor that unloads the far wheels:
    F * H = m g (b - |y_cg|)."""
    lift = rigid_lift(params, platform_height_m)
    height = lift.floor_z_m + force_height_above_floor_m
    return lift.mass_kg * params.gravity * (lift.half_track_m - abs(lift.cg_m[1])) / height


def curb_tip_over_speed(
    params: LiftParams, curb_height_m: float, platform_height_m: float = FULL_HEIGHT_M
) -> float:
    """Thesis eqs. 1-2: the speed whose kinetic energy equals m g dz, dz the CG's rise when the
    lift pivots about the curb edge until the CG stands over it. The wheel touches the edge at
    its front, sqrt(r^2 - (r - h)^2) ahead of the wheel centre, at curb height h."""
    lift = rigid_lift(params, platform_height_m)
    r = params.geometry["wheel_radius_m"]
    h = min(curb_height_m, r)
    edge_x = lift.front_axle_x_m + math.sqrt(r * r - (r - h) ** 2)
    d = edge_x - lift.cg_m[0]
    z = lift.cg_m[2] - h
    dz = math.hypot(d, z) - z
    return math.sqrt(2.0 * params.gravity * dz)


def pothole_device_height_mm(
    params: LiftParams,
    device_points: list[tuple[float, float]],
    platform_height_m: float = FULL_HEIGHT_M,
) -> float:
    """Device clearance (mm) at which the rigid lift, its right front wheel over the pothole and
    resting on its pothole protection device, has its CG over the static tipping line through the
    right rear wheel and the device's foremost right point (ISO 16368 depression test, statics).

    The rigid base first rotates about the diagonal left-front / right-rear wheel (the CG lies
    ahead of it) until the device touches; `device_points` are the device's (x, y) in plan."""
    lift = rigid_lift(params, platform_height_m)
    b, xf, xr = lift.half_track_m, lift.front_axle_x_m, lift.rear_axle_x_m
    lf, rr = np.array([xf, b, 0.0]), np.array([xr, -b, 0.0])
    right = [p for p in device_points if p[1] < 0]
    front = max(right, key=lambda p: p[0])
    axis = (rr - lf) / np.linalg.norm(rr - lf)
    cg0 = np.array(lift.cg_m)

    def rotate(v: np.ndarray, angle: float) -> np.ndarray:  # about the diagonal through lf
        rel = v - lf
        rot = (
            rel * math.cos(angle)
            + np.cross(axis, rel) * math.sin(angle)
            + axis * np.dot(axis, rel) * (1 - math.cos(angle))
        )
        return lf + rot

    dev0 = np.array([front[0], front[1], 0.0])
    sense = 1.0 if rotate(dev0, 1e-3)[2] < 0 else -1.0  # the sense that lowers the right front

    def margin(angle: float) -> float:  # CG's signed distance inside the line rr -> device
        cg, dev = rotate(cg0, sense * angle), rotate(dev0, sense * angle)
        u = (dev - rr)[:2] / np.linalg.norm((dev - rr)[:2])
        normal = np.array([-u[1], u[0]])
        if normal[1] < 0:
            normal = -normal
        return float(np.dot(cg[:2] - rr[:2], normal))

    angle = brentq(margin, 0.0, 0.5)
    drop = -(rotate(dev0, sense * angle)[2] - dev0[2])  # how far the device point came down
    return drop * 1e3


def fall_arrest_rear_lift_mm(
    params: LiftParams,
    times_s: np.ndarray,
    force_n: np.ndarray,
    force_point: tuple[float, float],
    duration_s: float,
    platform_height_m: float = FULL_HEIGHT_M,
) -> float:
    """Rigid lift rocking forward on its front wheel line under a downward force history at
    (x, z) in the pitch plane: I_o theta'' = F (x_F - x_o) - m g (x_o - x_cg) while theta > 0
    (rear wheels off), small angles kept exact by rotating the lever arms. Returns the greatest
    rear-wheel lift, mm."""
    lift = rigid_lift(params, platform_height_m)
    xo = lift.front_axle_x_m
    m, g = lift.mass_kg, params.gravity
    cx, cz = lift.cg_m[0] - xo, lift.cg_m[2]
    fx, fz = force_point[0] - xo, force_point[1]
    inertia = lift.pitch_inertia_cg_kg_m2 + m * (cx * cx + cz * cz)
    wheelbase = lift.front_axle_x_m - lift.rear_axle_x_m

    def arm(x: float, z: float, theta: float) -> float:  # horizontal lever after tipping by theta
        return x * math.cos(theta) + z * math.sin(theta)

    def rhs(t: float, y: np.ndarray) -> list[float]:
        theta, omega = y
        f = float(np.interp(t, times_s, force_n, left=0.0, right=float(force_n[-1])))
        moment = f * arm(fx, fz, theta) - m * g * (-arm(cx, cz, theta))
        if theta <= 0.0 and moment < 0.0:
            return [0.0 if omega <= 0 else omega, 0.0 if omega <= 0 else moment / inertia]
        return [omega, moment / inertia]

    sol = solve_ivp(rhs, (0.0, duration_s), [0.0, 0.0], max_step=1e-3, rtol=1e-8, atol=1e-10)
    theta_max = float(np.max(np.clip(sol.y[0], 0.0, None)))
    return wheelbase * math.sin(theta_max) * 1e3
