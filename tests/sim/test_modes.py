"""The multibody's low modes against a linearisation of the same force elements on two rigid
bodies (sim.modes): no PyBullet joint, loop constraint, solver or time step enters the latter,
so agreement checks that the joints carry no compliance of their own, that Table 1's masses and
inertias reach PyBullet as meant, and that every element acts where and as the potential says.

The multibody's frequencies come from free decays after a 0.2 s, 300 N push on the platform
(sideways for roll, fore-aft for pitch), tyres held by the scenarios' stick anchors, dampers on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import analysis
from sim.assembly import settled_lift
from sim.model import ExternalLoad, LiftModel
from sim.modes import rigid_stack_modes
from sim.params import LiftParams
from sim.scenarios.common import HIGH_ROAD_FRICTION, ROAD_STICK_STIFFNESS_N_PER_M

pytestmark = pytest.mark.slow
DT = 1e-3
RECORD_S = 16.0  # the damped-sine fit settles to 1 % from ~12 s at the lowest mode (0.43 Hz)


def held_lift(ratio: float) -> LiftModel:
    params = LiftParams.default().with_overrides(
        {
            "stiffness_ratio": ratio,
            "road_friction_override": HIGH_ROAD_FRICTION,
            "road_stick_stiffness_N_per_m": ROAD_STICK_STIFFNESS_N_PER_M,
        }
    )
    return settled_lift(params, 5.8, DT)


def free_decay_hz(model: LiftModel, axis: int, guess_hz: float) -> float:
    """Frequency of the platform's sway (axis 1) or surge (axis 0) after a short push."""
    t0 = model.t
    push = (300.0, 0.0, 0.0) if axis == 0 else (0.0, 300.0, 0.0)
    still = (0.0, 0.0, 0.0)
    model.external_loads[:] = [
        ExternalLoad((0.0, 0.0, 1.0), lambda t: push if t < t0 + 0.2 else still)
    ]
    times, xs = [], []
    for i in range(int(RECORD_S / DT)):
        model.step()
        if i % 5 == 0:
            times.append(model.t - t0)
            xs.append(model.platform_state().c[axis])
    t, x = np.array(times), np.array(xs)
    keep = t > 0.5  # after the push
    fs = 1.0 / (t[1] - t[0])
    f = analysis.dominant_frequency(x[keep], fs, (0.5 * guess_hz, 1.5 * guess_hz))
    return analysis.damped_sine_fit(t[keep], x[keep], f)["frequency_hz"]


@pytest.mark.parametrize("ratio", [0.2, 1.0, 10.0])
def test_roll_and_pitch_modes_equal_the_two_rigid_body_linearisation(ratio: float):
    model = held_lift(ratio)
    lin = rigid_stack_modes(model)
    assert lin.residual_force_N < 50.0  # the settled state is an equilibrium of the potential
    roll, pitch = lin.lowest("roll"), lin.lowest("pitch")
    assert roll.antisymmetric_share > 0.99 and pitch.antisymmetric_share < 0.01
    snap = model.snapshot()
    roll_hz = free_decay_hz(model, 1, roll.frequency_hz)
    model.restore(snap)
    pitch_hz = free_decay_hz(model, 0, pitch.frequency_hz)
    model.close()
    assert math.isclose(roll_hz, roll.frequency_hz, rel_tol=0.015), (roll_hz, roll.frequency_hz)
    assert math.isclose(pitch_hz, pitch.frequency_hz, rel_tol=0.015), (pitch_hz, pitch.frequency_hz)
