"""Signal analysis of simulated (and measured) responses: accelerometer, frequencies, damping.

- `accelerometer`: what a tri-axial MEMS accelerometer on the platform reads: specific force
  f = R^T (a - g) in its own axes, gravity included (+9.81 m/s^2 on z at rest).
- `dominant_frequency`: spectral peak in a band (zero-padded FFT, Hann window, parabolic
  interpolation of the peak bin).
- `log_decrement`: thesis section 4.1, delta = (1/n) ln(x_1 / x_(n+1)), amplitudes n periods
  apart, on the band-passed signal; `damped_sine_fit`: the same from a least-squares fit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal


def quat_to_matrices(q: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions (x, y, z, w) -> (N, 3, 3) rotation matrices."""
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def accelerometer(
    t: np.ndarray, velocity_world: np.ndarray, quat: np.ndarray, gravity: np.ndarray
) -> np.ndarray:
    """Specific force (N, 3) in the sensor's axes from the sensor point's world velocity."""
    accel = np.gradient(velocity_world, t, axis=0)
    R = quat_to_matrices(quat)
    return np.einsum("nji,nj->ni", R, accel - gravity[None, :])


def dominant_frequency(x: np.ndarray, fs: float, band: tuple[float, float]) -> float:
    """Frequency (Hz) of the largest spectral peak of x inside band."""
    x = np.asarray(x, float) - np.mean(x)
    n = 1 << int(math.ceil(math.log2(max(len(x), 2) * 8)))
    spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x)), n))
    freqs = np.fft.rfftfreq(n, 1.0 / fs)
    inside = np.where((freqs >= band[0]) & (freqs <= band[1]))[0]
    if len(inside) == 0:
        return float("nan")
    k = inside[np.argmax(spectrum[inside])]
    if 0 < k < len(spectrum) - 1:
        a, b, c = np.log(spectrum[k - 1 : k + 2] + 1e-300)
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        # the vertex of the parabola through a local maximum lies within half a bin; at a band
        # edge the middle point need not be the largest, and the vertex can land far outside
        # the band (a diagnosis read 60+ Hz in a 0.2-3 Hz band and crashed, session 5)
        shift = min(max(shift, -0.5), 0.5)
        return float(freqs[k] + shift * (freqs[1] - freqs[0]))
    return float(freqs[k])


@functools.lru_cache(maxsize=64)
def _butter_design(
    order: int, cutoff_hz: float | tuple[float, float], fs: float, btype: str
) -> np.ndarray:
    return np.asarray(signal.butter(order, cutoff_hz, btype=btype, fs=fs, output="sos"))


def butter_sos(
    order: int, cutoff_hz: float | tuple[float, float], fs: float, btype: str = "lowpass"
) -> np.ndarray:
    """A Butterworth filter's second-order sections, designed once per (order, cutoff, rate,
    type): the loop's diagnosis filters ~40 000 model records on a handful of rates, and
    designing the filter each time was 7 % of its CPU (session 16, cProfile of the two-effect
    diagnosis). A
    copy per call (scipy's sosfilt wants a writable array), so no caller can alter the cache."""
    return np.array(_butter_design(order, cutoff_hz, fs, btype))


def bandpass(x: np.ndarray, fs: float, band: tuple[float, float], order: int = 2) -> np.ndarray:
    sos = butter_sos(order, band, fs, "bandpass")
    return signal.sosfiltfilt(sos, np.asarray(x, float) - np.mean(x))


@dataclass
class Decrement:
    log_decrement: float
    cycles: int
    amplitudes: list[float]


def log_decrement(x: np.ndarray, fs: float, frequency_hz: float, cycles: int = 3) -> Decrement:
    """Thesis eq. (section 4.1): delta = (1/n) ln(x_1/x_(n+1)) from successive positive peaks of
    the signal band-passed around `frequency_hz`, starting at the largest peak."""
    y = bandpass(x, fs, (0.4 * frequency_hz, 2.5 * frequency_hz))
    distance = max(1, int(0.7 * fs / frequency_hz))
    peaks, _ = signal.find_peaks(y, distance=distance)
    if len(peaks) < 2:
        return Decrement(float("nan"), 0, [])
    start = int(np.argmax(y[peaks]))
    usable = peaks[start:]
    n = min(cycles, len(usable) - 1)
    if n < 1:
        return Decrement(float("nan"), 0, [])
    amps = [float(y[i]) for i in usable[: n + 1]]
    return Decrement(math.log(amps[0] / amps[n]) / n, n, amps)


def damped_sine_fit(t: np.ndarray, x: np.ndarray, frequency_hz: float) -> dict[str, float]:
    """Fit A exp(-zeta w t) sin(w_d t + phi) to x (band-passed); return frequency, zeta, delta."""
    fs = 1.0 / float(np.median(np.diff(t)))
    y = bandpass(x, fs, (0.4 * frequency_hz, 2.5 * frequency_hz))
    t0 = t - t[0]
    a0 = float(np.max(np.abs(y)))

    def model(tt: np.ndarray, a: float, zeta: float, f: float, phi: float) -> np.ndarray:
        w = 2 * math.pi * f
        return a * np.exp(-zeta * w * tt) * np.sin(w * math.sqrt(max(1 - zeta**2, 1e-9)) * tt + phi)

    best = None
    for phi0 in (0.0, math.pi / 2, math.pi, 3 * math.pi / 2):
        try:
            popt, _ = optimize.curve_fit(
                model,
                t0,
                y,
                p0=(a0, 0.05, frequency_hz, phi0),
                bounds=(
                    [0, 0, 0.5 * frequency_hz, -10],
                    [10 * a0 + 1e-9, 0.9, 2 * frequency_hz, 10],
                ),
                maxfev=4000,
            )
        except RuntimeError:
            continue
        err = float(np.sum((model(t0, *popt) - y) ** 2))
        if best is None or err < best[0]:
            best = (err, popt)
    if best is None:
        return {
            "frequency_hz": float("nan"),
            "damping_ratio": float("nan"),
            "log_decrement": float("nan"),
        }
    _, (a, zeta, f, _phi) = best
    return {
        "frequency_hz": float(f),
        "damping_ratio": float(zeta),
        "log_decrement": float(2 * math.pi * zeta / math.sqrt(1 - zeta**2)),
    }
