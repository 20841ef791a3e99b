"""The C force kernel (sim/_kernel.c) gives the same bits as the Python force methods.

Each case builds and settles the same lift twice, once per path, then runs it with every state
recorded each step; any difference in any force element (a rounding, an order of operations, a
branch) shows in the recorded platform motion within a few steps and grows from there. The cases
between them reach every branch of the kernel: plane and profile roads, a curb's edge and a
pothole's walls, the pothole protection device striking, the drive and its release, the elastic
stick anchors, a sloped road, an external load, a model effect, the stowed stop, and a stiffness
ratio other than 1.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from sim import terrain
from sim.assembly import settled_lift
from sim.model import Accumulator, BodyState, ExternalLoad, LiftModel, Record, kernel_available
from sim.modes import held_params
from sim.params import LiftParams
from sim.validation import build_test

pytestmark = pytest.mark.skipif(not kernel_available(), reason="the C kernel is not built")


class _Push:
    """A model effect: a platform force that follows the chassis speed, and a softer actuator."""

    def apply(
        self,
        model: LiftModel,
        base: BodyState,
        plat: BodyState,
        acc_base: Accumulator,
        acc_plat: Accumulator,
    ) -> None:
        acc_plat.add((0.0, 50.0 + 1e3 * base.v[1], 0.0), plat.c, plat.c)
        acc_base.fz += 10.0 * plat.w[0]

    def actuator_force(
        self, model: LiftModel, stretch_m: float, rate_m_per_s: float, f_nominal: float
    ) -> float:
        return 0.9 * f_nominal


def _run(
    monkeypatch: pytest.MonkeyPatch,
    pure: bool,
    build: Callable[[], LiftModel],
    steps: int,
    prepare: Callable[[LiftModel], None] | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    monkeypatch.setenv("SCISSORLIFT_PURE_PYTHON", "1" if pure else "0")
    model = build()
    assert (model._kernel is None) is pure
    if prepare is not None:
        prepare(model)
    model.record = Record()
    wheel_rows = []
    for _ in range(steps):
        model.step()
        wheel_rows.append(tuple(model.last_wheel_forces))
    rows = np.hstack([np.asarray(model.record.rows), np.asarray(wheel_rows)])
    final = {
        "base_x_m": model.base_state().c[0],
        "platform_height_m": model.platform_height(),
        "drive_released": model.drive is not None and model.drive.released,
        "stick_anchor": list(model.stick_anchor),
    }
    model.close()
    return rows, final


def _assert_same_bits(
    monkeypatch: pytest.MonkeyPatch,
    build: Callable[[], LiftModel],
    steps: int,
    prepare: Callable[[LiftModel], None] | None = None,
) -> dict[str, Any]:
    fast, m_fast = _run(monkeypatch, False, build, steps, prepare)
    slow, m_slow = _run(monkeypatch, True, build, steps, prepare)
    assert fast.shape == slow.shape
    if not np.array_equal(fast, slow):
        first = int(np.argmax(np.any(fast != slow, axis=1)))
        worst = float(np.max(np.abs(fast - slow)))
        pytest.fail(f"C and Python paths differ from step {first} on (max {worst:.3g})")
    assert m_fast == m_slow
    return m_fast


def test_curb_impact_is_bit_identical(monkeypatch: pytest.MonkeyPatch) -> None:
    def build() -> LiftModel:
        return build_test("curb", LiftParams.default(), 0.29, 1e-3)

    final = _assert_same_bits(monkeypatch, build, 1500)
    assert 0.005 < final["base_x_m"] < 0.1  # it drove 5 mm to the curb, whose edge held it


def test_pothole_with_the_guard_striking_is_bit_identical(monkeypatch: pytest.MonkeyPatch) -> None:
    params = LiftParams.default().with_overrides({"stiffness_ratio": 0.5})

    def build() -> LiftModel:
        # a low guard (5 mm) strikes the leading edge once the wheel drops
        return build_test("pothole", params, 0.29, 1e-3, ppd_clearance_m=0.005)

    final = _assert_same_bits(monkeypatch, build, 2500)
    assert final["drive_released"]  # the wheel dropped in


def test_sloped_road_with_stick_anchors_load_and_effect_is_bit_identical(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    params = held_params({"stiffness_ratio": 2.0})

    def build() -> LiftModel:
        return settled_lift(params, 3.0, 1e-3, terrain.Plane(math.radians(3.0)))

    def prepare(model: LiftModel) -> None:
        model.external_loads.append(
            ExternalLoad(model.platform_point_local(0.0, 0.4, 1.0), lambda t: (0.0, -300.0, 0.0))
        )
        model.effects = (_Push(),)

    final = _assert_same_bits(monkeypatch, build, 1500, prepare)
    assert all(a is not None for a in final["stick_anchor"])  # the anchors held the tyres


def test_stowed_lift_on_its_stop_is_bit_identical(monkeypatch: pytest.MonkeyPatch) -> None:
    def build() -> LiftModel:
        return settled_lift(LiftParams.default(), 0.99, 1e-3)

    def prepare(model: LiftModel) -> None:  # drop the piston: the platform lands on the stop
        model.piston -= 0.01

    final = _assert_same_bits(monkeypatch, build, 800, prepare)
    assert 0.985 < final["platform_height_m"] < 0.996  # settled at 0.996 m on the stop, pressed
