"""Bounded least squares on expensive simulations, and the statistics the acceptance rules use.

Parameters are fitted in unit coordinates u in [0, 1] (value = low + u (high - low)) with
scipy.optimize.least_squares (trf, bounds) and a forward-difference Jacobian whose evaluations
are memoised, so a repeated point costs no simulation. Intervals come from the Jacobian at the
solution, inflated by n / n_eff for autocorrelated residuals; for a residual of several channels
(an accelerometer's three axes) a heteroscedasticity-consistent sandwich with each channel's own
n_eff, since one pooled variance misstates the parameters one channel carries.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize

from sim.loop.residual import effective_samples

Z95 = 1.959963984540054


@dataclass
class FitResult:
    values: np.ndarray
    intervals: np.ndarray  # (p, 2), 95 %
    residual: np.ndarray
    evaluations: int
    success: bool
    message: str


def bounded_fit(
    fun: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    n_eff_ratio: Callable[[np.ndarray], float],
    step: float | np.ndarray = 0.02,
    max_nfev: int = 6,
    channels: int = 1,
) -> FitResult:
    """Minimise |fun(x)|^2 for low <= x <= high. `n_eff_ratio(residual)` gives n_eff / n;
    `step` is the finite-difference step in unit coordinates, one for all or one per parameter.
    `channels` > 1: the residual interleaves that many channels (row-major (N, channels)
    flattened), and the intervals come from channel_covariance."""
    span = high - low
    steps = np.broadcast_to(np.asarray(step, float), np.shape(low))
    memo: dict[tuple[float, ...], np.ndarray] = {}

    def f_unit(u: np.ndarray) -> np.ndarray:
        key = tuple(np.round(u, 9))
        if key not in memo:
            memo[key] = fun(low + np.clip(u, 0.0, 1.0) * span)
        return memo[key]

    def jac_unit(u: np.ndarray) -> np.ndarray:
        r0 = f_unit(u)
        cols = []
        for i in range(len(u)):
            h = steps[i] if u[i] + steps[i] <= 1.0 else -steps[i]
            du = np.array(u, float)
            du[i] += h
            cols.append((f_unit(du) - r0) / h)
        return np.column_stack(cols)

    u0 = np.clip((np.asarray(x0, float) - low) / span, 0.0, 1.0)
    res = optimize.least_squares(
        f_unit, u0, jac=jac_unit, bounds=(0.0, 1.0), method="trf", max_nfev=max_nfev, x_scale=1.0
    )
    u = res.x
    r = f_unit(u)
    jac = jac_unit(u)
    n, p = len(r), len(u)
    ssr = float(np.dot(r, r))
    ratio = max(n_eff_ratio(r), 1.0 / n)
    try:
        if channels > 1 and n % channels == 0:
            cov_u = channel_covariance(jac, r, channels, p)
        else:
            cov_u = np.linalg.inv(jac.T @ jac) * ssr / max(n - p, 1) / ratio
        sd = np.sqrt(np.clip(np.diag(cov_u), 0.0, None)) * span
    except np.linalg.LinAlgError:
        sd = np.full(p, math.inf)
    values = low + u * span
    intervals = np.column_stack([values - Z95 * sd, values + Z95 * sd])
    return FitResult(values, intervals, r, len(memo), bool(res.success), str(res.message))


def channel_covariance(jac: np.ndarray, r: np.ndarray, channels: int, p: int) -> np.ndarray:
    """(J'J)^-1 [sum_c (sum_i g_i g_i') / (n_eff,c / m)] (J'J)^-1 with g_i = J_i r_i over channel
    c's rows i (a heteroscedasticity-consistent sandwich, HC1's n / (n - p) included), each
    channel inflated by its own effective sample ratio. With one variance pooled over an
    accelerometer's three axes, the lateral channel (noise alone, weighted to ~1) was averaged
    with the weighted fore-aft and vertical ones: a sensor's roll and yaw, which the lateral
    channel alone carries, had 95 % intervals holding the truth in 45 and 50 of 60 noise draws
    and its pitch in 60 of 60. A plain variance per channel gave 56, 58 and 53: the timing
    jitter's noise is proportional to the signal's slope, largest where the pitch's regressors
    are, which the per-sample scores take; with them 55, 58 and 56 (session 13,
    benchmarks/misalignment_noise.py)."""
    n = len(r)
    m = n // channels
    res = r.reshape(m, channels)
    bread = np.linalg.inv(jac.T @ jac)
    meat = np.zeros((p, p))
    for c in range(channels):
        scores = jac[c::channels] * res[:, c : c + 1]
        ratio_c = max(effective_samples(res[:, c]) / m, 1.0 / m)
        meat += (scores.T @ scores) / ratio_c
    return bread @ meat @ bread * n / max(n - p, 1)


def information_criterion(ssr: float, n: int, n_eff: float, k: int) -> float:
    """BIC on the effective sample size: n_eff ln(SSR/n) + k ln(n_eff)."""
    return float(n_eff * math.log(max(ssr, 1e-300) / n) + k * math.log(max(n_eff, 2.0)))


def block_bootstrap(
    before_sq: np.ndarray,
    after_sq: np.ndarray,
    reference_sq: np.ndarray,
    block: int,
    seed: int = 0,
    draws: int = 2000,
) -> dict[str, Any]:
    """Held-out comparison with 95 % intervals from a paired block bootstrap (blocks of `block`
    samples keep the residuals' autocorrelation): NRMSE before and after (sqrt of squared
    residual over squared signal) and the relative improvement 1 - SSE_after / SSE_before."""
    nb = max(1, len(before_sq) // block)
    starts = np.arange(0, nb * block, block)
    b, a, s = (
        np.add.reduceat(x[: nb * block], starts) for x in (before_sq, after_sq, reference_sq)
    )
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, nb, (draws, nb))
    bs, as_, ss = b[idx].sum(axis=1), a[idx].sum(axis=1), np.maximum(s[idx].sum(axis=1), 1e-300)
    boot_imp = 1.0 - as_ / np.maximum(bs, 1e-300)

    def ci(x: np.ndarray) -> list[float]:
        return [float(np.quantile(x, 0.025)), float(np.quantile(x, 0.975))]

    return {
        "nrmse_before": float(math.sqrt(b.sum() / max(s.sum(), 1e-300))),
        "nrmse_before_ci95": ci(np.sqrt(bs / ss)),
        "nrmse_after": float(math.sqrt(a.sum() / max(s.sum(), 1e-300))),
        "nrmse_after_ci95": ci(np.sqrt(as_ / ss)),
        "improvement": float(1.0 - a.sum() / max(b.sum(), 1e-300)),
        "improvement_ci95": ci(boot_imp),
        "blocks": int(nb),
    }
