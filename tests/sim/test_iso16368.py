"""ISO 16368 rigid-body calculations: checked against their own closed forms and limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import iso16368
from sim.params import LiftParams


@pytest.fixture(scope="module")
def params() -> LiftParams:
    return LiftParams.default()


def test_slope_and_lateral_force_share_one_moment_balance(params: LiftParams) -> None:
    lift = iso16368.rigid_lift(params)
    phi = math.radians(iso16368.slope_overturning_deg(params))
    force = iso16368.lateral_overturning_n(params, 1.05)
    weight = lift.mass_kg * params.gravity
    # on the slope, gravity's moment about the low wheel line vanishes at the threshold
    assert weight * (lift.half_track_m * math.cos(phi) - lift.cg_m[2] * math.sin(phi)) == (
        pytest.approx(0.0, abs=1e-6)
    )
    # the lateral force's moment about the same line balances the weight's
    assert force * (lift.floor_z_m + 1.05) == pytest.approx(weight * lift.half_track_m, rel=1e-9)
    assert abs(lift.cg_m[1]) < 1e-9  # symmetric lift


def test_a_wider_track_or_lower_cg_is_more_stable(params: LiftParams) -> None:
    base = iso16368.slope_overturning_deg(params)
    wider = params.with_overrides({"geometry.track_m": params.geometry["track_m"] * 1.1})
    unloaded = params.with_overrides({"loads_on": False})
    assert iso16368.slope_overturning_deg(wider) > base
    assert iso16368.slope_overturning_deg(unloaded) > base


def test_curb_energy_method_is_eqs_1_and_2(params: LiftParams) -> None:
    lift = iso16368.rigid_lift(params)
    r, h = params.geometry["wheel_radius_m"], 0.10
    v = iso16368.curb_tip_over_speed(params, h)
    d = lift.front_axle_x_m + math.sqrt(r * r - (r - h) ** 2) - lift.cg_m[0]
    z = lift.cg_m[2] - h
    assert 0.5 * lift.mass_kg * v**2 == pytest.approx(
        lift.mass_kg * params.gravity * (math.hypot(d, z) - z), rel=1e-12
    )
    assert (
        iso16368.curb_tip_over_speed(params, 0.15) > v > iso16368.curb_tip_over_speed(params, 0.05)
    )


def test_pothole_device_inboard_narrows_the_support(params: LiftParams) -> None:
    """An inboard device puts the tipping line nearer the CG: a lower height already tips it;
    a device reaching further forward catches the lift earlier and allows more."""
    outboard = iso16368.pothole_device_height_mm(params, [(0.5, -0.34), (0.5, 0.34)])
    inboard = iso16368.pothole_device_height_mm(params, [(0.5, -0.25), (0.5, 0.25)])
    forward = iso16368.pothole_device_height_mm(params, [(0.7, -0.34), (0.7, 0.34)])
    assert 0.0 < inboard < outboard < forward


def test_fall_arrest_rigid_lift_needs_the_static_tipping_force(params: LiftParams) -> None:
    unloaded = params.with_overrides({"loads_on": False})
    lift = iso16368.rigid_lift(unloaded)
    point = (1.725, lift.floor_z_m + 1.05)
    lever = point[0] - lift.front_axle_x_m
    f_static = lift.mass_kg * unloaded.gravity * (lift.front_axle_x_m - lift.cg_m[0]) / lever
    t = np.array([0.0, 0.1, 0.3, 0.4])
    below = iso16368.fall_arrest_rear_lift_mm(
        unloaded, t, np.array([0, 0.95, 0.95, 0]) * f_static, point, 1.0
    )
    above = iso16368.fall_arrest_rear_lift_mm(
        unloaded, t, np.array([0, 1.5, 1.5, 0]) * f_static, point, 1.0
    )
    bigger = iso16368.fall_arrest_rear_lift_mm(
        unloaded, t, np.array([0, 2.0, 2.0, 0]) * f_static, point, 1.0
    )
    assert below == 0.0
    assert 0.0 < above < bigger
