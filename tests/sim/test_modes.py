"""The multibody's low modes against a linearisation of the same force elements on two rigid
bodies (sim.modes): no PyBullet joint, loop constraint, solver or time step enters the latter,
so agreement checks that the joints carry no compliance of their own, that Table 1's masses and
inertias reach PyBullet as meant, and that every element acts where and as the model applies it.

The multibody's frequencies come from free decays after a 0.2 s, 300 N push on the platform
(sideways for roll, fore-aft for pitch), tyres held by the scenarios' stick anchors, dampers on."""

from __future__ import annotations

import math

import pytest

from sim.assembly import settled_lift
from sim.modes import free_decay_hz, held_params, rigid_stack_modes

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("ratio", [0.2, 1.0, 10.0])
def test_roll_and_pitch_modes_equal_the_two_rigid_body_linearisation(ratio: float):
    model = settled_lift(held_params({"stiffness_ratio": ratio}), 5.8, 1e-3)
    lin = rigid_stack_modes(model)
    assert lin.residual_force_N < 50.0  # the settled state is an equilibrium of the same forces
    roll, pitch = lin.lowest("roll"), lin.lowest("pitch")
    assert roll.antisymmetric_share > 0.99 and pitch.antisymmetric_share < 0.01
    snap = model.snapshot()
    roll_hz = free_decay_hz(model, 1, roll.frequency_hz)
    model.restore(snap)
    pitch_hz = free_decay_hz(model, 0, pitch.frequency_hz)
    model.close()
    assert math.isclose(roll_hz, roll.frequency_hz, rel_tol=0.015), (roll_hz, roll.frequency_hz)
    assert math.isclose(pitch_hz, pitch.frequency_hz, rel_tol=0.015), (pitch_hz, pitch.frequency_hz)


def test_the_stowed_lift_rests_on_its_stop_in_the_linearisation():
    """Stowed, the platform rests on the chassis (the stop at stowed), which the linearisation
    must hold too: without it the settled state is 4695 N out of balance."""
    model = settled_lift(held_params(), 0.998, 1e-3)
    lin = rigid_stack_modes(model)
    model.close()
    assert lin.residual_force_N < 50.0
