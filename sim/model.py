"""The lift as a PyBullet world: the only module that talks to pybullet.

Two multibodies (reduced coordinates, Featherstone):
- the chassis ("base", Table 1 part 1, wheels rigid to it), floating on four IMPACT wheel contacts;
- the scissor structure rooted at inner frame 1: the inner-frame chain, each outer frame on its
  level's centre pin, the platform with its two loads (fixed links), the actuator cylinder
  (revolute on inner frame 1) and boom (prismatic in the cylinder), which carries inner frame 3
  (joint 13) and the levels above. Joints 3, 6, 9 (outer-frame ends) and 5 (inner frames 2-3)
  close the loops as point-to-point constraints.

The scissor meets the chassis only through our force elements (Table 5): two 6-DOF bushings at
inner frame 1's foot (eq. 14), two roller contacts under outer frame 1 with a hold-down 2 mm
above (contact 4), and a stop at stowed. Outer frame 4's rollers carry the platform (contact 5).
The actuator is the pseudo-piston spring-damper (eq. 15) on the prismatic joint; moving the piston
raises the lift (Fig. 7). Bullet's own collision is unused: every contact is an ADAMS IMPACT law.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from sim import forces
from sim import terrain as terrain_mod
from sim._bullet import BulletClient, fd_silenced, pybullet
from sim.geometry import Kinematics, rot_y
from sim.params import LiftParams, check_time_step

try:  # the force elements in C (sim/_kernel.c), bit-identical to the Python methods below
    import sim._kernel as _kernel
except ImportError:  # pragma: no cover - built by `pip install -e .`; Python is the fallback
    _kernel = None  # type: ignore[assignment]


def kernel_available() -> bool:
    """True when the C force kernel is built and not switched off (SCISSORLIFT_PURE_PYTHON=1)."""
    return _kernel is not None and os.environ.get("SCISSORLIFT_PURE_PYTHON", "0") != "1"


Vec = tuple[float, float, float]
SCISSOR_LINKS = (
    # name, parent, joint pivot key, joint type. The tree runs through the actuator so that the
    # prismatic joint carries the articulated inertia of everything above inner frame 3: the stiff
    # actuator spring (9e7 N/m) then meets hundreds of kg, not the 15 kg boom, and stays stable.
    ("outer_scissor_frame_1", "inner_scissor_frame_1", "c1", "revolute"),
    ("inner_scissor_frame_2", "inner_scissor_frame_1", "ft1", "revolute"),
    ("outer_scissor_frame_2", "inner_scissor_frame_2", "c2", "revolute"),
    ("actuator_cylinder", "inner_scissor_frame_1", "A", "revolute"),
    ("actuator_boom", "actuator_cylinder", "B", "prismatic"),
    ("inner_scissor_frame_3", "actuator_boom", "B", "revolute"),
    ("outer_scissor_frame_3", "inner_scissor_frame_3", "c3", "revolute"),
    ("inner_scissor_frame_4", "inner_scissor_frame_3", "ft3", "revolute"),
    ("outer_scissor_frame_4", "inner_scissor_frame_4", "c4", "revolute"),
    ("main_platform_and_extension", "inner_scissor_frame_4", "rt4", "revolute"),
    ("load_on_main_platform", "main_platform_and_extension", "cm", "fixed"),
    ("load_on_extension", "main_platform_and_extension", "cm", "fixed"),
)
LOOP_CLOSURES = (  # Table 2 joint id, link a, link b, pivot key
    (3, "outer_scissor_frame_1", "outer_scissor_frame_2", "rt1"),
    (5, "inner_scissor_frame_2", "inner_scissor_frame_3", "rt2"),
    (6, "outer_scissor_frame_2", "outer_scissor_frame_3", "ft2"),
    (9, "outer_scissor_frame_3", "outer_scissor_frame_4", "rt3"),
)


def _stdout_silenced() -> contextlib.AbstractContextManager[None]:
    """pybullet's C code prints 'argv[0]=' on fd 1 when it connects; keep stdout clean (JSON)."""
    return fd_silenced(1)


def quat_y(angle: float) -> tuple[float, float, float, float]:
    return (0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2))


def quat_matrix(q: tuple[float, ...]) -> tuple[float, ...]:
    """Row-major 3x3 rotation of a unit quaternion (x, y, z, w) (Bullet's own, in C)."""
    return _matrix_from_quaternion(q)  # type: ignore[no-any-return]


def quat_matrix_py(q: tuple[float, ...]) -> tuple[float, ...]:
    """The same rotation in Python (reference for the test of quat_matrix)."""
    x, y, z, w = q
    xx, yy, zz, xy, xz, yz, wx, wy, wz = (
        x * x,
        y * y,
        z * z,
        x * y,
        x * z,
        y * z,
        w * x,
        w * y,
        w * z,
    )
    return (
        1 - 2 * (yy + zz),
        2 * (xy - wz),
        2 * (xz + wy),
        2 * (xy + wz),
        1 - 2 * (xx + zz),
        2 * (yz - wx),
        2 * (xz - wy),
        2 * (yz + wx),
        1 - 2 * (xx + yy),
    )


def mul(m: tuple[float, ...], v: Vec) -> Vec:
    return (
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    )


def mul_t(m: tuple[float, ...], v: Vec) -> Vec:
    """Transpose(m) @ v: world vector into the body frame."""
    return (
        m[0] * v[0] + m[3] * v[1] + m[6] * v[2],
        m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
        m[2] * v[0] + m[5] * v[1] + m[8] * v[2],
    )


_matrix_from_quaternion = pybullet.getMatrixFromQuaternion


TORQUE_CONTROL = pybullet.TORQUE_CONTROL
WORLD_FRAME = pybullet.WORLD_FRAME


class RawBullet:
    """The pybullet functions of the step loop, called with the client id as their last
    positional argument, e.g. `raw.stepSimulation(raw.client)`. BulletClient's __getattr__ builds
    a functools.partial on every attribute access (~5 us per call at ~20 calls a step), and even a
    prebuilt partial with the physicsClientId keyword costs 0.2-0.9 us more per call than
    positional arguments (benchmarks/realtime_factor.py). Attributes rather than module globals
    so that the benchmark can time each call."""

    def __init__(self, client_id: int):
        self.client = client_id
        self.getBasePositionAndOrientation = pybullet.getBasePositionAndOrientation
        self.getBaseVelocity = pybullet.getBaseVelocity
        self.getLinkStates = pybullet.getLinkStates
        self.getJointState = pybullet.getJointState
        self.setJointMotorControl2 = pybullet.setJointMotorControl2
        self.applyExternalForce = pybullet.applyExternalForce
        self.applyExternalTorque = pybullet.applyExternalTorque
        self.stepSimulation = pybullet.stepSimulation


@dataclass(slots=True)
class BodyState:
    """CM position, rotation matrix, linear and angular velocity of one body in world axes."""

    c: Vec
    R: tuple[float, ...]
    v: Vec
    w: Vec
    q: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0)

    def point(self, r_local: Vec) -> tuple[Vec, Vec]:
        """World position and velocity of a body-fixed point given relative to the CM."""
        m, (x, y, z) = self.R, r_local
        rx = m[0] * x + m[1] * y + m[2] * z  # mul(self.R, r_local), written out (a call saved)
        ry = m[3] * x + m[4] * y + m[5] * z
        rz = m[6] * x + m[7] * y + m[8] * z
        c, w, v = self.c, self.w, self.v
        return (
            (c[0] + rx, c[1] + ry, c[2] + rz),
            (
                v[0] + w[1] * rz - w[2] * ry,
                v[1] + w[2] * rx - w[0] * rz,
                v[2] + w[0] * ry - w[1] * rx,
            ),
        )


class Accumulator:
    """Sum of forces and torques (about the CM) on one body during a step."""

    __slots__ = ("fx", "fy", "fz", "tx", "ty", "tz")

    def __init__(self) -> None:
        self.fx = self.fy = self.fz = self.tx = self.ty = self.tz = 0.0

    def add(self, f: Vec, at: Vec, cm: Vec) -> None:
        rx, ry, rz = at[0] - cm[0], at[1] - cm[1], at[2] - cm[2]
        self.fx += f[0]
        self.fy += f[1]
        self.fz += f[2]
        self.tx += ry * f[2] - rz * f[1]
        self.ty += rz * f[0] - rx * f[2]
        self.tz += rx * f[1] - ry * f[0]

    def add_at(self, fx: float, fy: float, fz: float, rx: float, ry: float, rz: float) -> None:
        """`add` of the force (fx, fy, fz) at r = at - cm, in scalars (the step loop's form)."""
        self.fx += fx
        self.fy += fy
        self.fz += fz
        self.tx += ry * fz - rz * fy
        self.ty += rz * fx - rx * fz
        self.tz += rx * fy - ry * fx


@dataclass
class ExternalLoad:
    """A force on the platform at a platform-fixed point: force_world(t) -> (Fx, Fy, Fz) in N."""

    point_on_platform_m: Vec
    force_world: Callable[[float], Vec]


@dataclass
class Drive:
    """The lift's own drive: a horizontal +X traction force on the chassis at the road under the
    front (driven) wheels, split between those touching the road (thesis 3.1: front-wheel
    hydraulic drive). `assembly.set_travel_speed` sizes it to the wheel-road friction at the travel
    speed, so the lift travels steadily at that speed and is still driven when it meets a curb
    (ISO 16368 and thesis 3.2: the lift is *driven* into the curb). With `release_on_front_drop`
    it cuts out for good once a front wheel leaves the road (the pothole test: "driven until a
    front wheel dropped into the pothole")."""

    force_n: float
    release_on_front_drop: bool = False
    released: bool = False


class ModelEffect(Protocol):
    """An optional extra force element (sim.loop's candidate effects use it).

    `apply` is called once per step after the built-in elements with the states of the chassis
    and the platform and their force accumulators; it may add forces. `actuator_force` receives
    the actuator's stretch (m), stretch rate (m/s) and the built-in force (N) and returns the
    force to apply instead (return `f_nominal` to leave it alone)."""

    def apply(
        self,
        model: LiftModel,
        base: BodyState,
        plat: BodyState,
        acc_base: Accumulator,
        acc_plat: Accumulator,
    ) -> None: ...

    def actuator_force(
        self, model: LiftModel, stretch_m: float, rate_m_per_s: float, f_nominal: float
    ) -> float: ...


@dataclass
class Record:
    """Per-step history kept by the model; `arrays()` turns it into numpy."""

    rows: list[tuple[float, ...]] = field(default_factory=list)

    COLUMNS = (
        "t_s",
        "platform_x_m",
        "platform_y_m",
        "platform_z_m",
        "qx",
        "qy",
        "qz",
        "qw",
        "sensor_vx",
        "sensor_vy",
        "sensor_vz",
        "wheel_fl_N",
        "wheel_fr_N",
        "wheel_rl_N",
        "wheel_rr_N",
        "base_x_m",
        "base_vx_m_per_s",
        "ext_fx_N",
        "ext_fy_N",
        "ext_fz_N",
    )

    def arrays(self) -> dict[str, np.ndarray]:
        data = np.asarray(self.rows, dtype=float).reshape(-1, len(self.COLUMNS))
        return {name: data[:, i] for i, name in enumerate(self.COLUMNS)}


class LiftModel:
    """One lift in its own PyBullet client, assembled at a platform height."""

    WHEELS = ("fl", "fr", "rl", "rr")

    def __init__(
        self,
        params: LiftParams,
        platform_height_m: float,
        time_step_s: float = 1e-3,
        road: terrain_mod.Plane | terrain_mod.Profile | None = None,
        solver_iterations: int = 30,
        effects: Sequence[ModelEffect] = (),
    ):
        self.params = params
        self.effects = tuple(effects)
        self.dt = check_time_step(time_step_s)
        self.road = road if road is not None else terrain_mod.flat()
        self.kin = Kinematics(params)
        self.theta_build = self.kin.theta_for_height(platform_height_m)
        self.t = 0.0
        self.gravity: Vec = (0.0, 0.0, -params.gravity)
        self.record: Record | None = None
        self.external_loads: list[ExternalLoad] = []
        self.drive: Drive | None = None
        self._wheel_offsets: list[Vec] = [(0.0, 0.0, 0.0)] * 4  # _wheels: R local per wheel
        self.ppd_points_local = []  # pothole protection device contact points on base
        self.piston_rate = 0.0
        self.steps_taken = 0  # every step since construction, settling included (never restored)
        self.height_error_m = 0.0  # requested minus reached platform height after settling
        with _stdout_silenced():
            self.p = BulletClient(connection_mode=pybullet.DIRECT)
        self.raw = RawBullet(self.p._client)
        self.p.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
        )
        self.p.setGravity(*self.gravity)
        self._build()
        self._prepare_forces()
        self.last_wheel_forces = [0.0, 0.0, 0.0, 0.0]
        self.last_ext_force: Vec = (0.0, 0.0, 0.0)

    @property
    def ppd_points_local(self) -> Sequence[Vec]:
        """Pothole protection device contact points, base-fixed (relative to the base CM)."""
        return self._ppd_points

    @ppd_points_local.setter
    def ppd_points_local(self, points: Sequence[Vec]) -> None:
        self._ppd_points = tuple(points)
        # their extent in the base frame (max |x|, max |y|, min z, max z): _ppd bounds the lowest
        # point's height with it and skips all of them when the device is clear of the road
        self._ppd_extent = (
            max((abs(x) for x, _, _ in points), default=0.0),
            max((abs(y) for _, y, _ in points), default=0.0),
            min((z for _, _, z in points), default=0.0),
            max((z for _, _, z in points), default=0.0),
        )
        kernel = getattr(self, "_kernel", None)
        if kernel is not None:
            kernel.set_ppd(self._ppd_points, self._ppd_extent)

    # ------------------------------------------------------------------ construction
    def _pivots(self, theta: float) -> dict[str, tuple[float, float]]:
        k = self.kin
        piv: dict[str, tuple[float, float]] = {}
        for lvl in (1, 2, 3, 4):
            pins = k.level_pins(lvl, theta)
            piv[f"c{lvl}"] = pins["centre"]
            piv[f"ft{lvl}"] = pins["front_top"]
            piv[f"rt{lvl}"] = pins["rear_top"]
            piv[f"fb{lvl}"] = pins["front_bottom"]
            piv[f"rb{lvl}"] = pins["rear_bottom"]
        piv["A"], piv["B"] = k.actuator_pins(theta)
        return piv

    def _build(self) -> None:
        p, params, theta = self.p, self.params, self.theta_build
        parts = params.parts
        poses = self.kin.poses(theta)
        self.poses = poses
        piv = self._pivots(theta)
        self.pivots = piv
        a0, b0 = self.kin.actuator_pins(self.kin.theta0)
        axis_len = math.hypot(b0[0] - a0[0], b0[1] - a0[1])
        act_axis_local = ((b0[0] - a0[0]) / axis_len, 0.0, (b0[1] - a0[1]) / axis_len)
        self.act_axis_local = act_axis_local

        # the chassis
        base = parts["base"]
        self.base_id = p.createMultiBody(
            baseMass=base["mass_kg"], basePosition=base["cm_m"], baseOrientation=(0, 0, 0, 1)
        )
        p.changeDynamics(
            self.base_id,
            -1,
            mass=base["mass_kg"],
            localInertiaDiagonal=base["inertia_kg_m2"],
            linearDamping=0.0,
            angularDamping=0.0,
        )

        # the scissor multibody
        links = [lk for lk in SCISSOR_LINKS if lk[0] in parts]
        self.link_index = {name: i for i, (name, *_rest) in enumerate(links)}
        root = "inner_scissor_frame_1"
        frame_pos: dict[str, Vec] = {root: poses[root].cm}
        frame_pitch: dict[str, float] = {name: poses[name].pitch for name in parts}
        for name, _parent, key, _jt in links:
            if key == "cm":
                frame_pos[name] = poses[name].cm
            else:
                x, z = piv[key]
                frame_pos[name] = (x, 0.0, z)
        args: dict[str, list] = {
            k: []
            for k in (
                "linkMasses",
                "linkCollisionShapeIndices",
                "linkVisualShapeIndices",
                "linkPositions",
                "linkOrientations",
                "linkInertialFramePositions",
                "linkInertialFrameOrientations",
                "linkParentIndices",
                "linkJointTypes",
                "linkJointAxis",
            )
        }
        jtypes = {
            "revolute": p.JOINT_REVOLUTE,
            "fixed": p.JOINT_FIXED,
            "prismatic": p.JOINT_PRISMATIC,
        }
        for name, parent, _key, jtype in links:
            pp, pitch_p = frame_pos[parent], frame_pitch[parent]
            d = (frame_pos[name][0] - pp[0], frame_pos[name][1] - pp[1], frame_pos[name][2] - pp[2])
            rx, rz = rot_y(-pitch_p, d[0], d[2])
            cm = poses[name].cm
            fp = frame_pos[name]
            ix, iz = rot_y(-frame_pitch[name], cm[0] - fp[0], cm[2] - fp[2])
            args["linkMasses"].append(parts[name]["mass_kg"])
            args["linkCollisionShapeIndices"].append(-1)
            args["linkVisualShapeIndices"].append(-1)
            args["linkPositions"].append((rx, d[1], rz))
            args["linkOrientations"].append(quat_y(frame_pitch[name] - pitch_p))
            args["linkInertialFramePositions"].append((ix, cm[1] - fp[1], iz))
            args["linkInertialFrameOrientations"].append(self._inertia_frame(name, act_axis_local))
            args["linkParentIndices"].append(0 if parent == root else self.link_index[parent] + 1)
            args["linkJointTypes"].append(jtypes[jtype])
            args["linkJointAxis"].append(act_axis_local if jtype == "prismatic" else (0, 1, 0))
        self.scissor_id = p.createMultiBody(
            baseMass=parts[root]["mass_kg"],
            basePosition=poses[root].cm,
            baseOrientation=quat_y(frame_pitch[root]),
            **args,
        )
        p.changeDynamics(
            self.scissor_id,
            -1,
            mass=parts[root]["mass_kg"],
            localInertiaDiagonal=parts[root]["inertia_kg_m2"],
            linearDamping=0.0,
            angularDamping=0.0,
        )
        for name, i in self.link_index.items():
            p.changeDynamics(
                self.scissor_id,
                i,
                mass=parts[name]["mass_kg"],
                localInertiaDiagonal=parts[name]["inertia_kg_m2"],
                jointDamping=0.0,
            )
        for j in range(p.getNumJoints(self.scissor_id)):
            p.setJointMotorControl2(self.scissor_id, j, p.VELOCITY_CONTROL, force=0.0)
        self.boom_joint = self.link_index["actuator_boom"]

        # loop closures: pivots given relative to each link's CM frame
        self.constraints = []
        for _jid, la, lb, key in LOOP_CLOSURES:
            x, z = piv[key]
            ra = self._local_from_world(la, (x, 0.0, z))
            rb = self._local_from_world(lb, (x, 0.0, z))
            cid = p.createConstraint(
                self.scissor_id,
                self.link_index[la],
                self.scissor_id,
                self.link_index[lb],
                p.JOINT_POINT2POINT,
                (0, 0, 0),
                ra,
                rb,
            )
            p.changeConstraint(cid, maxForce=1e8)
            self.constraints.append(cid)
        self.piston = 0.0  # pseudo-piston position in the boom joint's coordinate, m

    def _inertia_frame(self, name: str, axis: Vec) -> tuple[float, float, float, float]:
        """Table 1 gives the actuator's inertia with local Y along its axis; others: identity."""
        if name not in ("actuator_cylinder", "actuator_boom"):
            return (0.0, 0.0, 0.0, 1.0)
        # rotation taking local Y onto the axis (which lies in the XZ plane)
        ux, _, uz = axis
        ax, ay, az = uz, 0.0, -ux  # Y x axis, unit since axis is unit and perpendicular to Y
        s = math.sin(math.pi / 4)
        return (ax * s, ay * s, az * s, math.cos(math.pi / 4))

    def _local_from_world(self, name: str, point: Vec) -> Vec:
        """A world point at assembly relative to a part's CM, in the part's inertial frame
        (the frame PyBullet reports for links and uses for constraint pivots)."""
        cm, pitch = self.poses[name].cm, self.poses[name].pitch
        x, z = rot_y(-pitch, point[0] - cm[0], point[2] - cm[2])
        local = (x, point[1] - cm[1], z)
        if name in ("actuator_cylinder", "actuator_boom"):
            local = mul_t(quat_matrix(self._inertia_frame(name, self.act_axis_local)), local)
        return local

    def platform_point_local(self, x_m: float, y_m: float, above_floor_m: float) -> Vec:
        """A platform-fixed point given by its assembly-time world x, y and its height above the
        platform floor, in the platform's frame (for ExternalLoad.point_on_platform_m)."""
        return self._local_from_world(
            "main_platform_and_extension", (x_m, y_m, self.floor_z_build + above_floor_m)
        )

    def _prepare_forces(self) -> None:
        """Body-fixed points of every force element, relative to the CMs, at assembly."""
        g = self.params.geometry
        piv = self.pivots
        base_cm = self.params.parts["base"]["cm_m"]
        r_w, half_track, half_wb = g["wheel_radius_m"], g["track_m"] / 2, g["wheelbase_m"] / 2
        xw = g["wheel_centre_x_m"]
        self.wheel_local = [
            (xw + sx * half_wb - base_cm[0], sy * half_track - base_cm[1], r_w - base_cm[2])
            for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1))
        ]
        self.wheel_radius = r_w
        self.wheel_law = self.params.contact_law(1)
        self.stick_k = self.params.road_stick_stiffness or 0.0
        self.stick_anchor: list[Vec | None] = [None, None, None, None]
        self.ppd_law = self.params.contact_law(3)
        self.roller_base_law = self.params.contact_law(4)
        self.roller_platform_law = self.params.contact_law(5)
        self.bushing_k, self.bushing_c = self.params.bushing_gains()
        self.act_k, self.act_c = self.params.actuator_gains()
        fric = self.params.friction
        self.v_stiction = fric["stiction_velocity_m_per_s"]
        self.v_transition = fric["transition_velocity_m_per_s"]

        rr, wb, wr = (
            g["roller_radius_m"],
            g["bushing_lateral_spacing_m"],
            g["roller_lateral_spacing_m"],
        )
        self.roller_radius = rr
        foot_x, foot_z = piv["rb1"]
        self.bushing_inner1 = [
            self._local_from_world("inner_scissor_frame_1", (foot_x, s * wb / 2, foot_z))
            for s in (1, -1)
        ]
        self.bushing_base = [
            (foot_x - base_cm[0], s * wb / 2 - base_cm[1], foot_z - base_cm[2]) for s in (1, -1)
        ]
        rx, rz = piv["fb1"]
        self.roller1_local = [
            self._local_from_world("outer_scissor_frame_1", (rx, s * wr / 2, rz)) for s in (1, -1)
        ]
        self.track_z_base = rz - rr - base_cm[2]  # track surface height in the base frame
        self.holddown_z_base = self.track_z_base + 2 * rr + g["roller_vertical_play_m"]
        hx, hz = piv["ft4"]
        self.roller4_local = [
            self._local_from_world("outer_scissor_frame_4", (hx, s * wr / 2, hz)) for s in (1, -1)
        ]
        plat = "main_platform_and_extension"
        self.underside_z_platform = hz + rr - self.poses[plat].cm[2]
        px, pz = piv["rt4"]
        self.platform_pin_local = self._local_from_world(plat, (px, 0.0, pz))
        floor = pz + self.kin.floor_offset
        self.floor_z_build = floor
        self.floor_local = self._local_from_world(plat, (px, 0.0, floor))
        self.stop_z_base = (
            self.kin.height_for_theta(self.kin.theta0) - self.kin.floor_offset - base_cm[2]
        )
        acc = g["accelerometer_on_platform_m"]
        self.sensor_local = self._local_from_world(
            plat, (g["main_platform_centre_x_m"] + acc[0], acc[1], floor + acc[2])
        )
        stop = self.params.stowed_stop
        self.stop_k, self.stop_c = stop["k_N_per_m"], stop["c_N_s_per_m"]
        self.i_outer1 = self.link_index["outer_scissor_frame_1"]
        self.i_outer4 = self.link_index["outer_scissor_frame_4"]
        self.link_triplet = [self.i_outer1, self.i_outer4, self.link_index[plat]]
        self.i_platform = self.link_index[plat]
        self._probe_effective_masses()

    def _probe_effective_masses(self) -> None:
        """Effective mass seen by each damper, from a one-step impulse probe at assembly.

        Dampers and the friction stiction ramp are then applied backward-Euler,
        F = c v / (1 + c dt / m): the ADAMS law when c dt << m, and never more than stops the
        relative motion within one step (an explicit c v diverges once c dt > 2 m; the bushings'
        fore-aft damping of 1e5 N s/m on inner frame 1's foot does at dt = 1 ms).
        """
        p = self.p
        sid, bid = self.scissor_id, self.base_id
        foot_i = self.bushing_inner1[0]
        foot_b = self.bushing_base[0]

        def probe(body: int, link: int, local: Vec, axis: int) -> float:
            state = p.saveState()
            p.setGravity(0.0, 0.0, 0.0)
            if link == -1:
                c, q = p.getBasePositionAndOrientation(body)
            else:
                ls = p.getLinkState(body, link, computeForwardKinematics=1)
                c, q = ls[0], ls[1]
            r = mul(quat_matrix(q), local)
            at = (c[0] + r[0], c[1] + r[1], c[2] + r[2])
            f = [0.0, 0.0, 0.0]
            f[axis] = 1000.0
            p.applyExternalForce(body, link, f, at, p.WORLD_FRAME)
            p.stepSimulation()
            if link == -1:
                v, w = p.getBaseVelocity(body)
                c, q = p.getBasePositionAndOrientation(body)
            else:
                ls = p.getLinkState(body, link, computeLinkVelocity=1, computeForwardKinematics=1)
                c, q, v, w = ls[0], ls[1], ls[6], ls[7]
            vel = BodyState(c, quat_matrix(q), v, w).point(local)[1][axis]
            p.restoreState(stateId=state)
            p.removeState(state)
            p.setGravity(*self.gravity)
            return 1000.0 * self.dt / vel if vel > 1e-12 else math.inf

        def pair(m1: float, m2: float) -> float:
            return 1.0 / (1.0 / m1 + 1.0 / m2)

        self.m_bushing = [
            pair(probe(sid, -1, foot_i, a), probe(bid, -1, foot_b, a)) / 2 for a in range(3)
        ]
        roller_b = (self.roller1_local[0][0], self.roller1_local[0][1], self.roller1_local[0][2])
        base_cm = self.params.parts["base"]["cm_m"]
        x, z = self.pivots["fb1"]
        roller_on_base = (x - base_cm[0], 0.0, z - base_cm[2])
        self.m_roller1 = pair(
            probe(sid, self.i_outer1, roller_b, 2), probe(bid, -1, roller_on_base, 2)
        )
        plat = "main_platform_and_extension"
        hx, hz = self.pivots["ft4"]
        self.m_roller4 = pair(
            probe(sid, self.i_outer4, self.roller4_local[0], 2),
            probe(sid, self.i_platform, self._local_from_world(plat, (hx, 0.0, hz)), 2),
        )
        self.m_wheel = [probe(bid, -1, self.wheel_local[0], a) for a in range(3)]
        self.bushing_c_implicit = [
            c / (1.0 + c * self.dt / m)
            for c, m in zip(self.bushing_c[:3], self.m_bushing, strict=True)
        ]
        self.dtm_wheel = self.dt / self.m_wheel[2]
        self.dtm_roller1 = self.dt / self.m_roller1
        self.dtm_roller4 = self.dt / self.m_roller4
        self.friction_stop = min(self.m_wheel[0], self.m_wheel[1]) / self.dt
        self.roller_stop = min(self.m_roller1, self.m_roller4) / self.dt
        self._kernel = _kernel.Kernel(self._kernel_config()) if kernel_available() else None
        if self._kernel is not None:
            self._kernel.set_ppd(self._ppd_points, self._ppd_extent)

    def _kernel_config(self) -> dict[str, Any]:
        """The constants of the force elements, for the C kernel (sim/_kernel.c)."""

        def law(c: Any) -> tuple[float, ...]:
            return (c.k, c.exponent, c.cmax, c.depth, c.mu_static, c.mu_dynamic)

        road = self.road
        if isinstance(road, terrain_mod.Plane):
            road_cfg: tuple[Any, ...] = ("plane", road.normal, road.max_height)
        else:
            road_cfg = (
                "profile",
                road._seg,
                [(x0, z0, x1, z1) for (x0, z0), (x1, z1) in road.segments],
                road.points[0][1],
                road.y_range,
                road.max_height,
            )
        # _stick_friction's damping, computed as it does
        c = 2.0 * 0.7 * math.sqrt(self.stick_k * self.m_wheel[0]) if self.m_wheel else 0.0
        return {
            "wheel_law": law(self.wheel_law),
            "ppd_law": law(self.ppd_law),
            "roller_base_law": law(self.roller_base_law),
            "roller_platform_law": law(self.roller_platform_law),
            "wheel_radius": self.wheel_radius,
            "wheel_local": self.wheel_local,
            "dtm_wheel": self.dtm_wheel,
            "dtm_roller1": self.dtm_roller1,
            "dtm_roller4": self.dtm_roller4,
            "friction_stop": self.friction_stop,
            "roller_stop": self.roller_stop,
            "v_stiction": self.v_stiction,
            "v_transition": self.v_transition,
            "stick_k": self.stick_k,
            "stick_c_eff": c / (1.0 + c * self.dtm_wheel),
            "bushing_k": tuple(self.bushing_k),
            "bushing_c": tuple(self.bushing_c),
            "bushing_c_implicit": tuple(self.bushing_c_implicit),
            "bushing_inner1": self.bushing_inner1,
            "bushing_base": self.bushing_base,
            "roller_radius": self.roller_radius,
            "roller1_local": self.roller1_local,
            "track_z_base": self.track_z_base,
            "holddown_z_base": self.holddown_z_base,
            "roller4_local": self.roller4_local,
            "underside_z_platform": self.underside_z_platform,
            "platform_pin_local": self.platform_pin_local,
            "stop_z_base": self.stop_z_base,
            "stop_k": self.stop_k,
            "stop_c": self.stop_c,
            "road": road_cfg,
        }

    def effective_masses(self) -> dict[str, float]:
        return {
            "bushing_x_kg": self.m_bushing[0],
            "bushing_y_kg": self.m_bushing[1],
            "bushing_z_kg": self.m_bushing[2],
            "roller_base_kg": self.m_roller1,
            "roller_platform_kg": self.m_roller4,
            "wheel_x_kg": self.m_wheel[0],
            "wheel_y_kg": self.m_wheel[1],
            "wheel_z_kg": self.m_wheel[2],
        }

    # ------------------------------------------------------------------ state
    def _base_state(self, body: int) -> BodyState:
        raw = self.raw
        c, q = raw.getBasePositionAndOrientation(body, raw.client)
        v, w = raw.getBaseVelocity(body, raw.client)
        return BodyState(c, _matrix_from_quaternion(q), v, w, q)

    def _link_states(self) -> list[BodyState]:
        raw = self.raw
        # computeLinkVelocity=1, computeForwardKinematics=1 (positional: see RawBullet)
        states = raw.getLinkStates(self.scissor_id, self.link_triplet, 1, 1, raw.client)
        m = _matrix_from_quaternion
        return [BodyState(s[0], m(s[1]), s[6], s[7], s[1]) for s in states]

    # ------------------------------------------------------------------ one step
    def step(self) -> None:
        """One time step: the force elements (in C when the kernel is built, else the Python
        methods below; the same bits either way), the actuator, the external loads and
        effects, then stepSimulation."""
        kernel = self._kernel
        if kernel is None:
            self._step_python()
            return
        p, cid = self.raw, self.raw.client
        m = _matrix_from_quaternion
        bid, sid = self.base_id, self.scissor_id
        bc, bq = p.getBasePositionAndOrientation(bid, cid)
        bv, bw = p.getBaseVelocity(bid, cid)
        ic, iq = p.getBasePositionAndOrientation(sid, cid)
        iv, iw = p.getBaseVelocity(sid, cid)
        s1, s4, sp = p.getLinkStates(sid, self.link_triplet, 1, 1, cid)
        bR, pR = m(bq), m(sp[1])
        drive = self.drive
        if drive is None or drive.released:
            mode, f_drive = 0, 0.0
        else:
            mode, f_drive = (2 if drive.release_on_front_drop else 1), drive.force_n
        (fb, tb), (fi, ti), (f1, t1), (f4, t4), (fp, tp), released = kernel.forces(
            bc, bR, bv, bw,
            ic, m(iq), iv, iw,
            s1[0], m(s1[1]), s1[6], s1[7],
            s4[0], m(s4[1]), s4[6], s4[7],
            sp[0], pR, sp[6], sp[7],
            self.stick_anchor, self.last_wheel_forces, mode, f_drive,
        )  # fmt: skip
        if released:
            drive.released = True  # type: ignore[union-attr]
        ext = (0.0, 0.0, 0.0)
        record = self.record
        plat = None
        if self.external_loads or self.effects:
            plat = BodyState(sp[0], pR, sp[6], sp[7], sp[1])
            acc_b, acc_p = Accumulator(), Accumulator()
            (acc_b.fx, acc_b.fy, acc_b.fz), (acc_b.tx, acc_b.ty, acc_b.tz) = fb, tb
            (acc_p.fx, acc_p.fy, acc_p.fz), (acc_p.tx, acc_p.ty, acc_p.tz) = fp, tp
            ext = self._external_loads(plat, acc_p)
            if self.effects:
                base = BodyState(bc, bR, bv, bw, bq)
                for effect in self.effects:
                    effect.apply(self, base, plat, acc_b, acc_p)
            fb, tb = (acc_b.fx, acc_b.fy, acc_b.fz), (acc_b.tx, acc_b.ty, acc_b.tz)
            fp, tp = (acc_p.fx, acc_p.fy, acc_p.fz), (acc_p.tx, acc_p.ty, acc_p.tz)
        self.last_ext_force = ext

        self._actuator()
        force, torque = p.applyExternalForce, p.applyExternalTorque
        force(bid, -1, fb, bc, WORLD_FRAME, cid)
        torque(bid, -1, tb, WORLD_FRAME, cid)
        force(sid, -1, fi, ic, WORLD_FRAME, cid)
        torque(sid, -1, ti, WORLD_FRAME, cid)
        force(sid, self.i_outer1, f1, s1[0], WORLD_FRAME, cid)
        torque(sid, self.i_outer1, t1, WORLD_FRAME, cid)
        force(sid, self.i_outer4, f4, s4[0], WORLD_FRAME, cid)
        torque(sid, self.i_outer4, t4, WORLD_FRAME, cid)
        force(sid, self.i_platform, fp, sp[0], WORLD_FRAME, cid)
        torque(sid, self.i_platform, tp, WORLD_FRAME, cid)

        if record is not None:
            if plat is None:
                plat = BodyState(sp[0], pR, sp[6], sp[7], sp[1])
            _, vs = plat.point(self.sensor_local)
            record.rows.append(
                (self.t, *sp[0], *sp[1], *vs, *self.last_wheel_forces, bc[0], bv[0], *ext)
            )
        p.stepSimulation(cid)
        self.t += self.dt
        self.steps_taken += 1

    def _external_loads(self, plat: BodyState, acc_p: Accumulator) -> Vec:
        """Add the external loads' forces to the platform; their sum (world, N)."""
        ext = (0.0, 0.0, 0.0)
        for load in self.external_loads:
            f = load.force_world(self.t)
            at, _ = plat.point(load.point_on_platform_m)
            acc_p.add(f, at, plat.c)
            ext = (ext[0] + f[0], ext[1] + f[1], ext[2] + f[2])
        return ext

    def _actuator(self) -> None:
        """The pseudo-piston spring-damper (eq. 15) on the prismatic joint, effects applied."""
        p, cid = self.raw, self.raw.client
        joint = p.getJointState(self.scissor_id, self.boom_joint, cid)
        s, sdot = joint[0], joint[1]
        self.piston += self.piston_rate * self.dt
        f_act = self.act_k * (self.piston - s) + self.act_c * (self.piston_rate - sdot)
        for effect in self.effects:
            f_act = effect.actuator_force(self, self.piston - s, self.piston_rate - sdot, f_act)
        # positional (see RawBullet): targetPosition, targetVelocity, force, positionGain,
        # velocityGain, maxVelocity at pybullet's defaults but the force, which TORQUE_CONTROL
        # alone reads; 0.4-0.7 us a step less than the keywords
        p.setJointMotorControl2(
            self.scissor_id, self.boom_joint, TORQUE_CONTROL, 0.0, 0.0, f_act, 0.1, 1.0, -1.0, cid
        )

    def _step_python(self) -> None:
        """`step` with the force elements in Python (the reference the C kernel matches)."""
        p, cid = self.raw, self.raw.client
        base = self._base_state(self.base_id)
        inner1 = self._base_state(self.scissor_id)
        outer1, outer4, plat = self._link_states()
        acc_base, acc_inner1, acc_pl = Accumulator(), Accumulator(), Accumulator()
        acc_o1, acc_o4 = Accumulator(), Accumulator()

        self._wheels(base, acc_base)
        self._bushings(base, inner1, acc_base, acc_inner1)
        self._rollers_on_base(base, outer1, acc_base, acc_o1)
        self._rollers_on_platform(plat, outer4, acc_pl, acc_o4)
        self._stowed_stop(base, plat, acc_base, acc_pl)
        if self._ppd_points:
            self._ppd(base, acc_base)
        ext = self._external_loads(plat, acc_pl)
        self.last_ext_force = ext
        for effect in self.effects:
            effect.apply(self, base, plat, acc_base, acc_pl)

        self._actuator()

        # the five bodies' wrenches, written out rather than looped over a tuple of tuples
        force, torque, sid = p.applyExternalForce, p.applyExternalTorque, self.scissor_id
        a = acc_base
        force(self.base_id, -1, (a.fx, a.fy, a.fz), base.c, WORLD_FRAME, cid)
        torque(self.base_id, -1, (a.tx, a.ty, a.tz), WORLD_FRAME, cid)
        a = acc_inner1
        force(sid, -1, (a.fx, a.fy, a.fz), inner1.c, WORLD_FRAME, cid)
        torque(sid, -1, (a.tx, a.ty, a.tz), WORLD_FRAME, cid)
        a = acc_o1
        force(sid, self.i_outer1, (a.fx, a.fy, a.fz), outer1.c, WORLD_FRAME, cid)
        torque(sid, self.i_outer1, (a.tx, a.ty, a.tz), WORLD_FRAME, cid)
        a = acc_o4
        force(sid, self.i_outer4, (a.fx, a.fy, a.fz), outer4.c, WORLD_FRAME, cid)
        torque(sid, self.i_outer4, (a.tx, a.ty, a.tz), WORLD_FRAME, cid)
        a = acc_pl
        force(sid, self.i_platform, (a.fx, a.fy, a.fz), plat.c, WORLD_FRAME, cid)
        torque(sid, self.i_platform, (a.tx, a.ty, a.tz), WORLD_FRAME, cid)

        if self.record is not None:
            _, vs = plat.point(self.sensor_local)
            wf = self.last_wheel_forces
            self.record.rows.append(
                (self.t, *plat.c, *plat.q, *vs, *wf, base.c[0], base.v[0], *ext)
            )
        p.stepSimulation(cid)
        self.t += self.dt
        self.steps_taken += 1

    # ------------------------------------------------------------------ force elements
    # These run every step and cost about as much as stepSimulation, so the hot ones are written
    # out in scalars: the expressions of the 3-vector helpers (mul, mul_t, BodyState.point,
    # Accumulator.add) in the same order, so the results are bit-identical, without their calls
    # and tuples; and a contact computes velocities only once it touches. Rotation matrices are
    # unpacked row-major, b01 = R[0][1] = R[1] (benchmarks/realtime_factor.py --profile).
    def _wheels(self, base: BodyState, acc: Accumulator) -> None:
        law, r = self.wheel_law, self.wheel_radius
        k, e, cmax, depth, dtm = law.k, law.exponent, law.cmax, law.depth, self.dtm_wheel
        R, (cx, cy, cz), (vx, vy, vz), (wx, wy, wz) = base.R, base.c, base.v, base.w
        axle = (R[1], R[4], R[7])  # base Y axis in world
        wheel_contacts = self.road.wheel_contacts
        stick = self.stick_k > 0.0
        wf = self.last_wheel_forces
        offsets = self._wheel_offsets  # R local per wheel, kept for the drive
        for i, (x, y, z) in enumerate(self.wheel_local):
            ox, oy, oz = (
                R[0] * x + R[1] * y + R[2] * z,
                R[3] * x + R[4] * y + R[5] * z,
                R[6] * x + R[7] * y + R[8] * z,
            )
            offsets[i] = (ox, oy, oz)
            centre = (cx + ox, cy + oy, cz + oz)  # base.point(local)[0]
            total = 0.0
            # the road, and a curb's or pothole's edge where the wheel touches one (contact 2)
            for j, (pen, n, pt) in enumerate(wheel_contacts(centre, axle, r)):
                (nx, ny, nz), (px, py, pz) = n, pt
                rx, ry, rz = px - cx, py - cy, pz - cz
                ux = vx + wy * rz - wz * ry  # velocity of the contact point (_point_velocity)
                uy = vy + wz * rx - wx * rz
                uz = vz + wx * ry - wy * rx
                vn = ux * nx + uy * ny + uz * nz
                fn = forces.impact_normal_force(pen, -vn, k, e, cmax, depth, dtm)
                total += fn
                vt = (ux - vn * nx, uy - vn * ny, uz - vn * nz)
                if stick and j == 0:  # the stick anchor is the tyre's patch on a plane road
                    ft = self._stick_friction(i, pt, vt, n, fn, law.mu_static)
                else:
                    ft = self._friction(vt, fn, law.mu_static, law.mu_dynamic, self.friction_stop)
                acc.add_at(fn * nx + ft[0], fn * ny + ft[1], fn * nz + ft[2], rx, ry, rz)
            wf[i] = total
        if stick:
            for i in range(4):
                if wf[i] == 0.0:
                    self.stick_anchor[i] = None
        drive = self.drive
        if drive is None or drive.released:
            return
        # the drive's traction at the road under the front wheels touching it (model.Drive)
        left, right = wf[0] > 0.0, wf[1] > 0.0
        if drive.release_on_front_drop and not (left and right):
            drive.released = True
            return
        if left or right:
            share = drive.force_n / (left + right)
            for i, touching in enumerate((left, right)):
                if touching:  # at = wheel centre - (0, 0, r), as r = at - cm
                    ox, oy, oz = offsets[i]
                    acc.add_at(share, 0.0, 0.0, ox, oy, oz - r)

    def _ppd(self, base: BodyState, acc: Accumulator) -> None:
        """The pothole protection device: IMPACT contacts at its points (40 at 5 cm spacing).

        Most of the time the whole device is clear of the road: a bound on its lowest point
        skips every point, and a point above the road's highest point skips the contact test
        (which cost ~3 us a point). The 1e-9 m margin dwarfs the rounding of both sides."""
        R, c = base.R, base.c
        top = self.road.max_height + 1e-9
        ext_x, ext_y, z_lo, z_hi = self._ppd_extent
        lowest = c[2] - abs(R[6]) * ext_x - abs(R[7]) * ext_y + min(R[8] * z_lo, R[8] * z_hi)
        if lowest > top:
            return
        law = self.ppd_law
        for local in self._ppd_points:
            x, y, z = local
            if c[2] + (R[6] * x + R[7] * y + R[8] * z) > top:  # = point(local)[0][2]
                continue
            pt, vp = base.point(local)
            pen, n, _ = self.road.point_contact(pt)
            if pen <= 0.0:
                continue
            vn = vp[0] * n[0] + vp[1] * n[1] + vp[2] * n[2]
            fn = forces.impact_normal_force(
                pen, -vn, law.k, law.exponent, law.cmax, law.depth, self.dtm_wheel
            )
            vt = (vp[0] - vn * n[0], vp[1] - vn * n[1], vp[2] - vn * n[2])
            ft = self._friction(vt, fn, law.mu_static, law.mu_dynamic, self.friction_stop)
            acc.add((fn * n[0] + ft[0], fn * n[1] + ft[1], fn * n[2] + ft[2]), pt, base.c)

    @staticmethod
    def _point_velocity(b: BodyState, rel: Vec) -> Vec:
        w, v = b.w, b.v
        return (
            v[0] + w[1] * rel[2] - w[2] * rel[1],
            v[1] + w[2] * rel[0] - w[0] * rel[2],
            v[2] + w[0] * rel[1] - w[1] * rel[0],
        )

    def _stick_friction(self, i: int, pt: Vec, vt: Vec, n: Vec, fn: float, mu: float) -> Vec:
        """Elastic stiction (a bristle anchored where the tyre first touched): F_t = -k u - c v_t,
        |F_t| <= mu N; past the limit the anchor slides with the tyre (Dahl-type stick-slip)."""
        k = self.stick_k
        c = 2.0 * 0.7 * math.sqrt(k * self.m_wheel[0]) if self.m_wheel else 0.0
        anchor = self.stick_anchor[i]
        if anchor is None:
            anchor = pt
        u = (pt[0] - anchor[0], pt[1] - anchor[1], pt[2] - anchor[2])
        un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2]
        u = (u[0] - un * n[0], u[1] - un * n[1], u[2] - un * n[2])
        c_eff = c / (1.0 + c * self.dtm_wheel)
        f = tuple(-k * u[j] - c_eff * vt[j] for j in range(3))
        mag = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        limit = mu * fn
        if mag > limit > 0.0:  # slip: cap the force and drag the anchor to match it
            s = limit / mag
            f = (f[0] * s, f[1] * s, f[2] * s)
            ue = tuple(-f[j] / k for j in range(3))
            anchor = (pt[0] - ue[0], pt[1] - ue[1], pt[2] - ue[2])
        self.stick_anchor[i] = anchor
        return f  # type: ignore[return-value]

    def _friction(self, vt: Vec, fn: float, mu_s: float, mu_d: float, stop: float) -> Vec:
        vx, vy, vz = vt
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        if speed < 1e-12 or fn <= 0.0:
            return (0.0, 0.0, 0.0)
        mu = forces.friction_coefficient(speed, mu_s, mu_d, self.v_stiction, self.v_transition)
        coulomb, cap = mu * fn, stop * speed
        # min(coulomb, cap) without the call (8 friction contacts a step)
        mag = (cap if cap < coulomb else coulomb) / speed
        return (-mag * vx, -mag * vy, -mag * vz)

    def _bushings(
        self, base: BodyState, inner1: BodyState, acc_b: Accumulator, acc_i: Accumulator
    ) -> None:
        kx, ky, kz, ka, kb, kc = self.bushing_k
        ca, cb, cc = self.bushing_c[3:]
        cex, cey, cez = self.bushing_c_implicit
        b00, b01, b02, b10, b11, b12, b20, b21, b22 = base.R
        i00, i01, i02, i10, i11, i12, i20, i21, i22 = inner1.R
        (bcx, bcy, bcz), (bvx, bvy, bvz), (bwx, bwy, bwz) = base.c, base.v, base.w
        (icx, icy, icz), (ivx, ivy, ivz), (iwx, iwy, iwz) = inner1.c, inner1.v, inner1.w

        # relative rotation M = R_b^T R_i (reference: both at Table 1 orientation), small-angle
        # vector from its off-diagonal entries, M[i][j] = b0i i0j + b1i i1j + b2i i2j
        ax = 0.5 * ((b02 * i01 + b12 * i11 + b22 * i21) - (b01 * i02 + b11 * i12 + b21 * i22))
        ay = 0.5 * ((b00 * i02 + b10 * i12 + b20 * i22) - (b02 * i00 + b12 * i10 + b22 * i20))
        az = 0.5 * ((b01 * i00 + b11 * i10 + b21 * i20) - (b00 * i01 + b10 * i11 + b20 * i21))
        dwx, dwy, dwz = iwx - bwx, iwy - bwy, iwz - bwz
        tlx = -ka * ax - ca * (b00 * dwx + b10 * dwy + b20 * dwz)  # wrel = R_b^T (w_i - w_b)
        tly = -kb * ay - cb * (b01 * dwx + b11 * dwy + b21 * dwz)
        tlz = -kc * az - cc * (b02 * dwx + b12 * dwy + b22 * dwz)
        for (x, y, z), (u, v, w) in zip(self.bushing_inner1, self.bushing_base, strict=True):
            rx = i00 * x + i01 * y + i02 * z  # pi, vi = inner1.point(r_i)
            ry = i10 * x + i11 * y + i12 * z
            rz = i20 * x + i21 * y + i22 * z
            pix, piy, piz = icx + rx, icy + ry, icz + rz
            vix = ivx + iwy * rz - iwz * ry
            viy = ivy + iwz * rx - iwx * rz
            viz = ivz + iwx * ry - iwy * rx
            rx = b00 * u + b01 * v + b02 * w  # pb, vb = base.point(r_b)
            ry = b10 * u + b11 * v + b12 * w
            rz = b20 * u + b21 * v + b22 * w
            dx, dy, dz = pix - (bcx + rx), piy - (bcy + ry), piz - (bcz + rz)
            ux = vix - (bvx + bwy * rz - bwz * ry)
            uy = viy - (bvy + bwz * rx - bwx * rz)
            uz = viz - (bvz + bwx * ry - bwy * rx)
            # f_local = -K d - C vr with d, vr = R_b^T (pi - pb), R_b^T (vi - vb)
            flx = -kx * (b00 * dx + b10 * dy + b20 * dz) - cex * (b00 * ux + b10 * uy + b20 * uz)
            fly = -ky * (b01 * dx + b11 * dy + b21 * dz) - cey * (b01 * ux + b11 * uy + b21 * uz)
            flz = -kz * (b02 * dx + b12 * dy + b22 * dz) - cez * (b02 * ux + b12 * uy + b22 * uz)
            fx = b00 * flx + b01 * fly + b02 * flz  # f = R_b f_local
            fy = b10 * flx + b11 * fly + b12 * flz
            fz = b20 * flx + b21 * fly + b22 * flz
            acc_i.add_at(fx, fy, fz, pix - icx, piy - icy, piz - icz)
            acc_b.add_at(-fx, -fy, -fz, pix - bcx, piy - bcy, piz - bcz)
        tx = b00 * tlx + b01 * tly + b02 * tlz  # t = R_b torque_local
        ty = b10 * tlx + b11 * tly + b12 * tlz
        tz = b20 * tlx + b21 * tly + b22 * tlz
        acc_i.tx += 2 * tx
        acc_i.ty += 2 * ty
        acc_i.tz += 2 * tz
        acc_b.tx -= 2 * tx
        acc_b.ty -= 2 * ty
        acc_b.tz -= 2 * tz

    def _rollers_on_base(
        self, base: BodyState, outer1: BodyState, acc_b: Accumulator, acc_o: Accumulator
    ) -> None:
        law, rr = self.roller_base_law, self.roller_radius
        b00, b01, b02, b10, b11, b12, b20, b21, b22 = base.R
        (bcx, bcy, bcz), (bvx, bvy, bvz), (bwx, bwy, bwz) = base.c, base.v, base.w
        o = outer1.R
        (ocx, ocy, ocz), (ovx, ovy, ovz), (owx, owy, owz) = outer1.c, outer1.v, outer1.w
        for x, y, z in self.roller1_local:
            rx = o[0] * x + o[1] * y + o[2] * z  # pc = outer1.point(r_local)[0]
            ry = o[3] * x + o[4] * y + o[5] * z
            rz = o[6] * x + o[7] * y + o[8] * z
            rcx, rcy, rcz = ocx + rx, ocy + ry, ocz + rz
            qx, qy, qz = rcx - bcx, rcy - bcy, rcz - bcz  # rel_b
            h = b02 * qx + b12 * qy + b22 * qz  # its height in the base frame, (R_b^T rel_b)[2]
            pen_down = self.track_z_base - (h - rr)
            pen_up = (h + rr) - self.holddown_z_base
            if not (pen_down > 0.0 or pen_up > 0.0):
                continue  # between the track and the hold-down
            # vr = R_b^T (vc - vb): roller centre velocity relative to the base point under it
            ux = (ovx + owy * rz - owz * ry) - (bvx + bwy * qz - bwz * qy)
            uy = (ovy + owz * rx - owx * rz) - (bvy + bwz * qx - bwx * qz)
            uz = (ovz + owx * ry - owy * rx) - (bvz + bwx * qy - bwy * qx)
            vrx = b00 * ux + b10 * uy + b20 * uz
            vry = b01 * ux + b11 * uy + b21 * uz
            vrz = b02 * ux + b12 * uy + b22 * uz
            if pen_down > 0.0:
                fn = forces.impact_normal_force(
                    pen_down, -vrz, law.k, law.exponent, law.cmax, law.depth, self.dtm_roller1
                )
            else:
                fn = -forces.impact_normal_force(
                    pen_up, vrz, law.k, law.exponent, law.cmax, law.depth, self.dtm_roller1
                )
            ft = self._friction(
                (vrx, vry, 0.0), abs(fn), law.mu_static, law.mu_dynamic, self.roller_stop
            )
            fx = b00 * ft[0] + b01 * ft[1] + b02 * fn  # f = R_b (ft_x, ft_y, fn)
            fy = b10 * ft[0] + b11 * ft[1] + b12 * fn
            fz = b20 * ft[0] + b21 * ft[1] + b22 * fn
            acc_o.add_at(fx, fy, fz, rcx - ocx, rcy - ocy, rcz - ocz)
            acc_b.add_at(-fx, -fy, -fz, qx, qy, qz)

    def _rollers_on_platform(
        self, plat: BodyState, outer4: BodyState, acc_p: Accumulator, acc_o: Accumulator
    ) -> None:
        law, rr = self.roller_platform_law, self.roller_radius
        p00, p01, p02, p10, p11, p12, p20, p21, p22 = plat.R
        (pcx, pcy, pcz), (pvx, pvy, pvz), (pwx, pwy, pwz) = plat.c, plat.v, plat.w
        o = outer4.R
        (ocx, ocy, ocz), (ovx, ovy, ovz), (owx, owy, owz) = outer4.c, outer4.v, outer4.w
        for x, y, z in self.roller4_local:
            rx = o[0] * x + o[1] * y + o[2] * z  # roller centre = outer4.point(r_local)[0]
            ry = o[3] * x + o[4] * y + o[5] * z
            rz = o[6] * x + o[7] * y + o[8] * z
            rcx, rcy, rcz = ocx + rx, ocy + ry, ocz + rz
            qx, qy, qz = rcx - pcx, rcy - pcy, rcz - pcz  # rel_p
            pen = ((p02 * qx + p12 * qy + p22 * qz) + rr) - self.underside_z_platform
            if pen <= 0.0:
                continue
            # vr = R_p^T (vc - vp): roller centre velocity relative to the platform point on it
            ux = (ovx + owy * rz - owz * ry) - (pvx + pwy * qz - pwz * qy)
            uy = (ovy + owz * rx - owx * rz) - (pvy + pwz * qx - pwx * qz)
            uz = (ovz + owx * ry - owy * rx) - (pvz + pwx * qy - pwy * qx)
            vrx = p00 * ux + p10 * uy + p20 * uz
            vry = p01 * ux + p11 * uy + p21 * uz
            vrz = p02 * ux + p12 * uy + p22 * uz
            fn = forces.impact_normal_force(
                pen, vrz, law.k, law.exponent, law.cmax, law.depth, self.dtm_roller4
            )
            ft = self._friction(
                (vrx, vry, 0.0), fn, law.mu_static, law.mu_dynamic, self.roller_stop
            )
            # f = R_p (ft_x, ft_y, -fn): pushes the roller down, the platform up
            fx = p00 * ft[0] + p01 * ft[1] + p02 * -fn
            fy = p10 * ft[0] + p11 * ft[1] + p12 * -fn
            fz = p20 * ft[0] + p21 * ft[1] + p22 * -fn
            acc_o.add_at(fx, fy, fz, rcx - ocx, rcy - ocy, rcz - ocz)
            acc_p.add_at(-fx, -fy, -fz, qx, qy, qz)

    def _stowed_stop(
        self, base: BodyState, plat: BodyState, acc_b: Accumulator, acc_p: Accumulator
    ) -> None:
        (x, y, z), R, c, bR, bc = self.platform_pin_local, plat.R, plat.c, base.R, base.c
        # height of the platform pin in the base frame, (R_b^T (pp - c_b))[2], to see whether the
        # stop touches (only when stowed); the rest in vectors
        qx = (c[0] + (R[0] * x + R[1] * y + R[2] * z)) - bc[0]
        qy = (c[1] + (R[3] * x + R[4] * y + R[5] * z)) - bc[1]
        qz = (c[2] + (R[6] * x + R[7] * y + R[8] * z)) - bc[2]
        pen = self.stop_z_base - (bR[2] * qx + bR[5] * qy + bR[8] * qz)
        if pen <= 0.0:
            return
        pp, vp = plat.point(self.platform_pin_local)
        rel_b = (pp[0] - base.c[0], pp[1] - base.c[1], pp[2] - base.c[2])
        vb = self._point_velocity(base, rel_b)
        vz = mul_t(base.R, (vp[0] - vb[0], vp[1] - vb[1], vp[2] - vb[2]))[2]
        fn = max(0.0, self.stop_k * pen - self.stop_c * vz)
        f = mul(base.R, (0.0, 0.0, fn))
        acc_p.add(f, pp, plat.c)
        acc_b.add((-f[0], -f[1], -f[2]), pp, base.c)

    # ------------------------------------------------------------------ queries
    def snapshot(self) -> dict[str, Any]:
        """The whole state (PyBullet's and ours) for `restore`: one settled lift serves many runs
        of a threshold search. Bit-identical continuation is tested."""
        return {
            "bullet": self.p.saveState(),
            "t": self.t,
            "piston": self.piston,
            "piston_rate": self.piston_rate,
            "gravity": self.gravity,
            "last_wheel_forces": list(self.last_wheel_forces),
            "last_ext_force": self.last_ext_force,
            "stick_anchor": list(self.stick_anchor),
            "ppd_points_local": list(self.ppd_points_local),
            "n_loads": len(self.external_loads),
            "drive": None if self.drive is None else dataclasses.replace(self.drive),
        }

    def restore(self, snap: dict[str, Any]) -> None:
        self.p.restoreState(stateId=snap["bullet"])
        self.t = snap["t"]
        self.piston = snap["piston"]
        self.piston_rate = snap["piston_rate"]
        self.set_gravity(snap["gravity"])
        self.last_wheel_forces = list(snap["last_wheel_forces"])
        self.last_ext_force = snap["last_ext_force"]
        self.stick_anchor = list(snap["stick_anchor"])
        self.ppd_points_local = list(snap["ppd_points_local"])
        del self.external_loads[snap["n_loads"] :]
        self.drive = None if snap["drive"] is None else dataclasses.replace(snap["drive"])
        self.record = None

    def set_gravity(self, g: Vec) -> None:
        self.gravity = g
        self.p.setGravity(*g)

    def part_states(self) -> dict[str, tuple[Vec, tuple[float, ...]]]:
        """World CM and quaternion of every part."""
        out = {}
        c, q = self.p.getBasePositionAndOrientation(self.base_id)
        out["base"] = (c, q)
        c, q = self.p.getBasePositionAndOrientation(self.scissor_id)
        out["inner_scissor_frame_1"] = (c, q)
        names = list(self.link_index)
        states = self.p.getLinkStates(
            self.scissor_id, list(range(len(names))), computeForwardKinematics=1
        )
        for name, s in zip(names, states, strict=True):
            out[name] = (s[0], s[1])
        return out

    def centre_of_gravity(self, include_loads: bool = True) -> Vec:
        """Mass-weighted CM of the lift (with or without the platform loads), world frame."""
        parts = self.params.parts
        states = self.part_states()
        names = [n for n in parts if include_loads or not n.startswith("load_")]
        m = sum(parts[n]["mass_kg"] for n in names)
        return tuple(
            sum(parts[n]["mass_kg"] * states[n][0][i] for n in names) / m for i in range(3)
        )  # type: ignore[return-value]

    def platform_state(self) -> BodyState:
        return self._link_states()[2]

    def platform_height(self) -> float:
        """Height of the platform floor above the road at the rear pin, m."""
        pt, _ = self.platform_state().point(self.floor_local)
        return pt[2]

    def base_state(self) -> BodyState:
        return self._base_state(self.base_id)

    def wheel_points(self) -> list[Vec]:
        base = self.base_state()
        return [base.point(w)[0] for w in self.wheel_local]

    def kinetic_energy(self) -> float:
        """Total kinetic energy of all parts, J (for energy checks)."""
        parts = self.params.parts
        total = 0.0
        pairs = [("base", self.base_id, -1), ("inner_scissor_frame_1", self.scissor_id, -1)]
        pairs += [(n, self.scissor_id, i) for n, i in self.link_index.items()]
        for name, body, link in pairs:
            if link == -1:
                _, q = self.p.getBasePositionAndOrientation(body)
                v, w = self.p.getBaseVelocity(body)
            else:
                s = self.p.getLinkState(
                    body, link, computeLinkVelocity=1, computeForwardKinematics=1
                )
                q, v, w = s[1], s[6], s[7]
            R = quat_matrix(q)
            wl = mul_t(R, w)
            inertia = parts[name]["inertia_kg_m2"]  # in the inertial frame PyBullet reports
            m = parts[name]["mass_kg"]
            total += 0.5 * m * (v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
            total += 0.5 * sum(inertia[i] * wl[i] ** 2 for i in range(3))
        return total

    def potential_energy(self) -> float:
        """Gravitational plus elastic energy of every spring element, J (for energy checks)."""
        parts = self.params.parts
        states = self.part_states()
        g = self.gravity
        total = -sum(
            parts[n]["mass_kg"] * (g[0] * c[0] + g[1] * c[1] + g[2] * c[2])
            for n, (c, _q) in states.items()
        )
        base = self._base_state(self.base_id)
        inner1 = self._base_state(self.scissor_id)
        outer1, outer4, plat = self._link_states()
        axle = (base.R[1], base.R[4], base.R[7])
        law = self.wheel_law
        for local in self.wheel_local:
            for pen, _, _ in self.road.wheel_contacts(
                base.point(local)[0], axle, self.wheel_radius
            ):
                total += law.k * pen ** (law.exponent + 1) / (law.exponent + 1)
        k = self.bushing_k
        for r_i, r_b in zip(self.bushing_inner1, self.bushing_base, strict=True):
            pi, _ = inner1.point(r_i)
            pb, _ = base.point(r_b)
            d = mul_t(base.R, (pi[0] - pb[0], pi[1] - pb[1], pi[2] - pb[2]))
            total += 0.5 * sum(k[i] * d[i] ** 2 for i in range(3))
        lw, rr = self.roller_base_law, self.roller_radius
        for r_local in self.roller1_local:
            pc, _ = outer1.point(r_local)
            q = mul_t(base.R, (pc[0] - base.c[0], pc[1] - base.c[1], pc[2] - base.c[2]))
            for pen in (self.track_z_base - (q[2] - rr), (q[2] + rr) - self.holddown_z_base):
                if pen > 0:
                    total += lw.k * pen ** (lw.exponent + 1) / (lw.exponent + 1)
        lw = self.roller_platform_law
        for r_local in self.roller4_local:
            pc, _ = outer4.point(r_local)
            q = mul_t(plat.R, (pc[0] - plat.c[0], pc[1] - plat.c[1], pc[2] - plat.c[2]))
            pen = (q[2] + rr) - self.underside_z_platform
            if pen > 0:
                total += lw.k * pen ** (lw.exponent + 1) / (lw.exponent + 1)
        s = self.p.getJointState(self.scissor_id, self.boom_joint)[0]
        total += 0.5 * self.act_k * (self.piston - s) ** 2
        return total

    def close(self) -> None:
        self.p.disconnect()
