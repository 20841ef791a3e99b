"""Force laws as plain functions on floats (no numpy: these run inside the step loop).

- ADAMS STEP and IMPACT (thesis eq. 12-13, MSC ADAMS 2008r1 manual)
- ADAMS velocity-based Coulomb friction coefficient (stiction / dynamic transition)
- linear 6-DOF bushing (thesis eq. 14) and the translational spring-damper (thesis eq. 15)
"""

from __future__ import annotations

import math


def step_cubic(x: float, x0: float, h0: float, x1: float, h1: float) -> float:
    """ADAMS STEP: h0 for x<=x0, h1 for x>=x1, cubic h0 + (h1-h0)*s^2*(3-2s) between."""
    if x <= x0:
        return h0
    if x >= x1:
        return h1
    s = (x - x0) / (x1 - x0)
    return h0 + (h1 - h0) * s * s * (3.0 - 2.0 * s)


def impact_normal_force(
    penetration: float,
    penetration_rate: float,
    k: float,
    e: float,
    cmax: float,
    d: float,
    dt_over_mass: float = 0.0,
) -> float:
    """ADAMS IMPACT normal force (eq. 12-13) for penetration >= 0, else 0.

    penetration_rate > 0 while the bodies approach. The damping coefficient ramps from 0 at zero
    penetration to cmax at penetration d, so the force is continuous at touch-down. The result is
    clamped at zero: a contact pushes, it never pulls the bodies together on rebound.
    `dt_over_mass` > 0 applies the damping backward-Euler, c / (1 + c dt / m) (see model.py).
    """
    if penetration <= 0.0:
        return 0.0
    # step_cubic(penetration, 0.0, 0.0, d, cmax) written out (this runs ~8 times a step); the
    # same operations, so the same bits
    if penetration >= d:
        c = cmax
    else:
        s = (penetration - 0.0) / (d - 0.0)
        c = 0.0 + (cmax - 0.0) * s * s * (3.0 - 2.0 * s)
    if dt_over_mass:
        c = c / (1.0 + c * dt_over_mass)
    force = k * penetration**e + c * penetration_rate
    return force if force > 0.0 else 0.0


def friction_coefficient(
    slip_speed: float, mu_static: float, mu_dynamic: float, v_stiction: float, v_transition: float
) -> float:
    """ADAMS velocity-based Coulomb coefficient for a slip speed >= 0 (its magnitude).

    The Adams Solver contact friction law ("Contact Friction Force Calculation"):
    mu(v) = STEP(v, -vs, mu_s, vs, -mu_s) for |v| < vs, -STEP(|v|, vs, mu_s, vd, mu_d) sign(v)
    for vs <= |v| <= vd, and -mu_d sign(v) beyond. The stiction branch is one cubic through zero
    from -vs to +vs, so at small slip it acts as a viscous damper of slope 1.5 mu_s / vs (a STEP
    from 0 at rest to mu_s at vs would have zero slope there and let small slips go unresisted).
    """
    # the two step_cubic calls written out (this runs ~10 times a step), the same operations
    if slip_speed < v_stiction:  # slip_speed >= 0 > -v_stiction: inside the cubic
        x0, h0 = -v_stiction, -mu_static
        s = (slip_speed - x0) / (v_stiction - x0)
        return h0 + (mu_static - h0) * s * s * (3.0 - 2.0 * s)
    if slip_speed >= v_transition:
        return mu_dynamic
    s = (slip_speed - v_stiction) / (v_transition - v_stiction)
    return mu_static + (mu_dynamic - mu_static) * s * s * (3.0 - 2.0 * s)


def friction_force_2d(
    vx: float,
    vy: float,
    normal_force: float,
    mu_static: float,
    mu_dynamic: float,
    v_stiction: float,
    v_transition: float,
    stop_force_per_speed: float = math.inf,
) -> tuple[float, float]:
    """Friction force opposing the tangential slip velocity (vx, vy).

    `stop_force_per_speed` (N per m/s, i.e. effective mass / time step) caps the force at what
    stops the slip within one step: an explicit integrator otherwise turns the steep stiction
    ramp into a numerical instability. At any resolvable slip the ADAMS law is unchanged.
    """
    speed = math.sqrt(vx * vx + vy * vy)
    if speed == 0.0 or normal_force <= 0.0:
        return 0.0, 0.0
    mu = friction_coefficient(speed, mu_static, mu_dynamic, v_stiction, v_transition)
    magnitude = min(mu * normal_force, stop_force_per_speed * speed)
    return -magnitude * vx / speed, -magnitude * vy / speed


def bushing_force(
    displacement: tuple[float, ...],
    velocity: tuple[float, ...],
    stiffness: tuple[float, ...] | list[float],
    damping: tuple[float, ...] | list[float],
    preload: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
) -> list[float]:
    """Linear bushing (eq. 14): [F; T] = -K [x y z a b c] - C [vx vy vz wx wy wz] + [F1..T3].

    Inputs and output are the 6 components in the bushing's J frame; the force acts on the I part.
    """
    return [
        -stiffness[i] * displacement[i] - damping[i] * velocity[i] + preload[i] for i in range(6)
    ]


def spring_damper_force(
    length: float, length_rate: float, k: float, c: float, free_length: float, preload: float = 0.0
) -> float:
    """Spring-damper (eq. 15): F = -C dr/dt - K (r - l) + F1; positive pushes apart."""
    return -c * length_rate - k * (length - free_length) + preload


def static_penetration(load: float, k: float, e: float) -> float:
    """Penetration at which the IMPACT spring alone carries `load`: (load/k)^(1/e)."""
    return (load / k) ** (1.0 / e)
