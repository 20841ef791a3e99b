"""Force laws against their formulas (ADAMS STEP/IMPACT, friction, eq. 14, eq. 15)."""

import math

import pytest

from sim import forces


def test_step_cubic_endpoints_midpoint_and_monotonic():
    assert forces.step_cubic(-1, 0, 2, 1, 5) == 2
    assert forces.step_cubic(2, 0, 2, 1, 5) == 5
    assert forces.step_cubic(0.5, 0, 2, 1, 5) == pytest.approx(3.5)
    values = [forces.step_cubic(i / 50, 0, 0, 1, 1) for i in range(51)]
    assert all(b >= a for a, b in zip(values, values[1:], strict=False))
    # zero slope at both ends (cubic Hermite)
    assert forces.step_cubic(1e-4, 0, 0, 1, 1) < 1e-7


def test_impact_spring_damping_ramp_and_clamp():
    k, e, c, d = 4.4e7, 1.5, 1e4, 2.5e-3
    assert forces.impact_normal_force(-1e-3, 1.0, k, e, c, d) == 0.0
    assert forces.impact_normal_force(1e-3, 0.0, k, e, c, d) == pytest.approx(k * 1e-3**1.5)
    # full damping beyond the penetration depth d
    f = forces.impact_normal_force(3e-3, 0.1, k, e, c, d)
    assert f == pytest.approx(k * 3e-3**1.5 + c * 0.1)
    # half-way the cubic step gives half of cmax
    f = forces.impact_normal_force(d / 2, 0.1, k, e, c, d)
    assert f == pytest.approx(k * (d / 2) ** 1.5 + 0.5 * c * 0.1)
    # fast separation never pulls
    assert forces.impact_normal_force(1e-3, -100.0, k, e, c, d) == 0.0


def test_impact_backward_euler_damping_limits():
    k, e, c, d = 1e6, 1.0, 1e5, 1e-4
    plain = forces.impact_normal_force(1e-3, 0.01, k, e, c, d)
    assert forces.impact_normal_force(1e-3, 0.01, k, e, c, d, dt_over_mass=0.0) == plain
    small = forces.impact_normal_force(1e-3, 0.01, k, e, c, d, dt_over_mass=1e-9)
    assert small == pytest.approx(plain, rel=1e-3)
    dtm = 1e-3 / 10.0  # c dt / m = 10
    assert forces.impact_normal_force(1e-3, 0.01, k, e, c, d, dtm) == pytest.approx(
        k * 1e-3 + c / 11 * 0.01
    )


def test_friction_coefficient_transitions():
    args = (0.04, 0.03, 0.1, 1.0)
    assert forces.friction_coefficient(0.0, *args) == 0.0
    assert forces.friction_coefficient(0.1, *args) == pytest.approx(0.04)
    assert forces.friction_coefficient(1.0, *args) == pytest.approx(0.03)
    assert forces.friction_coefficient(5.0, *args) == pytest.approx(0.03)
    assert 0.03 < forces.friction_coefficient(0.5, *args) < 0.04


def test_friction_stiction_branch_is_adams_step_through_zero():
    """Adams Solver contact friction: mu(v) = STEP(v, -vs, mu_s, vs, -mu_s) inside +-vs, one
    cubic through zero: half of mu_s at vs/2 (cubic s = 0.75), slope 1.5 mu_s / vs at rest."""
    args = (0.04, 0.03, 0.1, 1.0)
    assert forces.friction_coefficient(0.05, *args) == pytest.approx(0.04 * 0.6875)
    slope = forces.friction_coefficient(1e-6, *args) / 1e-6
    assert slope == pytest.approx(1.5 * 0.04 / 0.1, rel=1e-4)
    # continuous at the stiction velocity
    assert forces.friction_coefficient(0.1 - 1e-9, *args) == pytest.approx(0.04, abs=1e-8)


def test_friction_force_opposes_slip_and_is_capped():
    fx, fy = forces.friction_force_2d(0.3, 0.4, 1000.0, 0.04, 0.03, 0.1, 1.0)
    speed = 0.5
    mu = forces.friction_coefficient(speed, 0.04, 0.03, 0.1, 1.0)
    assert math.hypot(fx, fy) == pytest.approx(mu * 1000.0)
    assert fx / fy == pytest.approx(0.3 / 0.4) and fx < 0
    capped = forces.friction_force_2d(
        1e-4, 0.0, 1000.0, 1.0, 1.0, 1e-3, 1e-2, stop_force_per_speed=1e4
    )
    assert capped[0] == pytest.approx(-1.0)


def test_bushing_eq14_diagonal():
    k = [4e6, 4e5, 1.18e6, 1, 2, 3]
    c = [1e5, 2e4, 8e3, 0.1, 0.2, 0.3]
    f = forces.bushing_force(
        (1e-3, 0, -2e-3, 0.1, 0, 0), (0, 0.01, 0, 0, 1, 0), k, c, (0, 0, 5, 0, 0, 0)
    )
    assert f == pytest.approx([-4e3, -200.0, 2.36e3 + 5, -0.1, -0.2, 0.0])


def test_spring_damper_eq15():
    assert forces.spring_damper_force(1.1, 0.0, 1e3, 10.0, 1.0) == pytest.approx(-100.0)
    assert forces.spring_damper_force(1.0, 2.0, 1e3, 10.0, 1.0, 5.0) == pytest.approx(-15.0)


def test_static_penetration_inverts_spring():
    pen = forces.static_penetration(3481.0, 4.4e7, 1.5)
    assert 4.4e7 * pen**1.5 == pytest.approx(3481.0)
