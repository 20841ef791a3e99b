"""Static equilibrium: wheel deflection, wheel loads, CG against Table 6, symmetry, height hold."""

import pytest

from sim.assembly import settled_lift
from sim.params import LiftParams

TABLE6 = {  # thesis model (x, z) at each height, m
    0.998: (0.042, 0.482),
    1.530: (0.039, 0.632),
    2.155: (0.034, 0.807),
    3.052: (0.021, 1.059),
}


def wheel_penetrations(model):
    out = []
    base = model.base_state()
    axle = (base.R[1], base.R[4], base.R[7])
    for local in model.wheel_local:
        pen, _, _ = model.road.wheel_contact(base.point(local)[0], axle, model.wheel_radius)
        out.append(pen)
    return out


@pytest.fixture(scope="module")
def loaded_full():
    model = settled_lift(LiftParams.default(), 5.8)
    yield model
    model.close()


def test_fully_loaded_wheel_deflection_is_thesis_2p5mm(loaded_full):
    """Thesis 3.6: 2.5 mm average deflection under the fully loaded lift (13925 N)."""
    pens = wheel_penetrations(loaded_full)
    mean = sum(pens) / 4
    assert 1.5e-3 <= mean <= 3.5e-3, pens


def test_si_reading_of_table5_sinks_the_wheels_far_too_deep():
    """The SI reading of k (N/m^1.5) gives ~18 mm: why the model reads Table 5 in MMKS."""
    model = settled_lift(
        LiftParams.default().with_overrides({"contact_stiffness_units": "si"}), 5.8
    )
    mean = sum(wheel_penetrations(model)) / 4
    model.close()
    assert mean > 10e-3


def test_wheel_loads_carry_the_weight_and_are_symmetric(loaded_full):
    f = loaded_full.last_wheel_forces
    weight = 9.81 * sum(p["mass_kg"] for p in LiftParams.default().parts.values())
    assert sum(f) == pytest.approx(weight, rel=0.01)
    assert f[0] == pytest.approx(f[1], rel=1e-6) and f[2] == pytest.approx(f[3], rel=1e-6)
    assert f[0] > f[2]  # CG ahead of the wheelbase middle: front wheels carry more


@pytest.mark.parametrize("height", sorted(TABLE6))
def test_unloaded_cg_matches_thesis_model(height):
    params = LiftParams.default().with_overrides({"loads_on": False})
    model = settled_lift(params, height)
    x, y, z = model.centre_of_gravity()
    model.close()
    x -= params.geometry["wheel_centre_x_m"]
    tx, tz = TABLE6[height]
    assert abs(z - tz) <= 4e-3, (z, tz)
    assert abs(x - tx) <= 3e-3, (x, tx)
    assert abs(y) <= 1e-6


@pytest.mark.parametrize("height", [5.8, 0.998])
def test_platform_holds_height_for_10s(height):
    model = settled_lift(LiftParams.default(), height)
    h0 = model.platform_height()
    heights = []
    for i in range(10000):
        model.step()
        if i % 100 == 0:
            heights.append(model.platform_height())
    model.close()
    assert max(abs(h - h0) for h in heights) < 0.5e-3


def test_cg_converges_when_time_step_halves():
    params = LiftParams.default().with_overrides({"loads_on": False})
    cgs = []
    for dt in (1e-3, 5e-4):
        model = settled_lift(params, 3.052, dt)
        cgs.append(model.centre_of_gravity())
        model.close()
    assert max(abs(a - b) for a, b in zip(*cgs, strict=True)) < 0.5e-3


def test_reaches_requested_height_under_any_stiffness_ratio():
    for ratio in (0.2, 10.0):
        model = settled_lift(LiftParams.default().with_overrides({"stiffness_ratio": ratio}), 5.8)
        assert model.platform_height() == pytest.approx(5.8, abs=2e-4)
        model.close()


def test_fig7_ramp_raise_reaches_the_same_equilibrium_as_direct_assembly():
    """Raising from 2.155 m to 3.052 m by the piston ramp lands within 3 mm of assembling at
    3.052 m and settling (the ramp moves the ideal stack; elastic sag is not re-adjusted)."""
    from sim.assembly import raise_lift, settle

    params = LiftParams.default().with_overrides({"loads_on": False})
    model = settled_lift(params, 2.155)
    raise_lift(model, 3.052, duration_s=4.0)
    settle(model, 1.0)
    raised = model.centre_of_gravity()
    height = model.platform_height()
    model.close()
    direct = settled_lift(params, 3.052)
    assert height == pytest.approx(3.052, abs=3e-3)
    assert raised[2] == pytest.approx(direct.centre_of_gravity()[2], abs=3e-3)
    direct.close()
