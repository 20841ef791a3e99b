"""Putting the lift into a state to test: assemble at a height, settle, hold the platform height.

`settled_lift` is what every test and scenario starts from: the model assembled kinematically at
the requested platform height, settled to static equilibrium on its tyres, the pseudo-piston
re-adjusted until the platform floor is at the requested height (thesis 3.8: "the maximum platform
height was maintained by controlling the motion of the pseudo piston"), velocities zeroed.
`raise_lift` is the Fig. 7 ramp on the piston from a settled lower height.
"""

from __future__ import annotations

import math

from sim import forces
from sim import terrain as terrain_mod
from sim.forces import step_cubic
from sim.model import Drive, LiftModel
from sim.params import LiftParams

SETTLE_DAMPING = 2.0  # 1/s, temporary velocity damping while settling (removed afterwards)


def _zero_velocities(model: LiftModel) -> None:
    p = model.p
    p.resetBaseVelocity(model.base_id, (0, 0, 0), (0, 0, 0))
    p.resetBaseVelocity(model.scissor_id, (0, 0, 0), (0, 0, 0))
    for j in range(p.getNumJoints(model.scissor_id)):
        pos = p.getJointState(model.scissor_id, j)[0]
        p.resetJointState(model.scissor_id, j, pos, 0.0)


def set_damping(model: LiftModel, value: float) -> None:
    """Velocity damping (1/s) on every body; settling only, never in a measured run."""
    for body in (model.base_id, model.scissor_id):
        model.p.changeDynamics(body, -1, linearDamping=value, angularDamping=value)


def height_per_piston(model: LiftModel) -> float:
    """d(platform height)/d(actuator length) of the ideal stack at the model's arm angle."""
    k, th, h = model.kin, model.theta_build, 1e-5
    dh = k.height_for_theta(th + h) - k.height_for_theta(th - h)
    ds = k.actuator_length(th + h) - k.actuator_length(th - h)
    return dh / ds


def settle(
    model: LiftModel, duration_s: float, damping: float = SETTLE_DAMPING, ke_tol_j: float = 1e-4
) -> None:
    """Run with temporary velocity damping for at least `duration_s`, then until the kinetic
    energy falls below `ke_tol_j` (at most 4x longer)."""
    set_damping(model, damping)
    steps = int(round(duration_s / model.dt))
    check = max(1, int(0.1 / model.dt))
    for i in range(4 * steps):
        model.step()
        if i >= steps and i % check == 0 and model.kinetic_energy() < ke_tol_j:
            break
    set_damping(model, 0.0)


def settled_lift(
    params: LiftParams,
    platform_height_m: float,
    time_step_s: float = 1e-3,
    road: terrain_mod.Plane | terrain_mod.Profile | None = None,
    tolerance_m: float = 1e-4,
    max_adjustments: int = 4,
    ke_tol_j: float = 1e-4,
) -> LiftModel:
    """A lift at static equilibrium with the platform floor at `platform_height_m`; each settle
    ends once the kinetic energy is below `ke_tol_j`."""
    model = LiftModel(params, platform_height_m, time_step_s, road)
    gain = height_per_piston(model)
    settle(model, 2.0, ke_tol_j=ke_tol_j)
    for _ in range(max_adjustments):
        error = platform_height_m - model.platform_height()
        if abs(error) < tolerance_m:
            break
        model.piston += error / gain
        settle(model, 1.0, ke_tol_j=ke_tol_j)
    _zero_velocities(model)
    model.t = 0.0
    model.height_error_m = platform_height_m - model.platform_height()
    return model


def raise_lift(model: LiftModel, target_height_m: float, duration_s: float) -> None:
    """Fig. 7: move the pseudo-piston by a smooth ramp so the ideal stack reaches the target."""
    k = model.kin
    current = model.platform_height()
    theta_now = k.theta_for_height(current)
    stroke = k.actuator_length(k.theta_for_height(target_height_m)) - k.actuator_length(theta_now)
    start = model.piston
    steps = int(round(duration_s / model.dt))
    for i in range(1, steps + 1):
        s = step_cubic(i / steps, 0.0, 0.0, 1.0, 1.0)
        previous = model.piston
        model.piston = start + stroke * s
        model.piston_rate = (model.piston - previous) / model.dt
        model.piston -= model.piston_rate * model.dt  # step() integrates the rate itself
        model.step()
    model.piston_rate = 0.0


def drive_force_n(model: LiftModel, speed_m_per_s: float) -> float:
    """The traction that holds `speed_m_per_s` on a level road: the wheels are rigid to the base
    and slide (thesis 3.3), so the drive must match their friction, mu(v) times the summed wheel
    normal force of the settled lift (= its weight on a level road)."""
    law = model.wheel_law
    mu = forces.friction_coefficient(
        speed_m_per_s, law.mu_static, law.mu_dynamic, model.v_stiction, model.v_transition
    )
    return abs(mu) * sum(model.last_wheel_forces)


def set_travel_speed(
    model: LiftModel,
    speed_m_per_s: float,
    driven: bool = True,
    release_on_front_drop: bool = False,
) -> None:
    """Give every part the same forward velocity (the lift arriving at a test feature) and, when
    `driven`, switch on the drive that keeps it at that speed (`model.Drive`)."""
    model.drive = (
        Drive(drive_force_n(model, speed_m_per_s), release_on_front_drop) if driven else None
    )
    p = model.p
    p.resetBaseVelocity(model.base_id, (speed_m_per_s, 0, 0), (0, 0, 0))
    p.resetBaseVelocity(model.scissor_id, (speed_m_per_s, 0, 0), (0, 0, 0))


def arm_angle_deg(model: LiftModel) -> float:
    return math.degrees(model.theta_build)
