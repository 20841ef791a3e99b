"""The settled lift's low modes from a linearisation on two rigid bodies: an independent check
of the multibody (docs/model.md, "The low modes, two ways").

The base is one body; the stack (inner frame 1 and everything carried on it: frames, actuator,
platform, loads) is the other. In the thesis's model the stack is rigid in roll, yaw and sway:
its pins are ideal revolute joints about Y and its loops are closed by constraints (Table 2). In
pitch it is rigid but for the scissor's one mechanism freedom, held by the actuator's 9e7 N/m
spring, which is a mode of its own near 5.5 Hz. So below ~3 Hz the lift is two rigid bodies on
the force elements, and nothing of PyBullet (joints, loop constraints, the solver, the time
step) enters this linearisation:

- the four wheel-road contacts (Table 5 id 1, IMPACT) on the terrain's own contact geometry, with
  the tyres held by their stick anchors (the scenarios' high friction; without anchors the
  tangential road friction is viscous at rest and the lift has no sway or surge stiffness);
- the two bushings (eq. 14, id 6), translational and rotational;
- the two outer-frame-1 rollers on the base track (id 4, IMPACT) and their hold-down;
- the stop at stowed (the platform's rear pin on the chassis), which only the stowed lift
  touches;
- gravity.

The stiffness matrix is minus the derivative of the generalised forces (each body's net force
and moment, the forces applied where and as LiftModel applies them) about the settled state, by
central differences in the twelve displacements (each body's CM displacement and a rotation
vector); the mass matrix is each body's mass and its inertia about its CM, built from Table 1
(params) and the parts' settled positions. K v = w^2 M v gives the modes. Damping is left out:
the structure's damping ratio is ~0.02 (log decrement 0.13), which moves a frequency by 0.02 %.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.linalg import eig
from scipy.spatial.transform import Rotation

from sim import analysis
from sim.params import LiftParams
from sim.scenarios.common import HELD_TYRES

if TYPE_CHECKING:
    from sim.model import LiftModel

BASE = "base"
STEP = 1e-5  # m and rad: the finite-difference step (wheel and roller penetrations are ~1 mm)
ANTISYMMETRIC = (1, 3, 5, 7, 9, 11)  # sway, roll, yaw of base then stack (y, rx, rz)


@dataclass(frozen=True)
class Mode:
    frequency_hz: float
    antisymmetric_share: float  # 1: roll, sway, yaw (antisymmetric about XZ); 0: pitch, bounce
    shape: tuple[float, ...]  # base (dx, dy, dz, rx, ry, rz), then stack; unit length

    @property
    def kind(self) -> str:
        return "roll" if self.antisymmetric_share > 0.5 else "pitch"


@dataclass(frozen=True)
class Body:
    mass_kg: float
    cm_m: np.ndarray
    inertia_kg_m2: np.ndarray  # about the CM, world axes


def rigid_bodies(model: LiftModel) -> tuple[Body, Body]:
    """Base and stack: Table 1 masses and inertias (each part's principal axes as the model's
    CM frame holds them), at the parts' settled positions."""
    states = model.part_states()
    groups: dict[str, list[tuple[float, np.ndarray, np.ndarray]]] = {"base": [], "stack": []}
    for name, part in model.params.parts.items():
        c, q = states[name]
        R = Rotation.from_quat(q).as_matrix()
        inertia = R @ np.diag(part["inertia_kg_m2"]) @ R.T
        groups["base" if name == BASE else "stack"].append((part["mass_kg"], np.array(c), inertia))
    out = []
    for items in groups.values():
        m = float(sum(i[0] for i in items))
        cm = np.sum([i[0] * i[1] for i in items], axis=0) / m
        inertia = np.zeros((3, 3))
        for mi, ci, Ii in items:
            d = ci - cm
            inertia += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
        out.append(Body(m, cm, inertia))
    return out[0], out[1]


def _add(Q: np.ndarray, body: int, f: np.ndarray, at: np.ndarray, cm: np.ndarray) -> None:
    """A force f at world point `at` on body 0 (base) or 1 (stack): its generalised force."""
    i = 6 * body
    rx, ry, rz = at[0] - cm[0], at[1] - cm[1], at[2] - cm[2]
    fx, fy, fz = f[0], f[1], f[2]
    Q[i] += fx
    Q[i + 1] += fy
    Q[i + 2] += fz
    Q[i + 3] += ry * fz - rz * fy  # (at - cm) x f, written out: np.cross was 60 % of the time
    Q[i + 4] += rz * fx - rx * fz
    Q[i + 5] += rx * fy - ry * fx


class TwoBodyForces:
    """The generalised forces (each body's net force and moment about its CM) of gravity and of
    every element between base, stack and road, as the model applies them, as a function of the
    twelve displacements from the settled state. Forces, not a potential: the stick anchor
    stretches with the wheel's geometric contact point but acts on the base's material point
    there, so in pitch (the disc rocks on the road) the element is not conservative and its
    stiffness matrix is not symmetric; in roll the thin disc's contact point is body-fixed."""

    def __init__(self, model: LiftModel, base: Body, stack: Body):
        self.model, self.base, self.stack = model, base, stack
        states = model.part_states()

        def frame(name: str) -> tuple[np.ndarray, np.ndarray]:
            c, q = states[name]
            return np.array(c), Rotation.from_quat(q).as_matrix()

        # each element's body-fixed point as an offset from its body's CM at rest (world axes)
        cb, self.Rb0 = frame(BASE)
        ci, self.Ri0 = frame("inner_scissor_frame_1")
        co, Ro0 = frame("outer_scissor_frame_1")
        cp, Rp0 = frame("main_platform_and_extension")
        self.stop_stack = Rp0 @ np.array(model.platform_pin_local) + cp - stack.cm_m
        self.bushing_stack = [
            self.Ri0 @ np.array(r) + ci - stack.cm_m for r in model.bushing_inner1
        ]
        self.bushing_base = [self.Rb0 @ np.array(r) + cb - base.cm_m for r in model.bushing_base]
        self.roller_stack = [Ro0 @ np.array(r) + co - stack.cm_m for r in model.roller1_local]
        self.wheel_base = [self.Rb0 @ np.array(r) + cb - base.cm_m for r in model.wheel_local]
        self.anchors = [None if a is None else np.array(a) for a in model.stick_anchor]
        self.g = np.array(model.gravity)  # may be set: the tilt table turns gravity (sim.statics)
        self.push = np.zeros(3)  # may be set: a world force on the stack at the point below
        self.push_at = np.zeros(3)  # stack-fixed, as an offset from its CM at rest

    def stack_point(self, world_point: np.ndarray) -> np.ndarray:
        """A world point at rest as the stack-fixed offset `push_at` takes it."""
        return np.asarray(world_point, float) - self.stack.cm_m

    def __call__(self, q: np.ndarray) -> np.ndarray:
        m, base, stack = self.model, self.base, self.stack
        rb = Rotation.from_rotvec(q[3:6]).as_matrix()
        rs = Rotation.from_rotvec(q[9:12]).as_matrix()
        Rb, Ri = rb @ self.Rb0, rs @ self.Ri0
        cb, cs = base.cm_m + q[0:3], stack.cm_m + q[6:9]
        Q = np.zeros(12)
        Q[0:3] += base.mass_kg * self.g
        Q[6:9] += stack.mass_kg * self.g
        if self.push.any():
            _add(Q, 1, self.push, cs + rs @ self.push_at, cs)
        # bushings (LiftModel._bushings): f = -R_b K R_b^T (p_inner1 - p_base), both bodies
        # pushed at the inner frame's point; the small-angle torque -K_rot a on each of the two
        k = np.array(m.bushing_k)
        for r_s, r_b in zip(self.bushing_stack, self.bushing_base, strict=True):
            pi = cs + rs @ r_s
            f = Rb @ (-k[:3] * (Rb.T @ (pi - (cb + rb @ r_b))))
            _add(Q, 1, f, pi, cs)
            _add(Q, 0, -f, pi, cb)
        M = Rb.T @ Ri
        a = 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
        torque = Rb @ (-k[3:] * a)
        Q[9:12] += 2 * torque
        Q[3:6] -= 2 * torque
        # rollers on the base track and their hold-down (LiftModel._rollers_on_base); their
        # friction is viscous at rest and adds no stiffness
        law = m.roller_base_law
        for r_s in self.roller_stack:
            rc = cs + rs @ r_s
            h = (Rb.T @ (rc - cb))[2]
            down = m.track_z_base - (h - m.roller_radius)
            up = (h + m.roller_radius) - m.holddown_z_base
            fn = (
                law.k * down**law.exponent
                if down > 0
                else -law.k * up**law.exponent
                if up > 0
                else 0.0
            )
            _add(Q, 1, fn * Rb[:, 2], rc, cs)
            _add(Q, 0, -fn * Rb[:, 2], rc, cb)
        # the stop at stowed: the platform's rear pin on the chassis (LiftModel._stowed_stop)
        pin = cs + rs @ self.stop_stack
        pen = m.stop_z_base - (Rb.T @ (pin - cb))[2]
        if pen > 0.0:
            f = m.stop_k * pen * Rb[:, 2]
            _add(Q, 1, f, pin, cs)
            _add(Q, 0, -f, pin, cb)
        for _wheel, _fn, f, pt in self._wheel_forces(cb, rb):
            _add(Q, 0, f, pt, cb)
        return Q

    def _wheel_forces(
        self, cb: np.ndarray, rb: np.ndarray
    ) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
        """(wheel, normal force, force, point) of every wheel-road contact (LiftModel._wheels),
        the tyres held by their stick anchors up to mu N; a sliding anchor's force is capped,
        not dragged (the loading paths here are monotonic)."""
        m, law = self.model, self.model.wheel_law
        axle = tuple((rb @ self.Rb0)[:, 1])
        out = []
        for i, (r_w, anchor) in enumerate(zip(self.wheel_base, self.anchors, strict=True)):
            centre = cb + rb @ r_w
            contacts = m.road.wheel_contacts(tuple(centre), axle, m.wheel_radius)
            for j, (pen, n_, pt_) in enumerate(contacts):
                n, pt = np.array(n_), np.array(pt_)
                fn = law.k * pen**law.exponent
                f = fn * n
                if j == 0 and anchor is not None and m.stick_k > 0.0:
                    u = pt - anchor
                    ft = -m.stick_k * (u - (u @ n) * n)
                    size = float(np.linalg.norm(ft))
                    if size > law.mu_static * fn:
                        ft *= law.mu_static * fn / size
                    f += ft
                out.append((i, fn, f, pt))
        return out

    def wheel_normal_N(self, q: np.ndarray) -> np.ndarray:
        """Each wheel's normal load (fl, fr, rl, rr) at the displacements q."""
        rb = Rotation.from_rotvec(q[3:6]).as_matrix()
        loads = np.zeros(4)
        for i, fn, _f, _pt in self._wheel_forces(self.base.cm_m + q[0:3], rb):
            loads[i] += fn
        return loads


def _stiffness(forces: TwoBodyForces, h: float = STEP) -> tuple[np.ndarray, np.ndarray]:
    """The generalised forces at rest and K = -dQ/dq by central differences (at an equilibrium
    the rotation vector's parametrisation does not enter K: it multiplies Q, which is zero)."""
    eye = np.eye(12) * h
    K = np.column_stack([-(forces(eye[j]) - forces(-eye[j])) / (2 * h) for j in range(12)])
    return forces(np.zeros(12)), K


@dataclass(frozen=True)
class Linearisation:
    modes: list[Mode]  # lowest first
    residual_force_N: float  # largest net generalised force at the settled state (N, N m)

    def lowest(self, kind: str) -> Mode:
        return next(m for m in self.modes if m.kind == kind)


def rigid_stack_modes(model: LiftModel) -> Linearisation:
    """The lift's modes as two rigid bodies on its force elements, about its current (settled)
    state. The net generalised force at that state is returned as a check that it is an
    equilibrium of the same forces: a few newtons against the ~14 kN the wheels carry."""
    base, stack = rigid_bodies(model)
    residual, K = _stiffness(TwoBodyForces(model, base, stack))
    M = np.zeros((12, 12))
    M[0:3, 0:3], M[3:6, 3:6] = base.mass_kg * np.eye(3), base.inertia_kg_m2
    M[6:9, 6:9], M[9:12, 9:12] = stack.mass_kg * np.eye(3), stack.inertia_kg_m2
    w2, vecs = eig(K, M)
    modes = []
    for k in np.argsort(w2.real):
        v = vecs[:, k].real
        v = v / np.linalg.norm(v)
        share = float(np.linalg.norm(v[list(ANTISYMMETRIC)]))
        f = float(np.sqrt(max(w2[k].real, 0.0)) / (2 * np.pi))
        modes.append(Mode(f, share, tuple(float(x) for x in v)))
    return Linearisation(modes, float(np.max(np.abs(residual))))


def held_params(overrides: dict[str, Any] | None = None) -> LiftParams:
    """The default parameters with the tyres held as on the tilt table (friction 1.0 and a stick
    anchor per tyre), which the modes assume, and any overrides."""
    return LiftParams.default().with_overrides({**HELD_TYRES, **(overrides or {})})


def free_decay_hz(
    model: LiftModel, axis: int, guess_hz: float, record_s: float = 16.0, push_n: float = 300.0
) -> float:
    """The multibody's own frequency, to set beside a linearised one: the platform CM's sway
    (axis 1) or surge (axis 0) after a 0.2 s push at the platform, read by a damped-sine fit
    from 0.5 s on (the fit settles to 1 % from ~12 s at the lowest mode, 0.43 Hz at SR 0.2).
    The push replaces the model's external loads."""
    from sim.model import ExternalLoad

    t0 = model.t
    push = (push_n, 0.0, 0.0) if axis == 0 else (0.0, push_n, 0.0)
    still = (0.0, 0.0, 0.0)
    model.external_loads[:] = [
        ExternalLoad((0.0, 0.0, 1.0), lambda t: push if t < t0 + 0.2 else still)
    ]
    every = max(1, int(round(0.005 / model.dt)))  # 200 Hz
    times, xs = [], []
    for i in range(int(round(record_s / model.dt))):
        model.step()
        if i % every == 0:
            times.append(model.t - t0)
            xs.append(model.platform_state().c[axis])
    t, x = np.array(times), np.array(xs)
    keep = t > 0.5
    fs = 1.0 / (t[1] - t[0])
    f = analysis.dominant_frequency(x[keep], fs, (0.5 * guess_hz, 1.5 * guess_hz))
    return analysis.damped_sine_fit(t[keep], x[keep], f)["frequency_hz"]
