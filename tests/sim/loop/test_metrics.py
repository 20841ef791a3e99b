"""Residual metrics and fitting statistics on signals whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.loop import fitting
from sim.loop.effects import LIBRARY, rotate_sensor
from sim.loop.residual import effective_samples, envelope_trend, ljung_box, missing_peaks
from sim.params import LiftParams

FS = 200.0


def ar1(n, rho, seed=0):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=n)
    x = np.zeros(n)
    for i in range(1, n):
        x[i] = rho * x[i - 1] + e[i]
    return x


def test_effective_samples_of_white_noise_is_n_and_of_ar1_the_textbook_ratio():
    n = 20000
    white = np.random.default_rng(1).normal(size=n)
    assert effective_samples(white) == pytest.approx(n, rel=0.1)
    rho = 0.9  # n_eff = n (1 - rho) / (1 + rho) for AR(1)
    assert effective_samples(ar1(n, rho)) == pytest.approx(n * (1 - rho) / (1 + rho), rel=0.25)


def test_ljung_box_accepts_white_noise_and_rejects_autocorrelation():
    assert ljung_box(np.random.default_rng(2).normal(size=2000))["ljung_box_p"] > 0.01
    assert ljung_box(ar1(2000, 0.5))["ljung_box_p"] < 1e-6


def decay(t, f, amplitude_of_t):
    return amplitude_of_t * np.sin(2 * math.pi * f * t)


def test_envelope_sees_linear_decay_as_growing_decrement_and_exponential_as_constant():
    t = np.arange(0, 8, 1 / FS)
    f = 1.2
    exp_env = np.exp(-0.1 * 2 * math.pi * f * t / (2 * math.pi) * 2 * math.pi * 0.05)
    exponential = envelope_trend(decay(t, f, np.exp(-0.3 * f * t)), FS, f)
    coulomb = envelope_trend(decay(t, f, np.clip(1.0 - 0.11 * t, 0.0, None)), FS, f)
    assert exp_env[0] == 1.0
    assert exponential["log_decrement_small_amplitude"] == pytest.approx(
        exponential["log_decrement_large_amplitude"], rel=0.15
    )
    assert exponential["log_decrement_large_amplitude"] == pytest.approx(0.3, rel=0.15)
    assert coulomb["log_decrement_small_amplitude"] > 1.5 * coulomb["log_decrement_large_amplitude"]
    assert coulomb["frequency_large_amplitude_hz"] == pytest.approx(f, rel=0.03)


def test_a_peak_the_model_lacks_is_found_at_its_frequency():
    t = np.arange(0, 6, 1 / FS)
    rng = np.random.default_rng(3)
    model = np.exp(-0.2 * t) * np.sin(2 * math.pi * 1.1 * t)
    extra = 0.2 * np.exp(-0.1 * t) * np.sin(2 * math.pi * 3.4 * t)
    peaks = missing_peaks(extra + 0.01 * rng.normal(size=len(t)), model, FS)
    assert peaks and peaks[0]["frequency_hz"] == pytest.approx(3.4, abs=0.3)
    assert missing_peaks(0.01 * rng.normal(size=len(t)), model, FS) == []


def test_a_weak_peak_beside_a_large_pitch_residual_is_found_and_its_frequency_refined():
    """A lightly damped arm mode carries a fraction of the power of a mistuned pitch mode's
    residual; judged against the largest peak it was hidden (session 6, structural mode 0/4)."""
    t = np.arange(0, 6, 1 / FS)
    rng = np.random.default_rng(4)
    model = np.exp(-0.2 * t) * np.sin(2 * math.pi * 1.1 * t)
    pitch_error = np.exp(-0.2 * t) * np.sin(2 * math.pi * 1.05 * t) - model
    arm = 0.05 * np.exp(-0.3 * t) * np.sin(2 * math.pi * 3.23 * t)
    noise = 0.003 * rng.normal(size=len(t))
    peaks = missing_peaks(pitch_error + arm + noise, model, FS)
    assert [p["frequency_hz"] for p in peaks] == [pytest.approx(3.23, abs=0.03)]
    assert missing_peaks(pitch_error + noise, model, FS) == []


def test_a_pitched_sensor_reads_gravity_on_its_x_axis():
    g = np.array([[0.0, 0.0, 9.81]])
    pitched = rotate_sensor(g, 0.0, 0.02, 0.0)
    assert pitched[0, 0] == pytest.approx(-9.81 * math.sin(0.02))
    assert pitched[0, 2] == pytest.approx(9.81 * math.cos(0.02))
    rolled = rotate_sensor(g, 0.03, 0.0, 0.0)
    assert rolled[0, 1] == pytest.approx(9.81 * math.sin(0.03))
    assert np.linalg.norm(rotate_sensor(g, 0.1, -0.2, 0.3)) == pytest.approx(9.81)


def test_bounded_fit_recovers_parameters_and_its_interval_covers_them():
    rng = np.random.default_rng(4)
    t = np.linspace(0, 5, 400)
    truth = np.array([1.3, 0.4])
    covered = 0
    for seed in range(20):
        noise = np.random.default_rng(seed).normal(0, 0.05, len(t))

        def fun(x, noise=noise):
            return x[0] * np.exp(-x[1] * t) - (truth[0] * np.exp(-truth[1] * t) + noise)

        fit = fitting.bounded_fit(
            fun, np.array([1.0, 1.0]), np.zeros(2), np.array([3.0, 2.0]), lambda r: 1.0,
            step=1e-4, max_nfev=50,
        )  # fmt: skip
        assert fit.values == pytest.approx(truth, rel=0.1)
        covered += all(lo <= v <= hi for v, (lo, hi) in zip(truth, fit.intervals, strict=True))
    assert covered >= 16  # 95 % intervals: 19 of 20 expected
    assert rng is not None


def test_bounded_fit_takes_a_step_per_parameter_fine_enough_for_a_ringing_frequency():
    """A lightly damped ringing's phase turns by 2 pi df t: the default 2 % of the bounds
    (0.21 Hz here) steps across its narrow minimum and the fit leaves it (session 11: the
    structural mode, seed 5); a per-parameter step of 0.005 Hz stays inside."""
    t = np.linspace(0.0, 8.0, 800)
    low, high = np.array([0.0, 1.5]), np.array([2.0, 12.0])

    def ringing(x: np.ndarray) -> np.ndarray:
        return x[0] * np.exp(-0.25 * t) * np.sin(2 * np.pi * x[1] * t)

    data = ringing(np.array([1.0, 2.69])) + np.random.default_rng(1).normal(0, 0.02, len(t))
    fits = {
        label: fitting.bounded_fit(
            lambda x: ringing(x) - data,
            np.array([0.8, 2.76]),
            low,
            high,
            lambda r: 1.0,
            step=step,
            max_nfev=6,
        )
        for label, step in (("coarse", 0.02), ("fine", np.array([0.02, 0.005 / 10.5])))
    }
    fine = fits["fine"]
    assert fine.values == pytest.approx([1.0, 2.69], rel=0.02)
    assert fine.intervals[1][0] <= 2.69 <= fine.intervals[1][1]
    assert abs(fits["coarse"].values[1] - 2.69) > 0.02  # the default step loses the minimum


def test_the_per_channel_covariance_covers_a_parameter_a_noisy_channel_alone_carries():
    """Two channels interleaved, as an accelerometer's axes are: `a` lives in a channel with
    noise 1, `b` in one with noise 0.05. One pooled variance (0.5) makes `a`'s interval too
    narrow by sqrt(2) (83 % coverage) and `b`'s ten times too wide; each channel's own variance
    (channels=2) gives 95 % for both."""
    t = np.linspace(0.0, 4.0, 300)
    ua, ub = np.sin(2.1 * t), np.cos(0.7 * t) + 0.3 * t
    truth = np.array([0.8, 1.5])
    covered = {1: np.zeros(2), 2: np.zeros(2)}
    draws = 200
    for seed in range(draws):
        rng = np.random.default_rng(seed)
        noise = rng.normal(0, 1.0, len(t)), rng.normal(0, 0.05, len(t))
        data = np.column_stack([truth[0] * ua + noise[0], truth[1] * ub + noise[1]])

        def fun(x: np.ndarray, data: np.ndarray = data) -> np.ndarray:
            return (np.column_stack([x[0] * ua, x[1] * ub]) - data).ravel()

        for channels in (1, 2):
            fit = fitting.bounded_fit(
                fun, np.array([1.0, 1.0]), np.zeros(2), np.array([3.0, 3.0]), lambda r: 1.0,
                step=1e-3, max_nfev=20, channels=channels,
            )  # fmt: skip
            inside = [lo <= v <= hi for v, (lo, hi) in zip(truth, fit.intervals, strict=True)]
            covered[channels] += inside
    assert covered[2][0] >= 0.91 * draws and covered[2][1] >= 0.91 * draws
    assert covered[1][0] <= 0.89 * draws  # pooled: `a` under-covered
    assert covered[1][1] == draws  # and `b` over-covered


def test_the_per_channel_covariance_takes_noise_that_grows_with_the_signal():
    """Noise proportional to the regressor (as timing jitter's is to the signal's slope) makes
    the parameter's variance sum u_i^2 s_i^2 / (sum u_i^2)^2, larger than a residual variance
    says (its intervals: 105 of 200 hold the truth); the per-sample scores J_i r_i of
    fitting.channel_covariance take it (190 of 200)."""
    t = np.linspace(0.0, 4.0, 400)
    u = np.exp(-1.5 * t) * np.sin(9.0 * t)
    covered = {1: 0, 2: 0}
    draws = 200
    for seed in range(draws):
        rng = np.random.default_rng(seed)
        first = 0.7 * u + rng.normal(0, 1.0, len(t)) * (0.02 + 0.5 * np.abs(u))
        second = rng.normal(0, 0.1, len(t))
        data = np.column_stack([first, second])

        def fun(x: np.ndarray, data: np.ndarray = data) -> np.ndarray:
            return (np.column_stack([x[0] * u, np.full_like(u, x[1])]) - data).ravel()

        for channels in (1, 2):
            fit = fitting.bounded_fit(
                fun, np.array([1.0, 0.5]), np.zeros(2), np.array([2.0, 1.0]), lambda r: 1.0,
                step=1e-3, max_nfev=20, channels=channels,
            )  # fmt: skip
            covered[channels] += bool(fit.intervals[0][0] <= 0.7 <= fit.intervals[0][1])
    assert covered[2] >= 0.91 * draws
    assert covered[1] <= 0.85 * draws


def test_bounded_fit_respects_bounds():
    fit = fitting.bounded_fit(
        lambda x: x - 5.0, np.array([0.5]), np.array([0.0]), np.array([1.0]), lambda r: 1.0
    )
    assert fit.values[0] == pytest.approx(1.0)


def test_block_bootstrap_interval_excludes_zero_only_for_a_real_improvement():
    rng = np.random.default_rng(5)
    before = rng.normal(size=600) ** 2
    better = fitting.block_bootstrap(before, 0.5 * before, np.ones(600), 50)
    assert better["improvement"] == pytest.approx(0.5)
    assert better["improvement_ci95"][0] > 0.3
    same = fitting.block_bootstrap(before, rng.permutation(before), np.ones(600), 50)
    lo, hi = same["improvement_ci95"]
    assert lo < 0 < hi


def test_information_criterion_penalises_parameters_that_do_not_help():
    ic0 = fitting.information_criterion(100.0, 1000, 50.0, 3)
    assert fitting.information_criterion(100.0, 1000, 50.0, 4) > ic0
    assert fitting.information_criterion(50.0, 1000, 50.0, 4) < ic0


def test_every_library_effect_honours_the_contract():
    names = set(LIBRARY)
    assert {
        "clearance", "coulomb_friction", "quadratic_damping", "tyre_hysteresis", "trapped_air",
        "structural_mode", "sensor_misalignment", "mass_offset",
    } <= names  # fmt: skip
    for effect in LIBRARY.values():
        d = effect.describe()
        assert d["changes"] and d["signature"]
        assert any(p.size for p in effect.parameters)
        for p in effect.parameters:
            assert p.low <= p.probe <= p.high
            assert p.low <= p.plausible[0] < p.plausible[1] <= p.high
            assert p.low <= p.null <= p.high or not p.size


def test_the_mass_offset_forms_move_the_platform_cm_with_the_mass():
    base = LiftParams.default()
    effect = LIBRARY["mass_offset"]
    assert set(effect.describe()["forms"]) == {"forward", "rearward"}

    def cm_x(form: str) -> float:
        p = effect.params(base, {"platform_mass_offset_kg": 40.0}, form).to_dict()
        return p["parts"]["main_platform_and_extension"]["cm_m"][0]

    m = base.to_dict()["parts"]["main_platform_and_extension"]["mass_kg"]
    x0 = cm_x("")
    assert x0 == base.to_dict()["parts"]["main_platform_and_extension"]["cm_m"][0]
    assert cm_x("forward") - x0 == pytest.approx(0.3 * 40.0 / (m + 40.0), rel=1e-12)
    assert cm_x("rearward") - x0 == pytest.approx(-0.3 * 40.0 / (m + 40.0), rel=1e-12)


def test_an_effect_whose_reported_interval_reaches_zero_is_doubtful():
    """Rule (c) on the interval the report states: clearance x0.5 seed 1 of session 11 had a
    5.3 kg structural mode selected, 1.5-9.0 kg under its stated law and -0.2-10.7 kg once the
    heavy-damping form widened it; the frequency is not a size and does not count."""
    from sim.loop.diagnose import Candidate, doubtful_effects

    def mode(mass_kg: list[float]) -> Candidate:
        return Candidate(
            "structural_mode", 0.5, intervals={"modal_mass_kg": mass_kg, "frequency_hz": [5.1, 5.7]}
        )

    gap = Candidate("clearance", 0.9, intervals={"gap_rad": [3.3e-4, 3.4e-4]})
    assert doubtful_effects([gap, mode([1.48, 9.05])]) == []
    assert doubtful_effects([gap, mode([-0.17, 10.7])]) == [1]
    assert doubtful_effects([mode([-0.17, 10.7]), gap]) == [0]  # the first effect too


def test_cached_filter_designs_equal_fresh_ones_and_a_caller_cannot_alter_them():
    """analysis.butter_sos caches scipy's designs (session 16): the filters must be the ones a
    fresh design gives, on every rate and type the loop uses, and a caller writing into the
    array it got must not change what the next caller gets."""
    from scipy import signal

    from sim import analysis
    from sim.loop import residual

    y = np.random.default_rng(2).normal(size=(2000, 3))
    for fs in (FS, 1000.0, 1.0 / float(np.median(np.diff(np.arange(0.0, 2.0, 2.5e-4))))):
        fresh = signal.butter(4, residual.BAND_HZ[1], fs=fs, output="sos")
        np.testing.assert_array_equal(residual.lowpass(y, fs), signal.sosfiltfilt(fresh, y, axis=0))
        bandpass = signal.butter(2, residual.BAND_HZ, btype="bandpass", fs=fs, output="sos")
        np.testing.assert_array_equal(
            residual.band(y, fs), signal.sosfiltfilt(bandpass, y - y.mean(axis=0), axis=0)
        )
        mode = signal.butter(2, (0.5, 3.0), btype="bandpass", fs=fs, output="sos")
        np.testing.assert_array_equal(
            analysis.bandpass(y[:, 0], fs, (0.5, 3.0)),
            signal.sosfiltfilt(mode, y[:, 0] - y[:, 0].mean()),
        )
        sensor = signal.butter(2, 0.2 * fs, fs=fs, output="sos")
        np.testing.assert_array_equal(
            residual.sensor_filter(y, fs, 0.2 * fs, 2),
            signal.sosfilt(sensor, y - y[0], axis=0) + y[0],
        )
    got = analysis.butter_sos(4, residual.BAND_HZ[1], FS)
    got[:] = 0.0
    np.testing.assert_array_equal(
        analysis.butter_sos(4, residual.BAND_HZ[1], FS),
        signal.butter(4, residual.BAND_HZ[1], fs=FS, output="sos"),
    )
