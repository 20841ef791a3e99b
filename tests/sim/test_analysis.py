"""Signal analysis on signals with known answers."""

import math

import numpy as np
import pytest

from sim import analysis


def damped(t, f, delta, a=1.0):
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    w = 2 * math.pi * f
    return a * np.exp(-zeta * w * t) * np.sin(w * math.sqrt(1 - zeta**2) * t)


@pytest.mark.parametrize(("f", "delta"), [(1.1, 0.36), (0.58, 0.24), (5.0, 0.5)])
def test_frequency_and_log_decrement_recovered(f, delta):
    fs = 200.0
    t = np.arange(0, 12, 1 / fs)
    x = damped(t, f, delta) + 0.3  # offset must not matter
    found = analysis.dominant_frequency(x, fs, (0.2, 10))
    assert found == pytest.approx(f, rel=0.03)
    assert analysis.log_decrement(x, fs, found).log_decrement == pytest.approx(delta, rel=0.1)
    fit = analysis.damped_sine_fit(t, x, found)
    assert fit["log_decrement"] == pytest.approx(delta, rel=0.1)
    assert fit["frequency_hz"] == pytest.approx(f, rel=0.02)


def test_dominant_frequency_respects_band():
    fs = 200.0
    t = np.arange(0, 10, 1 / fs)
    x = 3 * np.sin(2 * np.pi * 1.0 * t) + np.sin(2 * np.pi * 5.5 * t)
    assert analysis.dominant_frequency(x, fs, (3, 10)) == pytest.approx(5.5, rel=0.02)


@pytest.mark.parametrize("band", [(0.2, 3.0), (3.0, 12.0)])
def test_dominant_frequency_stays_in_its_band_when_the_peak_lies_outside(band):
    """The in-band maximum is then at the band's edge, not a local peak; the parabolic
    refinement must not carry it out of the band (a diagnosis crashed on 60+ Hz)."""
    fs = 200.0
    t = np.arange(0, 6, 1 / fs)
    rng = np.random.default_rng(0)
    for f in (0.1, 20.0, 45.0):
        x = np.sin(2 * np.pi * f * t) + 1e-6 * rng.standard_normal(len(t))
        found = analysis.dominant_frequency(x, fs, band)
        df = fs / (1 << int(math.ceil(math.log2(len(t) * 8))))
        assert band[0] - df <= found <= band[1] + df


def test_accelerometer_specific_force_in_sensor_axes():
    t = np.linspace(0, 1, 101)
    g = np.array([0.0, 0.0, -9.81])
    # sensor at rest, rolled 90 deg about X: gravity reaction appears on sensor -y
    q = np.tile([math.sin(math.pi / 4), 0, 0, math.cos(math.pi / 4)], (101, 1))
    f = analysis.accelerometer(t, np.zeros((101, 3)), q, g)
    assert f[50] == pytest.approx([0.0, 9.81, 0.0], abs=1e-9) or f[50] == pytest.approx(
        [0.0, -9.81, 0.0], abs=1e-9
    )
    # level sensor accelerating forward at 2 m/s^2 reads +2 on x and +g on z
    v = np.column_stack([2 * t, 0 * t, 0 * t])
    f = analysis.accelerometer(t, v, np.tile([0, 0, 0, 1.0], (101, 1)), g)
    assert f[50] == pytest.approx([2.0, 0.0, 9.81])
