"""Force elements of the candidate effects: their laws, and how they enter the full model."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sim.loop import elements
from sim.loop.effects import LIBRARY, EffectContext, resolve
from sim.loop.simulate import ResponseSimulator
from sim.model import Accumulator
from sim.params import LiftParams


def test_tilt_torque_pair_adds_no_net_force_or_moment():
    base = SimpleNamespace(
        R=(1, 0, 0, 0, math.cos(0.1), -math.sin(0.1), 0, math.sin(0.1), math.cos(0.1))
    )
    a, b = Accumulator(), Accumulator()
    elements.add_tilt_torque(base, a, b, 123.0)  # type: ignore[arg-type]
    assert (a.fx, a.fy, a.fz, b.fx, b.fy, b.fz) == (0, 0, 0, 0, 0, 0)
    assert (a.tx + b.tx, a.ty + b.ty, a.tz + b.tz) == pytest.approx((0, 0, 0))
    assert math.hypot(b.tx, b.ty, b.tz) == pytest.approx(123.0)


def test_smooth_and_hard_clearance_share_the_dead_zone_asymptote():
    k, g = 5e5, 1e-3
    hard = elements.HardClearance(gap_rad=g, tilt_stiffness_N_m_per_rad=k)
    smooth = elements.SmoothClearance(gap_rad=g, tilt_stiffness_N_m_per_rad=k)
    for x in (5e-3, -8e-3):  # far outside the gap the restoring law is k (x -+ g) in both
        assert smooth.torque(x, 0, 1e-3) == pytest.approx(hard.torque(x, 0, 1e-3), rel=1e-3)
    assert hard.torque(0.5 * g, 0, 1e-3) == pytest.approx(k * 0.5 * g)  # cancels k x inside
    assert abs(smooth.torque(0.5 * g, 0, 1e-3)) < abs(hard.torque(0.5 * g, 0, 1e-3))


def test_lugre_slides_at_the_coulomb_torque_and_sticks_below_it():
    lugre = elements.LuGre(torque_N_m=300.0)
    for _ in range(2000):
        tau = lugre.torque(0.0, 0.05, 5e-4)  # steady sliding far above the Stribeck rate
    assert tau == pytest.approx(-300.0, rel=0.02)
    tanh = elements.TanhCoulomb(torque_N_m=300.0)
    assert tanh.torque(0.0, 0.05, 1e-3) == pytest.approx(-300.0, rel=1e-6)
    stuck = elements.LuGre(torque_N_m=300.0)
    tau = stuck.torque(0.0, 1e-6, 5e-4)  # pre-sliding: a stiff bristle, far below Tc
    assert abs(tau) < 30.0


def test_the_coulomb_stiction_form_peaks_at_rest_and_slides_at_the_coulomb_torque():
    plain = elements.TanhCoulomb(torque_N_m=300.0)
    sticky = elements.TanhCoulomb(torque_N_m=300.0, static_ratio=1.3)
    assert sticky.torque(0.0, 0.2, 1e-3) == pytest.approx(-300.0, rel=1e-6)  # 20 x v_s
    slow = 8e-3  # 4 tanh widths: the tanh is saturated, the static peak still 1.3 x at 0.53
    ratio = sticky.torque(0.0, slow, 1e-3) / plain.torque(0.0, slow, 1e-3)
    assert ratio == pytest.approx(1.0 + 0.3 * math.exp(-(0.8**2)), rel=1e-9)
    assert sticky.torque(0.0, -slow, 1e-3) == -sticky.torque(0.0, slow, 1e-3)  # odd


def _wheel_hysteresis_loop(element: elements.TyreHysteresis, amplitude_m: float) -> np.ndarray:
    """Force of one loaded wheel over two cycles of vertical motion at 5 Hz (dt 0.1 ms)."""
    dt, f = 1e-4, 5.0
    model = SimpleNamespace(wheel_local=[(0.0, 0.0, 0.0)], last_wheel_forces=[3500.0], dt=dt)
    forces = []
    for i in range(int(2 / f / dt)):
        vz = amplitude_m * 2 * math.pi * f * math.cos(2 * math.pi * f * i * dt)
        base = SimpleNamespace(
            c=(0.0, 0.0, 0.0), point=lambda _local, vz=vz: ((0.0, 0.0, 0.0), (0.0, 0.0, vz))
        )
        acc = Accumulator()
        element.apply(model, base, None, acc, None)  # type: ignore[arg-type]
        forces.append(acc.fz)
    return np.array(forces)


def test_the_elastic_tyre_form_is_a_jenkins_element():
    k, fh = 2.1e6, 150.0
    # below the slip travel F_h / k (71 um) the loop closes on a line: a spring, no dissipation
    small = _wheel_hysteresis_loop(elements.TyreHysteresis(force_N=fh, elastic_N_per_m=k), 3e-5)
    assert np.abs(small).max() == pytest.approx(k * 3e-5, rel=0.01)
    assert np.abs(small).max() < fh
    # far above it, it slides at F_h like the library's slider, and dissipates about as much
    big = _wheel_hysteresis_loop(elements.TyreHysteresis(force_N=fh, elastic_N_per_m=k), 2e-3)
    plain = _wheel_hysteresis_loop(elements.TyreHysteresis(force_N=fh), 2e-3)
    assert np.abs(big).max() == pytest.approx(fh, rel=1e-9)
    v = np.cos(2 * math.pi * 5.0 * np.arange(len(big)) * 1e-4)  # velocity shape, for the work
    work_big, work_plain = -np.sum(big * v), -np.sum(plain * v)
    assert work_big == pytest.approx(work_plain, rel=0.1)
    assert work_big < work_plain  # the elastic stretch of each reversal dissipates nothing


def test_the_gradual_tyre_form_is_an_iwan_model_with_a_parabolic_backbone():
    k, fh = 2.1e6, 150.0
    # monotonic loading (the first quarter cycle) follows F = k x - k^2 x^2 / (4 F_h) up to
    # x = 2 F_h / k, where every slider slips and F = F_h
    for travel, expected in [(fh / k, 0.75 * fh), (0.5 * fh / k, 0.4375 * fh), (3 * fh / k, fh)]:
        iwan = elements.TyreHysteresis(force_N=fh, elastic_N_per_m=k, iwan_sliders=16)
        loop = _wheel_hysteresis_loop(iwan, travel)
        assert -loop[: len(loop) // 8].min() == pytest.approx(expected, rel=0.01), travel
    assert np.abs(loop).max() == pytest.approx(fh, rel=1e-9)  # and never above F_h


def test_the_exponential_tyre_form_bends_over_as_one_minus_exp_and_slower_than_the_even_one():
    k, fh = 2.1e6, 150.0
    # monotonic loading follows F_h (1 - exp(-k x / F_h)) (16 sliders at the exponential's
    # quantiles: a few per cent off the continuous curve); the even spread reaches F_h sooner
    for u in (0.5, 1.0, 2.0):
        expo = elements.TyreHysteresis(
            force_N=fh, elastic_N_per_m=k, iwan_sliders=16, iwan_spread="exponential"
        )
        loop = _wheel_hysteresis_loop(expo, u * fh / k)
        peak = -loop[: len(loop) // 8].min()
        assert peak == pytest.approx(fh * (1.0 - math.exp(-u)), rel=0.04), u
        even = elements.TyreHysteresis(force_N=fh, elastic_N_per_m=k, iwan_sliders=16)
        assert peak < -_wheel_hysteresis_loop(even, u * fh / k)[: len(loop) // 8].min()
    far = elements.TyreHysteresis(
        force_N=fh, elastic_N_per_m=k, iwan_sliders=16, iwan_spread="exponential"
    )
    assert np.abs(_wheel_hysteresis_loop(far, 20 * fh / k)).max() == pytest.approx(fh, rel=1e-9)


def test_an_effect_form_is_named_name_slash_form_and_an_unknown_one_is_refused():
    effect, form = resolve("coulomb_friction/stiction")
    assert (effect.name, form) == ("coulomb_friction", "stiction")
    assert resolve("clearance") == (LIBRARY["clearance"], "")
    with pytest.raises(KeyError, match="sharp, gradual"):
        resolve("clearance/round")


def test_trapped_air_library_law_is_the_second_order_expansion_of_the_exact_gas_law():
    model = SimpleNamespace(act_k=9e7)
    f0 = 6.0e4
    s0 = f0 / 9e7  # the built-in law is a spring: f0 = k s0 at rest
    for d in (2e-5, -2e-5, 1e-4, -1e-4):
        lib = elements.TrappedAir(softening=0.5)
        exact = elements.TrappedAir(softening=0.5, exact=True)
        lib.actuator_force(model, s0, 0.0, f0)
        exact.actuator_force(model, s0, 0.0, f0)
        nominal = f0 + 9e7 * d
        fl = lib.actuator_force(model, s0 + d, 0.0, nominal)
        fe = exact.actuator_force(model, s0 + d, 0.0, nominal)
        assert (fl - f0) == pytest.approx(0.5 * 9e7 * d, rel=0.05)  # softened by half
        assert (fl - f0) == pytest.approx(fe - f0, rel=0.02)
    lib = elements.TrappedAir(softening=0.5)
    lib.actuator_force(model, s0, 0.0, f0)
    up = lib.actuator_force(model, s0 + 1e-4, 0.0, f0 + 9e3) - f0
    down = f0 - lib.actuator_force(model, s0 - 1e-4, 0.0, f0 - 9e3)
    assert up > down  # stiffer in compression: the asymmetry


@pytest.fixture(scope="module")
def short_curb():
    sim = ResponseSimulator("curb", LiftParams.default(), duration_s=2.0)
    yield sim
    sim.close()


@pytest.mark.slow
def test_replay_is_exact_and_null_effects_change_nothing(short_curb):
    base = short_curb.run()
    again = short_curb.run()
    np.testing.assert_array_equal(base.accel_m_per_s2, again.accel_m_per_s2)
    context = EffectContext(short_curb.tilt_stiffness)
    for name, effect in LIBRARY.items():
        if effect.kind != "elements":
            continue
        values = {p.name: (p.null if p.size else p.probe) for p in effect.parameters}
        for form in ("", *effect.forms):
            out = short_curb.run(effect.elements(values, context, form))
            np.testing.assert_allclose(
                out.accel_m_per_s2, base.accel_m_per_s2, atol=1e-9, err_msg=f"{name}/{form}"
            )


@pytest.mark.slow
def test_tilt_stiffness_probe_is_linear_and_the_effects_change_the_response(short_curb):
    k = short_curb.tilt_stiffness()
    k_half = short_curb.tilt_stiffness(2000.0)
    assert k == pytest.approx(k_half, rel=0.05)
    assert 1e5 < k < 5e6
    base = short_curb.run().accel_m_per_s2
    context = EffectContext(short_curb.tilt_stiffness)
    for name in ("clearance", "coulomb_friction", "trapped_air", "structural_mode"):
        effect = LIBRARY[name]
        values = {p.name: p.probe for p in effect.parameters}
        out = short_curb.run(effect.elements(values, context)).accel_m_per_s2
        assert np.sqrt(np.mean((out - base) ** 2)) > 0.02, name


@pytest.mark.slow
def test_every_form_changes_its_effect_but_less_than_the_effect_itself(short_curb):
    """A form is an alternative shape of the same law: at the probe size it moves the response
    (else refitting under it could not widen anything), by less than the effect does."""
    base = short_curb.run().accel_m_per_s2
    context = EffectContext(short_curb.tilt_stiffness)
    for name, effect in LIBRARY.items():
        if effect.kind != "elements" or not effect.forms:
            continue
        values = {p.name: p.probe for p in effect.parameters}
        plain = short_curb.run(effect.elements(values, context)).accel_m_per_s2
        size = np.sqrt(np.mean((plain - base) ** 2))
        for form in effect.forms:
            other = short_curb.run(effect.elements(values, context, form)).accel_m_per_s2
            moved = np.sqrt(np.mean((other - plain) ** 2))
            assert 1e-3 * size < moved < size, (name, form, moved, size)
