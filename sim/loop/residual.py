"""Residual metrics between a measured and a simulated accelerometer record.

Per channel: NRMSE in the band 0.2-20 Hz, the static offset, the modal frequency and log
decrement of the measurement and of the model and how both change with amplitude (Hilbert
envelope of the band-passed mode: decrement and frequency over the large- and the small-amplitude
half of the decay), spectral peaks in the residual that the model lacks, and whiteness
(Ljung-Box, 20 lags). `effective_samples` gives the sample size that autocorrelated residuals are
worth (Geyer's initial positive sequence), used by the information criterion.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import signal, stats

from sim import analysis

BAND_HZ = (0.2, 20.0)
CHANNELS = ("x", "y", "z")
MODE_BANDS = {"x": (0.4, 3.0), "y": (0.2, 3.0), "z": (3.0, 12.0)}
LJUNG_BOX_LAGS = 20


def lowpass(y: np.ndarray, fs: float, cutoff_hz: float = BAND_HZ[1]) -> np.ndarray:
    sos = analysis.butter_sos(4, cutoff_hz, fs)
    return signal.sosfiltfilt(sos, y, axis=0)


def sensor_filter(y: np.ndarray, fs: float, cutoff_hz: float, order: int) -> np.ndarray:
    """A sensor's causal Butterworth anti-alias filter, started at rest on the first sample (as
    a device switched on before the test is): the generator's and the diagnosis's model of it."""
    sos = analysis.butter_sos(order, cutoff_hz, fs)
    return signal.sosfilt(sos, y - y[0], axis=0) + y[0]


def band(y: np.ndarray, fs: float) -> np.ndarray:
    sos = analysis.butter_sos(2, BAND_HZ, fs, "bandpass")
    return signal.sosfiltfilt(sos, y - np.mean(y, axis=0), axis=0)


def effective_samples(r: np.ndarray, max_lag: int | None = None) -> float:
    """n / (1 + 2 sum rho_k), summing pairs of lags while their sum stays positive (Geyer 1992)."""
    r = np.asarray(r, float) - np.mean(r)
    n = len(r)
    if n < 4 or not np.any(r):
        return float(n)
    max_lag = max_lag or n // 2
    f = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf = acf / acf[0]
    total = 0.0
    k = 1
    while k + 1 < max_lag:
        pair = acf[k] + acf[k + 1]
        if pair <= 0:
            break
        total += pair
        k += 2
    return float(n / max(1.0, 1.0 + 2.0 * total))


def ljung_box(r: np.ndarray, lags: int = LJUNG_BOX_LAGS) -> dict[str, float]:
    """Q = n(n+2) sum rho_k^2/(n-k) (Ljung & Box, 1978); p from chi^2(lags)."""
    r = np.asarray(r, float) - np.mean(r)
    n = len(r)
    denom = float(np.dot(r, r))
    if denom == 0 or n <= lags + 1:
        return {"ljung_box_q": 0.0, "ljung_box_p": 1.0}
    rho = np.array([np.dot(r[:-k], r[k:]) / denom for k in range(1, lags + 1)])
    q = float(n * (n + 2) * np.sum(rho**2 / (n - np.arange(1, lags + 1))))
    return {"ljung_box_q": q, "ljung_box_p": float(stats.chi2.sf(q, lags))}


def envelope_trend(y: np.ndarray, fs: float, frequency_hz: float) -> dict[str, float]:
    """Log decrement and frequency over the large- and small-amplitude halves of a decay
    (Hilbert envelope and phase of the signal band-passed around `frequency_hz`)."""
    nan = {
        "log_decrement_large_amplitude": math.nan,
        "log_decrement_small_amplitude": math.nan,
        "frequency_large_amplitude_hz": math.nan,
        "frequency_small_amplitude_hz": math.nan,
    }
    if not math.isfinite(frequency_hz) or frequency_hz <= 0 or 1.6 * frequency_hz >= fs / 2:
        return nan
    yb = analysis.bandpass(y, fs, (0.6 * frequency_hz, 1.6 * frequency_hz))
    analytic = signal.hilbert(yb)
    env = np.abs(analytic)
    phase = np.unwrap(np.angle(analytic))
    start = int(np.argmax(env))
    edge = int(fs / frequency_hz)  # drop a period at the end (filter and Hilbert edge effects)
    env, phase = env[start : len(env) - edge], phase[start : len(phase) - edge]
    if len(env) < 4 * edge:
        return nan
    floor = 0.1 * env[0]
    usable = np.where(env > floor)[0]
    if len(usable) < 2 * edge:
        return nan
    end = int(usable[-1])
    mid = int(np.searchsorted(-env[: end + 1], -math.sqrt(env[0] * env[end])))
    mid = min(max(mid, edge), end - edge)
    t = np.arange(len(env)) / fs
    out = {}
    for label, sl in (("large", slice(0, mid)), ("small", slice(mid, end))):
        tt, ee, ph = t[sl], env[sl], phase[sl]
        if len(tt) < 3:
            out[f"log_decrement_{label}_amplitude"] = math.nan
            out[f"frequency_{label}_amplitude_hz"] = math.nan
            continue
        slope = np.polyfit(tt, np.log(ee), 1)[0]
        freq = np.polyfit(tt, ph, 1)[0] / (2 * math.pi)
        out[f"log_decrement_{label}_amplitude"] = float(-slope / freq) if freq > 0 else math.nan
        out[f"frequency_{label}_amplitude_hz"] = float(freq)
    return out


def modal(y: np.ndarray, fs: float, axis: str) -> dict[str, float]:
    lo, hi = MODE_BANDS[axis]
    f = analysis.dominant_frequency(y, fs, (lo, hi))
    try:
        decrement = analysis.log_decrement(y, fs, f).log_decrement if math.isfinite(f) else math.nan
    except ValueError:  # peaks of a noise-only channel can be negative: no decrement
        decrement = math.nan
    out = {"frequency_hz": f, "log_decrement": decrement}
    out.update(envelope_trend(y, fs, f))
    return out


def missing_peaks(residual: np.ndarray, model: np.ndarray, fs: float) -> list[dict[str, float]]:
    """Peaks of the residual's spectrum (0.5-20 Hz) that stand a decade above the valleys
    around them, 4x above the model's own spectrum there and 10x above the residual's median
    level (its noise floor): content the model lacks.

    Prominence is judged on the log spectrum: a narrow mode the model lacks is often far weaker
    than the residual of the dominant pitch mode (a 25 kg arm mode: 0.2 of its power, session 6),
    and a prominence relative to the largest peak hid it. Each peak's frequency is then refined
    on a zero-padded periodogram of the whole record (Welch's 0.25 Hz bins would start a lightly
    damped mode's fit a few percent off, and its phase drifts a cycle over the record)."""
    nper = min(len(residual), int(4 * fs))
    f, p_res = signal.welch(residual, fs, nperseg=nper)
    _, p_mod = signal.welch(model - np.mean(model), fs, nperseg=nper)
    inside = (f >= 0.5) & (f <= BAND_HZ[1])
    floor = float(np.median(p_res[inside]))
    log_p = np.log10(np.maximum(p_res, 1e-300))
    log_p = np.where(inside, log_p, np.min(log_p[inside]))
    peaks, _ = signal.find_peaks(log_p, prominence=1.0)
    n_fft = 16 * len(residual)
    f_fine = np.fft.rfftfreq(n_fft, 1.0 / fs)
    p_fine = np.abs(np.fft.rfft((residual - np.mean(residual)) * np.hanning(len(residual)), n_fft))
    step = f[1] - f[0]
    out = []
    for k in peaks:
        ratio = p_res[k] / max(p_mod[k], 1e-30)
        if ratio > 4.0 and p_res[k] > 10.0 * floor:
            near = (f_fine >= f[k] - step) & (f_fine <= f[k] + step)
            refined = float(f_fine[near][np.argmax(p_fine[near])])
            out.append({"frequency_hz": refined, "residual_to_model_power_ratio": float(ratio)})
    return sorted(out, key=lambda d: -d["residual_to_model_power_ratio"])[:3]


def channel_metrics(meas: np.ndarray, model: np.ndarray, fs: float, axis: str) -> dict[str, Any]:
    mb, pb = band(meas, fs), band(model, fs)
    rms = float(np.sqrt(np.mean(mb**2)))
    resid = meas - model
    rb = band(resid, fs)
    out: dict[str, Any] = {
        "nrmse_band": float(np.sqrt(np.mean((mb - pb) ** 2)) / rms) if rms > 0 else math.nan,
        "rms_measured_band_m_per_s2": rms,
        "static_offset_m_per_s2": float(np.mean(resid)),
        "measured": modal(meas, fs, axis),
        "model": modal(model, fs, axis),
        "missing_peaks": missing_peaks(rb, pb, fs),
        **ljung_box(rb[:: max(1, int(fs / 50))]),
        "effective_samples": effective_samples(rb),
    }
    return out


def response_metrics(meas: np.ndarray, model: np.ndarray, fs: float) -> dict[str, Any]:
    """All metrics, per channel, for (N, 3) measured and simulated specific force."""
    return {
        f"accel_{axis}": channel_metrics(meas[:, i], model[:, i], fs, axis)
        for i, axis in enumerate(CHANNELS)
    }


def cg_metrics(
    heights_m: np.ndarray, measured_z_m: np.ndarray, model_z_m: np.ndarray
) -> list[dict[str, float]]:
    """CG error per height, in mm and in percent of the measured height of the CG."""
    return [
        {
            "platform_height_m": float(h),
            "measured_z_m": float(zm),
            "model_z_m": float(zp),
            "error_z_mm": float((zp - zm) * 1e3),
            "error_z_percent": float((zp - zm) / zm * 100.0),
        }
        for h, zm, zp in zip(heights_m, measured_z_m, model_z_m, strict=True)
    ]
