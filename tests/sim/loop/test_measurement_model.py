"""The diagnosis's model of the measurement: the sensor's declared filter and the time-step
correction, checked against a synthetic record whose parameters are known (the generator runs
at a quarter of the diagnosis's step and filters through the declared anti-alias filter)."""

from __future__ import annotations

import json
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from sim.loop import diagnose, synth
from sim.loop.dataset import load_dataset
from sim.loop.simulate import ResponseSimulator, SimulatorCache
from sim.loop.synth import synthesize
from sim.params import LiftParams

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, tuple[float, ...]]:
    out = tmp_path_factory.mktemp("clean") / "none_1"
    path = synthesize("curb", "none", 1, out, duration_s=4.0)
    f = json.loads((out / "truth.json").read_text())["parameter_factors"]
    names = [n for n, *_r in diagnose.RECALIBRATION]
    assert names == ["stiffness_ratio_factor", "wheel_stiffness_factor", "wheel_damping_factor"]
    true = (f["stiffness_ratio"], f["wheel_stiffness_factor"], f["wheel_damping_factor"])
    return path, true


def _sse(problem: diagnose.ResponseProblem, factors: tuple[float, ...]) -> float:
    r = problem.aligned_residual(factors, ())
    return float(r @ r)


def test_the_declared_filter_and_the_step_correction_each_bring_the_model_to_the_record(clean):
    """At the true parameters the residual should be the sensor's noise and little else. The
    zero-phase stand-in for the sensor's filter, and the 1 ms step, each leave a structured
    residual on the impact; modelling the filter and correcting the step each remove most of
    it (session 8, seed 1, 6 s: SSE 4495 -> 1398 -> about 700)."""
    path, true = clean
    dataset = load_dataset(path)
    problem = diagnose.ResponseProblem(dataset)
    try:
        declared = _sse(problem, true)
        problem.correct_time_step(true)
        corrected = _sse(problem, true)
        problem.correct_time_step(None)
        problem.sensor_filter = None
        problem._raw.clear()
        zero_phase = _sse(problem, true)
    finally:
        problem.close()
    print("SSE", zero_phase, declared, corrected)
    assert declared < 0.6 * zero_phase
    assert corrected < 0.7 * declared


def test_the_step_error_is_first_order_as_the_correction_assumes(clean):
    """The correction extrapolates 2 x (half step - step) to the step-free response, which is
    right for a first-order integrator. Simulated at 1, 0.5 and 0.25 ms (the record's
    parameters, 3 s, through the sensor's filter), the errors against 0.25 ms must stand near
    (1 - 1/4) : (1/2 - 1/4) = 3 : 1, and the step-free response extrapolated from 1 and 0.5 ms
    must agree with the one extrapolated from 0.5 and 0.25 ms far better than 1 ms agrees with
    0.25 ms (session 8: rms 0.068 and 0.024 m/s^2, ratio 2.86).

    Against the step-free response extrapolated from the generator's step and twice it (1/16
    and 1/8 ms), the generator must sit a quarter as far as 0.25 ms does, and the final fit's
    extrapolation (0.5 and 0.25 ms) nearer than the screening's (1 and 0.5 ms): session 13,
    0.0037 / 0.022 and 0.0028 / 0.0075 m/s^2."""
    path, true = clean
    problem = diagnose.ResponseProblem(load_dataset(path))
    params = problem.params_for(true, ())
    sensor_filter = problem.sensor_filter
    problem.close()
    grid = np.arange(0.0, 3.0, 1e-3)
    runs = {}
    fine = synth.GENERATOR_TIME_STEP_S
    for dt in (1e-3, 5e-4, 2.5e-4, 2 * fine, fine):
        sim = ResponseSimulator("curb", params, 0.29, dt, 3.1, synth.GENERATOR_SETTLE_KE_TOL_J)
        try:
            out = sim.run()
        finally:
            sim.close()
        assert out.success
        a = diagnose._anti_aliased(out, sensor_filter)
        runs[dt] = np.column_stack([np.interp(grid, out.t_s, a[:, i]) for i in range(3)])
    ref = runs[2.5e-4]

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x[:, [0, 2]] ** 2)))  # x and z: y is ~0 by symmetry

    e1, e2 = rms(runs[1e-3] - ref), rms(runs[5e-4] - ref)
    limit_coarse = 2.0 * runs[5e-4] - runs[1e-3]
    limit_fine = 2.0 * ref - runs[5e-4]
    disagreement = rms(limit_coarse - limit_fine)
    print("rms step errors", e1, e2, disagreement)
    assert 2.2 < e1 / e2 < 4.0
    assert disagreement < 0.4 * e1
    free = 2.0 * runs[fine] - runs[2 * fine]
    generator, quarter = rms(runs[fine] - free), rms(ref - free)
    final, screening = rms(limit_fine - free), rms(limit_coarse - free)
    print("against the step-free response", generator, quarter, final, screening)
    assert generator < 0.3 * quarter
    assert final < 0.6 * screening


def test_the_fitted_model_responds_smoothly_to_its_parameters():
    """The fits difference the response over parameter steps of a fraction of a per cent, so it
    must not jump. With sim.assembly's settle (to 1e-4 J) the settled state changed in steps:
    along this line of wheel stiffness the half-step model's platform height went from -0.018
    to +0.044 mm between 1.010 and 1.0125, and that step moved the response 7 times as much as
    the steps either side (trapped air seed 5, session 10: the time-step correction computed on
    the wrong side of such a jump sent the final fit to an SSE of 2457 for 894). The fitted
    model settles to 1e-6 J (sim.loop.simulate.FIT_SETTLE_KE_TOL_J)."""
    base = LiftParams.default()
    cache = SimulatorCache("curb", 0.29, 5e-4, 1.5)  # the fit's settle, at the half step
    heights, responses = [], []
    for w in (1.005, 1.0075, 1.01, 1.0125, 1.015):
        sim = cache.get(diagnose.recalibrated(base, (1.0189, w, 0.9866)))
        responses.append(sim.run().accel_m_per_s2)
        heights.append(sim.model.height_error_m)
    cache.close()
    steps = [float(np.sqrt(np.mean((b - a) ** 2))) for a, b in pairwise(responses)]
    assert max(abs(h) for h in heights) < 5e-6  # settled to the height, not 0.02-0.04 mm off
    assert max(steps) < 1.5 * min(steps), steps  # no jump: the steps are alike


def test_the_simulator_cache_keeps_the_most_recently_used_and_what_an_evicted_one_measured():
    """A fit returns to its current point between finite-difference steps, so the cache keeps
    the most recently used simulators (it dropped the oldest-built until session 17, and rebuilt
    the current point); the tilt stiffness a simulator measured outlives it, since a rebuilt
    simulator is the same settled state."""
    base = LiftParams.default()
    cache = SimulatorCache("curb", 0.29, 1e-3, 0.2, size=2)
    a, b, c = (diagnose.recalibrated(base, (f, 1.0, 1.0)) for f in (1.0, 1.01, 1.02))
    first = cache.get(a)
    stiffness = first.tilt_stiffness()
    assert 2e5 < stiffness < 5e6  # N m/rad: 4 kN m tilts the stack by a few mrad
    cache.get(b)
    assert cache.get(a) is first  # used last: kept
    cache.get(c)  # evicts b, the least recently used
    assert cache.get(a) is first and cache.settles == 3
    cache.get(b)  # evicts c; then a, whose stiffness is kept
    cache.get(c)
    rebuilt = cache.get(a)
    assert rebuilt is not first and cache.settles == 6
    assert rebuilt.measured_tilt_stiffness == stiffness  # not probed again
    assert rebuilt.run().accel_m_per_s2.shape[1] == 3
    cache.close()
