"""Diagnosis of an accelerometer record: recalibrate, screen candidate effects, fit, accept.

1. Simulate the same test with the full model (settled once, sim.loop.simulate), through the
   sensor's declared anti-alias filter, with its time-step error corrected by a half-step
   simulation (correct_time_step, refreshed as the fit moves); align in time (trigger offset
   searched on the fitted segment); per-channel sensor bias is a nuisance fitted with every
   model (closed form).
2. Recalibrate first: the model's own uncertain parameters (stiffness ratio, tyre stiffness and
   damping) within their bounds; a parameter error is not a missing effect.
3. Screen: every candidate is simulated once at its probe size; the residual it predicts
   (probe minus baseline) is scaled to best explain the residual (a first-order reduced model of
   the full model); the score is the fraction of the residual SSE it explains. In the first
   round the screen runs on the recalibrated and on the nominal model, and the higher score
   counts (recalibration may have absorbed the effect).
4. Fit the best SHORTLIST (three) with the full model (bounded least squares); a fitted
   candidate's score becomes the fraction of the fitted blocks' SSE its full fit explains.
   The best of them is accepted only if
   (a) the information criterion (BIC on the effective sample size) improves by more than
   ACCEPT_DELTA_IC, (b) the held-out error falls with a 95 % interval above zero, and (c) a size
   parameter's 95 % interval excludes its null value and every estimate is plausible.
   If none passes, the best one that failed the held-out check alone is refitted together
   with the recalibration and judged again (refit_with_recalibration).
5. Repeat from 3 with the accepted effects in the model, at most MAX_EFFECTS times.
6. Final fit: recalibration and the selected effects together (twice, the step correction
   moved between; from here on the correction extrapolates from the half and the quarter step,
   FINAL_STEP_DIVISOR); then each selected effect is refitted with the recalibration under its law's
   stated alternative forms, its interval widened to cover them, and a form the data prefer
   decisively adopted (form_uncertainty).

Data are split in alternating 0.5 s blocks: even blocks are fitted, odd blocks are held out.
The report lists the candidates selected first, then those that passed every check, then the
other fitted ones, then the screened-only ones, by score within each.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.limits import InputError
from sim.loop import fitting
from sim.loop.dataset import Dataset
from sim.loop.effects import LIBRARY, CandidateEffect, EffectContext, Parameter, resolve
from sim.loop.residual import band, effective_samples, lowpass, response_metrics
from sim.loop.residual import sensor_filter as residual_sensor_filter
from sim.loop.simulate import ResponseSimulator, SimulatedResponse, SimulatorCache
from sim.params import LiftParams
from sim.provenance import provenance

BLOCK_S = 0.5
BOOT_BLOCK_S = 0.25
ACCEPT_DELTA_IC = -6.0  # "strong" evidence on the BIC scale (Kass & Raftery, 1995)
UNEXPLAINED_NRMSE = (
    0.20  # above the model's own 1 ms vs 0.5 ms waveform difference (0.16, docs/loop.md)
)
MAX_EFFECTS = 2
# a further effect is looked for while the remaining error exceeds this; 0: always, up to
# MAX_EFFECTS, the acceptance rules alone deciding (session 7: stopping at 0.20 left the second
# of two effects unlooked-for at remainders of 0.16-0.185, docs/loop.md)
STOP_NRMSE = 0.0
SHORTLIST = 3
MIN_SCORE = 0.03
MIN_HELDOUT_IMPROVEMENT = 0.10  # lower 95 % bound of the held-out SSE reduction to accept
# an effect's held-out signature (its fit minus the model without it) must be this many times the
# model's own time-step error (the model at half the step minus the model): on clean records the
# spurious fits sit at 0.5-0.9, realistic effects at 4-17 (docs/loop.md)
NUMERICAL_MARGIN = 2.0
ALIGN_RANGE_S = (-0.02, 0.06)
RECALIBRATION = (  # name, parameter path, bounds of the factor on the nominal value
    ("stiffness_ratio_factor", "stiffness_ratio", 0.7, 1.4),
    ("wheel_stiffness_factor", "contacts.1.k_N_per_m_pow_e", 0.7, 1.4),
    # the tyre's damping is as uncertain as its stiffness (Table 5 gives one value for both
    # tyres and no source); left out, its error went into the stiffness factor (clean seeds 1-10,
    # session 6: tyre-stiffness error -1.3..+3.5 %, high wherever the damping was low)
    ("wheel_damping_factor", "contacts.1.cmax_N_s_per_m", 0.7, 1.4),
)
# the time-step correction extrapolates the fine-minus-coarse difference to the converged
# response, with the first-order convergence measured on the curb record (session 8): 1 ms and
# 0.5 ms against a 0.25 ms record gave stiffness-ratio errors of +1.46 % and +0.43 %, the 3 : 1
# of first order; 2 x (fine - coarse) then aims at the step-free response
STEP_EXTRAPOLATION = 2.0
# the final fit's correction extrapolates from the two finest of 1, 1/2 and 1/4 of the step: the
# error first order down to 1/16 ms (session 13, curb: rms in z against the step-free response
# 0.088 / 0.043 / 0.022 m/s^2 at 1 / 0.5 / 0.25 ms), 2 x 0.5 ms - 1 ms leaves 0.0075 of it,
# 2 x 0.25 ms - 0.5 ms 0.0028 (trapped air and structural mode alike), for one 0.25 ms
# simulation (5 s) per move of the correction. The screening keeps the half step alone.
FINAL_STEP_DIVISOR = 4
# settled simulators kept per fine step (28 MB each): the corrections of one diagnosis ask for
# 3-10 parameter sets per step, most of them twice or more in a row (clearance seed 7: 13 fine
# settles and 10 tilt-stiffness probes for 8 distinct sets; benchmarks/diagnosis_cost.py)
FINE_CACHED = 3
NOMINAL = (1.0,) * len(RECALIBRATION)  # the recalibration factors of the nominal model
JOINT_STEP = 0.005  # the final fit's finite-difference step, unit coordinates (section 6, step 6)
EFFECT_STEP = 0.02  # an effect's own fit's step, unit coordinates
STEP_PASSES = 2  # final fits, each after moving the step correction to the last fit's point
AXES = 3  # the accelerometer's sensor axes, one channel each (x, y, z)
NUISANCE = AXES  # one sensor bias per channel
STIFFNESS_GRID = (0.85, 0.92, 1.0, 1.08, 1.16)  # coarse start of the stiffness recalibration

Effects = tuple[tuple[str, tuple[float, ...]], ...]


@dataclass
class Prediction:
    accel: np.ndarray  # on the measured grid, low-passed
    success: bool
    message: str


@dataclass
class Candidate:
    effect: str
    score: float
    parameters: dict[str, float] = field(default_factory=dict)
    intervals: dict[str, list[float]] = field(default_factory=dict)
    delta_ic: float = math.nan
    heldout: dict[str, Any] = field(default_factory=dict)
    checks: dict[str, bool] = field(default_factory=dict)
    fitted: bool = False
    refitted_with_recalibration: bool = False  # refit_with_recalibration judged it again
    factors: tuple[float, ...] = ()  # the recalibration factors its fit sits on
    shift_s: float = 0.0  # the trigger offset its fit is aligned at
    signature_to_numerical: float = math.nan  # held-out signature over the time-step error
    # the statistical intervals before the form uncertainty widened them, and the estimates
    # under each of the law's stated alternative forms (form_uncertainty)
    intervals_statistical: dict[str, list[float]] = field(default_factory=dict)
    form_estimates: dict[str, dict[str, float]] = field(default_factory=dict)
    form_intervals: dict[str, dict[str, list[float]]] = field(default_factory=dict)
    form_ssr_fit: dict[str, float] = field(default_factory=dict)  # each form's fitted-block SSE
    adopted_form: str = ""  # a form the data preferred decisively over the stated law
    base_effects: Effects = ()  # the already-selected effects its fit sits on

    def as_dict(self) -> dict[str, Any]:
        return {
            "effect": self.effect,
            "score": self.score,
            "parameters": self.parameters,
            "intervals": self.intervals,
            "fitted": self.fitted,
            "delta_information_criterion": self.delta_ic,
            "checks": self.checks,
            "heldout": self.heldout,
            "recalibration_factors": list(self.factors),
            "signature_to_numerical_error": self.signature_to_numerical,
            "refitted_with_recalibration": self.refitted_with_recalibration,
        }


def recalibrated(base: LiftParams, recal: tuple[float, ...]) -> LiftParams:
    """`base` with each RECALIBRATION parameter multiplied by its factor in `recal`."""
    data = base.to_dict()
    overrides: dict[str, Any] = {}
    for (_name, path, _lo, _hi), factor in zip(RECALIBRATION, recal, strict=True):
        node: Any = data
        for key in path.split("."):
            node = node[key]
        overrides[path] = float(node) * factor
    return base.with_overrides(overrides)


class ResponseProblem:
    """The measured record and everything needed to predict it with the full model."""

    def __init__(self, dataset: Dataset, time_step_s: float = 1e-3):
        if dataset.kind != "accelerometer":
            raise InputError("kind", dataset.kind, "accelerometer for a response diagnosis")
        cond = dataset.conditions
        if cond["test"] not in ("curb", "pothole"):
            raise InputError("conditions.test", cond["test"], "curb or pothole (simulated tests)")
        height = float(cond.get("platform_height_m", 5.8))
        if abs(height - 5.8) > 0.01:
            raise InputError("conditions.platform_height_m", height, "5.8 (the thesis's tests)")
        self.dataset = dataset
        cols = dataset.columns
        t = cols["t_s"] - cols["t_s"][0]
        sensor = dataset.meta["sensor"]
        self.fs = float(sensor["sample_rate_hz"])
        self.sensor_filter: tuple[float, int] | None = (
            (float(sensor["anti_alias_hz"]), int(sensor.get("anti_alias_order", 4)))
            if sensor.get("anti_alias_hz") is not None
            else None
        )
        raw = np.column_stack([cols[f"accel_{a}_m_per_s2"] for a in "xyz"])
        self.t = t
        self.meas = lowpass(raw, self.fs)
        self.base_params = LiftParams.default().with_overrides(
            {"loads_on": bool(cond.get("loads_on", True))}
        )
        self.cache = SimulatorCache(
            cond["test"], float(cond["speed_m_per_s"]), time_step_s, float(t[-1]) + 0.1
        )
        self.fit_mask = (np.floor(t / BLOCK_S).astype(int) % 2) == 0
        self.held_mask = ~self.fit_mask
        self.weights = self._weights(raw)
        self.shift_s = 0.0
        self._raw: dict[Any, tuple[np.ndarray, np.ndarray, bool, str]] = {}
        self._numerical: dict[tuple[int, tuple[float, ...], Effects], np.ndarray] = {}
        # the finest step of the correction, as a divisor of the fit's: 2 while screening,
        # FINAL_STEP_DIVISOR in the final fit (the two finest steps extrapolated)
        self.step_divisor = 2
        self._fine: dict[int, SimulatorCache] = {}
        self._correction: np.ndarray | None = None
        self.correction_at: dict[str, Any] | None = None
        self.simulations = 0

    def _weights(self, raw: np.ndarray) -> np.ndarray:
        """1/sqrt(noise^2 + (5 % of the channel's band RMS)^2): the noise is estimated from the
        content above 30 Hz (median absolute deviation), scaled to the 0-20 Hz band."""
        hf = raw - lowpass(raw, self.fs, 30.0)
        mad = np.median(np.abs(hf - np.median(hf, axis=0)), axis=0) * 1.4826
        nyq = self.fs / 2
        noise_band = mad * math.sqrt(nyq / max(nyq - 30.0, 1.0)) * math.sqrt(20.0 / nyq)
        rms = np.sqrt(np.mean(band(self.meas, self.fs) ** 2, axis=0))
        return 1.0 / np.sqrt(noise_band**2 + (0.05 * rms) ** 2 + 1e-12)

    # ------------------------------------------------------------------ predictions
    def params_for(self, recal: tuple[float, ...], effects: Effects) -> LiftParams:
        params = recalibrated(self.base_params, recal)
        for name, values in effects:
            effect, form = resolve(name)
            if effect.kind == "params":
                params = effect.params(params, self.values_of(effect, values), form)
        return params

    def values_of(self, effect: CandidateEffect, values: tuple[float, ...]) -> dict[str, float]:
        names = [p.name for p in effect.parameters_for("accelerometer")]
        return dict(zip(names, values, strict=True))

    def _dynamic(self, effects: Effects) -> Effects:
        return tuple((n, v) for n, v in effects if resolve(n)[0].kind != "sensor")

    def _run(self, sim: ResponseSimulator, effects: Effects) -> SimulatedResponse:
        context = EffectContext(tilt_stiffness=sim.tilt_stiffness)
        elements: list[Any] = []
        for name, values in effects:
            effect, form = resolve(name)
            if effect.kind == "elements":
                elements += effect.elements(self.values_of(effect, values), context, form)
        self.simulations += 1
        return sim.run(elements)

    def _simulate(self, recal: tuple[float, ...], effects: Effects) -> tuple[Any, ...]:
        dynamic = self._dynamic(effects)
        key = (tuple(round(x, 10) for x in recal), dynamic)
        if key not in self._raw:
            out = self._run(self.cache.get(self.params_for(recal, dynamic)), dynamic)
            self._raw[key] = (
                out.t_s,
                _anti_aliased(out, self.sensor_filter),
                out.success,
                out.message,
            )
        return self._raw[key]

    def predict(self, recal: tuple[float, ...], effects: Effects) -> Prediction:
        t_model, accel, ok, message = self._model(recal, effects)
        for name, values in effects:
            effect, _form = resolve(name)
            if effect.kind == "sensor":
                accel = effect.sensor(accel, self.values_of(effect, values))
        return Prediction(self._on_grid(t_model, accel, self.shift_s), ok, message)

    def _on_grid(self, t_model: np.ndarray, accel: np.ndarray, shift: float) -> np.ndarray:
        tq = np.clip(self.t + shift, t_model[0], t_model[-1])
        grid = np.column_stack([np.interp(tq, t_model, accel[:, i]) for i in range(AXES)])
        return lowpass(grid, self.fs)

    def align(self, recal: tuple[float, ...], effects: Effects) -> float:
        """Trigger offset minimising the fitted residual (1 ms grid, then 0.1 ms)."""
        t_model, accel, _ok, _msg = self._model(recal, effects)

        def cost(shift: float) -> float:
            r = self.residual(self._on_grid(t_model, accel, shift), self.fit_mask)
            return float(np.dot(r, r))

        grid = np.arange(ALIGN_RANGE_S[0], ALIGN_RANGE_S[1] + 1e-9, 1e-3)
        best = float(grid[int(np.argmin([cost(s) for s in grid]))])
        fine = np.arange(best - 1e-3, best + 1e-3 + 1e-9, 1e-4)
        self.shift_s = float(fine[int(np.argmin([cost(s) for s in fine]))])
        return self.shift_s

    def _step_delta(
        self, recal: tuple[float, ...], effects: Effects = (), divisor: int = 2
    ) -> np.ndarray:
        """The model's time-step error on its own time grid: the model at the step / `divisor`
        minus the same at the fit's step (both through the sensor's filter)."""
        dynamic = self._dynamic(effects)
        key = (divisor, tuple(round(x, 10) for x in recal), dynamic)
        if key not in self._numerical:
            out = self._run(self._fine_cache(divisor).get(self.params_for(recal, dynamic)), dynamic)
            t_model, coarse, ok, _msg = self._simulate(recal, dynamic)
            if not (ok and out.success):
                self._numerical[key] = np.zeros_like(coarse)
            else:
                filtered = _anti_aliased(out, self.sensor_filter)
                self._numerical[key] = (
                    np.column_stack(
                        [np.interp(t_model, out.t_s, filtered[:, i]) for i in range(AXES)]
                    )
                    - coarse
                )
        return self._numerical[key]

    def _fine_cache(self, divisor: int) -> SimulatorCache:
        """Settled simulators at the step / `divisor`: a correction is often refreshed at the
        same parameters with other effects (a gap refitted, its forms), which then costs the
        fine response alone, not a fine settle and tilt-stiffness probe as well."""
        if divisor not in self._fine:
            c = self.cache
            self._fine[divisor] = SimulatorCache(
                c.test, c.speed, c.dt / divisor, c.duration, c.settle_ke_tol_j, size=FINE_CACHED
            )
        return self._fine[divisor]

    def fine_time_steps_s(self, divisor: int) -> list[float]:
        """The steps a correction with finest step dt / `divisor` is extrapolated from."""
        dt = self.cache.dt
        return [dt / 2] if divisor == 2 else [dt / (divisor // 2), dt / divisor]

    def step_correction(self, recal: tuple[float, ...], effects: Effects = ()) -> np.ndarray:
        """Step-free response minus the model at the fit's step, extrapolated (first order,
        STEP_EXTRAPOLATION) from the two finest steps: g0 = g_f + (F - 1) (g_f - g_p) for the
        finest g_f and the next g_p, so the correction is F (g_f - g) - (F - 1) (g_p - g)."""
        finest = self._step_delta(recal, effects, self.step_divisor)
        if self.step_divisor == 2:
            return STEP_EXTRAPOLATION * finest
        previous = self._step_delta(recal, effects, self.step_divisor // 2)
        return STEP_EXTRAPOLATION * finest - (STEP_EXTRAPOLATION - 1.0) * previous

    def correct_time_step(self, recal: tuple[float, ...] | None, effects: Effects = ()) -> None:
        """Add the time-step error at (`recal`, `effects`) to every later prediction (None:
        stop). An additive multi-fidelity correction: the step error changes little over the
        parameters' range, so the fit at 1 ms then targets the step-free response, at the cost
        of the fine simulations at one point. Without it the fit at 1 ms bends the
        recalibration to mimic the step error (clean curb seed 1 against a 0.25 ms record:
        stiffness-ratio factor 1.0153 for a true 1.0007; corrected 0.9983). The effects' own
        step error (a gap's sharp corners) is included once they are known (the diagnosis
        refreshes the correction as it selects)."""
        self._correction = None if recal is None else self.step_correction(recal, effects)
        self.correction_at = (
            None
            if recal is None
            else {
                "recalibration_factors": list(recal),
                "effects": [list(e) for e in effects],
                "fine_time_steps_s": self.fine_time_steps_s(self.step_divisor),
            }
        )

    def recorrected(self, recal: tuple[float, ...], effects: Effects) -> np.ndarray:
        """Move the step correction to (`recal`, `effects`), re-align, and predict there."""
        self.correct_time_step(recal, effects)
        self.align(recal, effects)
        return self.predict(recal, effects).accel

    def _model(self, recal: tuple[float, ...], effects: Effects) -> tuple[Any, ...]:
        t_model, accel, ok, message = self._simulate(recal, effects)
        if self._correction is not None and ok and accel.shape == self._correction.shape:
            accel = accel + self._correction
        return t_model, accel, ok, message

    def numerical_error(self, recal: tuple[float, ...]) -> np.ndarray:
        """The model's own time-step error on the record's grid: the recalibrated model at half
        the step minus the model at the fit's step (same alignment), weighted as the residual.
        An effect whose signature is not larger than this cannot be told from it."""
        t_model, coarse, _ok, _msg = self._simulate(recal, ())
        delta = self._step_delta(recal)
        return (
            self._on_grid(t_model, coarse + delta, self.shift_s)
            - self._on_grid(t_model, coarse, self.shift_s)
        ) * self.weights

    def aligned_residual(self, recal: tuple[float, ...], effects: Effects) -> np.ndarray:
        """The fitted blocks' residual with the trigger offset profiled out (re-aligned for
        these parameters): every fit's objective. Held at the nominal model's offset, the tyre
        stiffness went to mimic the timing (1.017 for a true 0.984 on a clean record, and a
        mass offset was then "found")."""
        self.align(recal, effects)
        pred = self.predict(recal, effects)
        return self.residual(pred.accel, self.fit_mask) if pred.success else _failed(self)

    # ------------------------------------------------------------------ residuals
    def bias(self, pred: np.ndarray) -> np.ndarray:
        return np.mean((self.meas - pred)[self.fit_mask], axis=0)

    def residual_matrix(self, pred: np.ndarray) -> np.ndarray:
        """Weighted residual (N, AXES), the per-channel bias (fitted on the fit blocks) removed."""
        return (self.meas - pred - self.bias(pred)) * self.weights

    def residual(self, pred: np.ndarray, mask: np.ndarray) -> np.ndarray:
        return self.residual_matrix(pred)[mask].ravel()

    def n_eff_ratio(self, r_flat: np.ndarray) -> float:
        r = r_flat.reshape(-1, AXES)
        return float(np.mean([effective_samples(r[:, i]) / len(r) for i in range(AXES)]))

    def error(self, pred: np.ndarray, mask: np.ndarray) -> float:
        """Band NRMSE over the three channels: sqrt(sum residual^2 / sum measured^2), 0.2-20 Hz."""
        rb = band(self.meas - pred, self.fs)[mask]
        mb = band(self.meas, self.fs)[mask]
        return float(math.sqrt(np.sum(rb**2) / max(np.sum(mb**2), 1e-300)))

    def close(self) -> None:
        self.cache.close()
        for fine in self._fine.values():
            fine.close()


def _ic(problem: ResponseProblem, r: np.ndarray, k: int, n_eff_ratio: float) -> float:
    n = len(r)
    return fitting.information_criterion(float(np.dot(r, r)), n, n * n_eff_ratio, k)


def _heldout(problem: ResponseProblem, before: np.ndarray, after: np.ndarray) -> dict[str, Any]:
    m = problem.held_mask
    rb, ra = problem.residual_matrix(before)[m], problem.residual_matrix(after)[m]
    ref = (band(problem.meas, problem.fs) * problem.weights)[m]
    block = max(1, int(BOOT_BLOCK_S * problem.fs))
    return fitting.block_bootstrap(
        np.sum(rb**2, axis=1), np.sum(ra**2, axis=1), np.sum(ref**2, axis=1), block
    )


def recalibrate(
    problem: ResponseProblem,
    effects: Effects,
    max_nfev: int = 6,
    step: float = 0.01,
    start_at: tuple[float, ...] | None = None,
) -> dict[str, Any]:
    """Fit the RECALIBRATION factors, from `start_at` or else from the stiffness grid's best."""
    low = np.array([lo for _n, _p, lo, _hi in RECALIBRATION])
    high = np.array([hi for _n, _p, _lo, hi in RECALIBRATION])

    def fun(x: np.ndarray) -> np.ndarray:
        return problem.aligned_residual(tuple(float(v) for v in x), effects)

    if start_at is not None:
        start = np.array(start_at, float)
    else:
        start = np.ones(len(low))
        start[0] = _stiffness_start(problem, effects, low[0], high[0])
    fit = fitting.bounded_fit(
        fun, start, low, high, problem.n_eff_ratio, step=step, max_nfev=max_nfev, channels=AXES
    )
    names = [n for n, _p, _lo, _hi in RECALIBRATION]
    return {
        "factors": tuple(float(v) for v in fit.values),
        "parameters": dict(zip(names, (float(v) for v in fit.values), strict=True)),
        "intervals": {
            n: [float(a), float(b)] for n, (a, b) in zip(names, fit.intervals, strict=True)
        },
        "bounds": {n: [lo, hi] for n, _p, lo, hi in RECALIBRATION},
        "evaluations": fit.evaluations,
    }


def _stiffness_start(problem: ResponseProblem, effects: Effects, low: float, high: float) -> float:
    """Start the stiffness-ratio factor at the best of a coarse grid (by the fitted residual):
    the residual of an oscillation whose phase drifts is not convex in its frequency, so least
    squares from 1.0 can stall in the wrong basin (it did on a 7 % stiffness error)."""
    others = (1.0,) * (len(RECALIBRATION) - 1)
    best, best_cost = 1.0, math.inf
    for factor in STIFFNESS_GRID:
        if not low <= factor <= high:
            continue
        pred = problem.predict((factor, *others), effects)
        if not pred.success:
            continue
        r = problem.residual(pred.accel, problem.fit_mask)
        cost = float(np.dot(r, r))
        if cost < best_cost:
            best, best_cost = factor, cost
    return best


def _anti_aliased(out: SimulatedResponse, sensor_filter: tuple[float, int] | None) -> np.ndarray:
    """A simulated record's specific force filtered at the simulation's own rate before it is
    sampled on the record's grid, as the accelerometer's anti-alias filter does: point-sampling
    the impact's content above the Nyquist rate folds it into the fitted band.

    With the record's filter declared (`sensor.anti_alias_hz`, `sensor.anti_alias_order`), the
    model goes through that same causal Butterworth filter, started at rest on the first sample.
    Its phase lag is not a constant delay on the impact's broadband transient, and modelling it
    with a zero-phase 20 Hz filter left a structured z residual during the impact that the tyre
    stiffness then bent to absorb (session 8, clean curb seed 1 at the generator's own step:
    SSE 4495 at the true parameters with the zero-phase filter, 675 with the declared one; the
    tyre stiffness factor fitted 1.062 for a true 1.027). Undeclared: zero-phase at 20 Hz."""
    if not out.success:
        return out.accel_m_per_s2
    fs = 1.0 / float(np.median(np.diff(out.t_s)))
    accel = out.accel_m_per_s2
    if sensor_filter is None or sensor_filter[0] >= 0.45 * fs:
        return lowpass(accel, fs)
    return residual_sensor_filter(accel, fs, *sensor_filter)


def _failed(problem: ResponseProblem) -> np.ndarray:
    return np.full(int(problem.fit_mask.sum()) * 3, 1e3)


# the structural mode's screening frequencies, as fractions of the residual's peak: a mode
# coupled to the platform rings above its own (uncoupled) frequency, 2.4-3.9 % above it on the
# synthetic curb data of session 6, and a probe a few percent off drifts a cycle out of phase
# over the record and explains nothing
PEAK_FRACTIONS = (0.94, 0.97, 1.0)


def _probe_values(effect: CandidateEffect, metrics: dict[str, Any]) -> list[list[float]]:
    """The probe parameter vectors to screen an effect with (the best one is kept)."""
    values: list[list[float]] = [[]]
    for p in effect.parameters_for("accelerometer"):
        options = [p.probe]
        if p.name == "frequency_hz":  # start a structural mode at the peak the model lacks
            peaks = metrics["accel_x"]["missing_peaks"]
            inside = [q["frequency_hz"] for q in peaks if p.low <= q["frequency_hz"] <= p.high]
            if inside:
                options = [min(max(inside[0] * f, p.low), p.high) for f in PEAK_FRACTIONS]
        values = [v + [o] for v in values for o in options]
    return values


def screen(
    problem: ResponseProblem,
    recal: tuple[float, ...],
    effects: Effects,
    base_pred: np.ndarray,
    metrics: dict[str, Any],
    exclude: set[str],
) -> list[Candidate]:
    """Score every candidate by how much of the residual its predicted signature explains."""
    r0 = problem.residual(base_pred, problem.fit_mask)
    sse0 = float(np.dot(r0, r0))
    out = []
    for name, effect in LIBRARY.items():
        if name in exclude or not effect.signature_present(metrics):
            continue
        plist = effect.parameters_for("accelerometer")
        best: Candidate | None = None
        for probe in _probe_values(effect, metrics):
            cand = _screen_one(problem, recal, effects, name, plist, probe, r0, sse0)
            if best is None or cand.score > best.score:
                best = cand
        if best is not None:
            out.append(best)
    return sorted(out, key=lambda c: -c.score)


def _screen_one(
    problem: ResponseProblem,
    recal: tuple[float, ...],
    effects: Effects,
    name: str,
    plist: tuple[Any, ...],
    probe: list[float],
    r0: np.ndarray,
    sse0: float,
) -> Candidate:
    """One probe's score: the residual the effect predicts there, as a direction d, scaled by
    the least-squares factor within the size parameter's bounds."""
    pred = problem.predict(recal, (*effects, (name, tuple(probe))))
    if not pred.success:
        return Candidate(name, 0.0, {p.name: v for p, v in zip(plist, probe, strict=True)})
    # residual the effect predicts, as a direction: r(probe) = r0 - d
    d = r0 - problem.residual(pred.accel, problem.fit_mask)
    size = [i for i, p in enumerate(plist) if p.size][0]
    p = plist[size]
    lo_a, hi_a = sorted(
        ((p.low - p.null) / (probe[size] - p.null), (p.high - p.null) / (probe[size] - p.null))
    )
    dd = float(np.dot(d, d))
    alpha = float(np.clip(np.dot(r0, d) / dd, lo_a, hi_a)) if dd > 0 else 0.0
    sse = float(np.dot(r0 - alpha * d, r0 - alpha * d))
    start = list(probe)
    start[size] = p.null + alpha * (probe[size] - p.null)
    return Candidate(
        name,
        max(0.0, 1.0 - sse / sse0) if sse0 > 0 else 0.0,
        {q.name: float(v) for q, v in zip(plist, start, strict=True)},
    )


def unit_steps(plist: tuple[Any, ...], default: float) -> list[float]:
    """Finite-difference steps in unit coordinates: `default`, or a parameter's own `fd_step`
    where it is finer."""
    return [min(default, p.fd_step / (p.high - p.low)) if p.fd_step else default for p in plist]


def _fit_effect(
    problem: ResponseProblem,
    recal: tuple[float, ...],
    effects: Effects,
    name: str,
    start: list[float],
    max_nfev: int = 5,
) -> fitting.FitResult:
    """Full-model bounded fit of one effect's parameters on top of `effects`, `recal` held."""
    plist = resolve(name)[0].parameters_for("accelerometer")
    low = np.array([p.low for p in plist])
    high = np.array([p.high for p in plist])

    def fun(x: np.ndarray) -> np.ndarray:
        return problem.aligned_residual(recal, (*effects, (name, tuple(float(v) for v in x))))

    x0 = np.array(start, float)
    # a start at the null value has no gradient for dead-zone-like laws: start at the probe
    for i, p in enumerate(plist):
        if p.size and abs(x0[i] - p.null) < 1e-3 * (p.high - p.low):
            x0[i] = p.probe
    steps = np.array(unit_steps(plist, EFFECT_STEP))
    # one variance pooled over the three axes here (selection's rule (c)): the per-axis
    # covariance (fitting.channel_covariance) is the reported intervals' (joint_fit, session 13)
    # and reaches selection once the controls have been rerun with it
    return fitting.bounded_fit(
        fun, x0, low, high, problem.n_eff_ratio, step=steps, max_nfev=max_nfev
    )


def fit_candidate(
    problem: ResponseProblem,
    recal: tuple[float, ...],
    effects: Effects,
    candidate: Candidate,
    base_pred: np.ndarray,
    max_nfev: int = 5,
    nominal_effects: Effects | None = None,
) -> tuple[Candidate, np.ndarray]:
    """Full-model bounded fit of one candidate, then the three acceptance checks.

    `nominal_effects`: the effects already selected, refitted on the nominal model (from the
    second round on); the nominal-model fit of the candidate sits on them rather than on the
    values fitted on the recalibrated model."""
    effect = LIBRARY[candidate.effect]
    plist = effect.parameters_for("accelerometer")
    start = [candidate.parameters[p.name] for p in plist]
    baseline_shift = problem.shift_s
    numerical = problem.numerical_error(recal)
    fit = _fit_effect(problem, recal, effects, effect.name, start, max_nfev)
    if tuple(recal) != NOMINAL:
        # the same fit on the nominal model: recalibration ran before any effect was known and
        # may have taken this effect's signature for a parameter error (a gap's softening for a
        # lower stiffness); the lower SSE on the fitted blocks wins
        # started at the effect's typical size: the screening estimate was taken on the
        # recalibrated model, where the absorbed effect looks small (clearance seed 1: 0.12 mrad
        # for a true 1.18, whose basin on the nominal model is +-0.15 mrad wide)
        # From the second round on, the effects already selected are taken as refitted on the
        # nominal model too: fitted on a recalibration that absorbed the second effect, the
        # first one is off as well (two effects, seed 6: factors 0.873 / 0.791 for true 0.99 /
        # 1.0, Coulomb friction 455 N m for 358), and the second fitted on it comes out small.
        typical = [p.probe if p.size else v for p, v in zip(plist, start, strict=True)]
        alt_effects = effects if nominal_effects is None else nominal_effects
        alt = _fit_effect(problem, NOMINAL, alt_effects, effect.name, typical, max_nfev)
        if float(alt.residual @ alt.residual) < float(fit.residual @ fit.residual):
            fit, recal, effects = alt, NOMINAL, alt_effects
    values = tuple(float(v) for v in fit.values)
    intervals = [(float(a), float(b)) for a, b in fit.intervals]
    after = _judge(
        problem, candidate, recal, effects, values, intervals, fit.residual, base_pred, numerical
    )
    problem.shift_s = baseline_shift
    return candidate, after


def _judge(
    problem: ResponseProblem,
    candidate: Candidate,
    recal: tuple[float, ...],
    effects: Effects,
    values: tuple[float, ...],
    intervals: list[tuple[float, float]],
    residual: np.ndarray,
    base_pred: np.ndarray,
    numerical: np.ndarray,
) -> np.ndarray:
    """The acceptance checks of a candidate fitted at `values` on `recal` and `effects`; fills in
    the candidate and returns the model with it on the measured grid. Leaves the problem
    aligned for that model (the caller restores its own offset)."""
    effect = LIBRARY[candidate.effect]
    plist = effect.parameters_for("accelerometer")
    problem.align(recal, (*effects, (effect.name, values)))
    candidate.shift_s = problem.shift_s
    after = problem.predict(recal, (*effects, (effect.name, values))).accel
    r0 = problem.residual(base_pred, problem.fit_mask)
    r1 = residual
    ratio = min(problem.n_eff_ratio(r0), problem.n_eff_ratio(r1))
    k0 = (
        len(RECALIBRATION)
        + NUISANCE
        + sum(len(resolve(n)[0].parameters_for("accelerometer")) for n, _ in effects)
    )
    delta_ic = _ic(problem, r1, k0 + len(plist), ratio) - _ic(problem, r0, k0, ratio)
    held = _heldout(problem, base_pred, after)
    m = problem.held_mask
    signature = float(np.linalg.norm(((after - base_pred) * problem.weights)[m]))
    candidate.signature_to_numerical = signature / max(float(np.linalg.norm(numerical[m])), 1e-12)
    size_ok = _excludes_null(plist, {p.name: iv for p, iv in zip(plist, intervals, strict=True)})
    plausible = all(
        p.plausible[0] <= v <= p.plausible[1] for p, v in zip(plist, values, strict=True)
    )
    candidate.parameters = {p.name: v for p, v in zip(plist, values, strict=True)}
    candidate.intervals = {
        p.name: [float(a), float(b)] for p, (a, b) in zip(plist, intervals, strict=True)
    }
    candidate.delta_ic = float(delta_ic)
    # the score from the full-model fit (the screening's first-order estimate is replaced): the
    # fraction of the fitted blocks' residual SSE it explains, on the same baseline
    sse0 = float(r0 @ r0)
    candidate.score = max(0.0, 1.0 - float(r1 @ r1) / sse0) if sse0 > 0 else 0.0
    candidate.heldout = held
    candidate.checks = {
        "information_criterion_improves": bool(delta_ic < ACCEPT_DELTA_IC),
        "heldout_improvement_ci_excludes_zero": bool(
            held["improvement_ci95"][0] > MIN_HELDOUT_IMPROVEMENT
        ),
        "parameter_ci_excludes_null": bool(size_ok),
        "parameter_plausible": bool(plausible),
        "signature_exceeds_numerical_error": bool(
            candidate.signature_to_numerical > NUMERICAL_MARGIN
        ),
    }
    candidate.fitted = True
    candidate.factors = tuple(recal)
    candidate.base_effects = effects
    return after


HELDOUT_CHECK = "heldout_improvement_ci_excludes_zero"
REPORTED_CHECK = "reported_interval_excludes_null"  # set (False) only on a dropped effect


def refit_with_recalibration(
    problem: ResponseProblem, candidate: Candidate, base_pred: np.ndarray
) -> np.ndarray:
    """A candidate that passed every check but the held-out one, refitted together with the
    recalibration (and the effects already in the model), then judged again.

    Its fit held the recalibration at the values fitted without it, or at the nominal ones, and
    either can carry the effect's imprint: recalibration had traded the effect for parameter
    errors (structural mode seed 2, session 8: stiffness ratio 0.924 and tyre damping 1.096 for
    true 0.986 and 1.019), and on the nominal model the parameters' own few per cent of error
    remain. It then explains the fitted blocks (BIC -409) but not the held-out ones (95 %
    interval of the improvement 0.002-0.72); fitted jointly, the factors go to 0.988 / 0.995 /
    1.008 and the interval to 0.60-0.87. Returns the model with the refitted candidate."""
    effect = LIBRARY[candidate.effect]
    start_effects = (*candidate.base_effects, (effect.name, tuple(candidate.parameters.values())))
    baseline_shift = problem.shift_s
    numerical = problem.numerical_error(candidate.factors)
    problem.correct_time_step(candidate.factors, start_effects)
    fit = joint_fit(problem, candidate.factors, start_effects)
    mine = fit.intervals[-1]
    plist = effect.parameters_for("accelerometer")
    after = _judge(
        problem,
        candidate,
        fit.factors,
        fit.effects[:-1],
        fit.effects[-1][1],
        [(mine[p.name][0], mine[p.name][1]) for p in plist],
        problem.residual(fit.pred, problem.fit_mask),  # joint_fit's prediction is aligned
        base_pred,
        numerical,
    )
    candidate.refitted_with_recalibration = True
    problem.shift_s = baseline_shift
    return after


@dataclass
class JointFit:
    factors: tuple[float, ...]
    effects: Effects
    parameters: list[dict[str, float]]
    intervals: list[dict[str, list[float]]]
    pred: np.ndarray
    shift_s: float
    ssr_fit: float


def joint_fit(
    problem: ResponseProblem,
    factors: tuple[float, ...],
    effects: Effects,
    max_nfev: int = 4,
) -> JointFit:
    """Refit the recalibration parameters and the selected effects' parameters together, so an
    effect that recalibration partly absorbed gets its full size, and its interval accounts for
    the correlation with the model's own parameters."""
    plists = [resolve(name)[0].parameters_for("accelerometer") for name, _v in effects]
    low = [lo for _n, _p, lo, _hi in RECALIBRATION] + [p.low for pl in plists for p in pl]
    high = [hi for _n, _p, _lo, hi in RECALIBRATION] + [p.high for pl in plists for p in pl]
    nrec = len(RECALIBRATION)

    def unpack(x: np.ndarray) -> tuple[tuple[float, ...], Effects]:
        out, i = [], nrec
        for (name, _v), pl in zip(effects, plists, strict=True):
            out.append((name, tuple(float(v) for v in x[i : i + len(pl)])))
            i += len(pl)
        return tuple(float(v) for v in x[:nrec]), tuple(out)

    def fun(x: np.ndarray) -> np.ndarray:
        return problem.aligned_residual(*unpack(x))

    x0 = np.array([*factors, *(v for _n, vals in effects for v in vals)])
    fit = fitting.bounded_fit(
        fun,
        x0,
        np.array(low),
        np.array(high),
        problem.n_eff_ratio,
        step=np.array(
            [JOINT_STEP] * nrec + [v for pl in plists for v in unit_steps(pl, JOINT_STEP)]
        ),
        max_nfev=max_nfev,
        channels=AXES,  # each axis's own variance and n_eff (fitting.channel_covariance)
    )
    new_factors, new_effects = unpack(fit.values)
    params, intervals, i = [], [], nrec
    for pl in plists:
        params.append({p.name: float(fit.values[i + j]) for j, p in enumerate(pl)})
        intervals.append(
            {
                p.name: [float(fit.intervals[i + j][0]), float(fit.intervals[i + j][1])]
                for j, p in enumerate(pl)
            }
        )
        i += len(pl)
    shift = problem.align(new_factors, new_effects)
    pred = problem.predict(new_factors, new_effects).accel
    r = problem.residual(pred, problem.fit_mask)
    return JointFit(new_factors, new_effects, params, intervals, pred, shift, float(r @ r))


def form_uncertainty(
    problem: ResponseProblem,
    factors: tuple[float, ...],
    effects: Effects,
    selected: list[Candidate],
) -> tuple[tuple[float, ...], Effects, np.ndarray | None]:
    """Widen each selected effect's intervals by its law's form uncertainty, and adopt a form
    the data prefer decisively.

    The statistical interval says how well the data pin the parameter *of this law*; when the
    true law has another shape (sharper edges, a static friction peak, a laminar share), the
    estimate moves by more than that (session 6 benchmark: the truth inside 29 of 80 intervals,
    tyre hysteresis 30-40 % low with +-14 % intervals). The effect is refitted under each of its
    stated alternative forms (CandidateEffect.forms), together with the model's recalibration
    and the other effects (joint_fit), since a different law trades differently against the
    stiffnesses (session 8: with the recalibration held, the tyre's Iwan form fitted below the
    tanh law; at the true parameters it leaves an SSE of 1193 against the tanh law's 5365); the
    reported interval is the union of each law's own 95 % interval, the stated law's and every
    form's (until session 9: the stated law's interval moved to each form's estimate, which
    carried the worst-fitting law's width to the others).

    A form whose fit improves the information criterion over the stated law's by more than the
    acceptance margin (same parameter count, so by the SSE alone) is adopted: its estimate is
    reported and the model after is its fit. Returns the factors, effects and prediction after
    (the prediction None when no form was adopted)."""
    shift = problem.shift_s
    adopted_pred: np.ndarray | None = None
    r = problem.aligned_residual(factors, effects)  # the stated laws' fit, for comparison
    best_ssr = float(r @ r)
    ratio = problem.n_eff_ratio(r)
    for i, cand in enumerate(selected):
        effect = LIBRARY[cand.effect]
        cand.form_ssr_fit["stated"] = best_ssr
        cand.form_estimates["stated"] = dict(cand.parameters)
        cand.intervals_statistical = {k: list(v) for k, v in cand.intervals.items()}
        cand.form_intervals["stated"] = {k: list(v) for k, v in cand.intervals.items()}
        if not effect.forms:
            continue
        plist = effect.parameters_for("accelerometer")
        widened = {k: list(v) for k, v in cand.intervals.items()}
        start = (factors, effects)
        for form in effect.forms:
            name = f"{cand.effect}/{form}"
            others = start[1][:i] + start[1][i + 1 :]
            problem.correct_time_step(start[0], (*others, (name, start[1][i][1])))
            # the form's own parameters first (cheap, and it moves them: a joint fit started at
            # the stated law's optimum could end where it began, its first steps rejected),
            # then everything together from there
            own = _fit_effect(problem, start[0], others, name, list(start[1][i][1]))
            own_values = tuple(float(v) for v in own.values)
            form_effects = (*start[1][:i], (name, own_values), *start[1][i + 1 :])
            fit = joint_fit(problem, start[0], form_effects)
            estimate = {p.name: float(fit.parameters[i][p.name]) for p in plist}
            cand.form_estimates[form] = estimate
            cand.form_ssr_fit[form] = fit.ssr_fit
            own_interval = fit.intervals[i]
            cand.form_intervals[form] = {k: list(v) for k, v in own_interval.items()}
            for p in plist:  # the union of each law's own 95 % interval
                widened[p.name][0] = min(widened[p.name][0], own_interval[p.name][0])
                widened[p.name][1] = max(widened[p.name][1], own_interval[p.name][1])
            delta_ic = len(r) * ratio * math.log(max(fit.ssr_fit, 1e-300) / best_ssr)
            if delta_ic < ACCEPT_DELTA_IC:
                factors, effects, best_ssr = fit.factors, fit.effects, fit.ssr_fit
                adopted_pred, cand.adopted_form = fit.pred, form
                shift = fit.shift_s
        if cand.adopted_form:
            cand.parameters = dict(cand.form_estimates[cand.adopted_form])
        cand.intervals = widened
    problem.correct_time_step(factors, effects)
    problem.shift_s = shift
    return factors, effects, adopted_pred


def _nominal_start(problem: ResponseProblem, effects: Effects) -> tuple[tuple[float, ...], Effects]:
    """The selected effects refitted one by one on the nominal model: the second start of the
    final fit. Recalibration runs before any effect is known, so it can take an effect's
    signature for a parameter error (a gap's softening for a lower stiffness) and the effect
    then fits small from there; this start does not inherit that."""
    refit: Effects = ()
    for name, values in effects:
        fit = _fit_effect(problem, NOMINAL, refit, name, list(values))
        refit = (*refit, (name, tuple(float(v) for v in fit.values)))
    return NOMINAL, refit


def diagnose_response(dataset: Dataset, time_step_s: float = 1e-3) -> dict[str, Any]:
    started = time.perf_counter()
    problem = ResponseProblem(dataset, time_step_s)
    try:
        return _diagnose(problem, started)
    finally:
        problem.close()


def _screen_nominal_too(
    problem: ResponseProblem,
    screened: list[Candidate],
    nominal_shift: float,
    nominal_pred: Prediction,
    exclude: set[str],
    effects: Effects = (),
) -> list[Candidate]:
    """The first round's screen repeated on the nominal model; each candidate keeps the higher
    of its two scores. Recalibration runs before any effect is known and can take an effect's
    signature for a parameter error (a gap's softening for a lower stiffness): on that model
    the effect then explains little and was never shortlisted (clearance seed 2, session 5:
    screened fourth on factors 0.77 / 1.36). Its fits run on both models anyway
    (fit_candidate)."""
    shift = problem.shift_s
    problem.shift_s = nominal_shift
    base = nominal_pred.accel
    metrics = response_metrics(problem.meas - problem.bias(base), base, problem.fs)
    on_nominal = {c.effect: c for c in screen(problem, NOMINAL, effects, base, metrics, exclude)}
    problem.shift_s = shift
    merged = []
    for c in screened:
        n = on_nominal.pop(c.effect, None)
        merged.append(n if n is not None and n.score > c.score else c)
    merged += on_nominal.values()  # a signature seen on the nominal model only
    return sorted(merged, key=lambda c: -c.score)


def _excludes_null(plist: tuple[Parameter, ...], intervals: dict[str, Any]) -> bool:
    """Acceptance rule (c): some size parameter's interval excludes its null value. Applied to
    the statistical intervals, and again to the form-widened ones (doubtful_effects)."""
    return any(
        p.size and (intervals[p.name][0] > p.null or intervals[p.name][1] < p.null) for p in plist
    )


def reported_excludes_null(c: Candidate) -> bool:
    """Rule (c) on the interval the report states for the candidate (form-widened if widened)."""
    return _excludes_null(LIBRARY[c.effect].parameters_for("accelerometer"), c.intervals)


def doubtful_effects(selected: list[Candidate]) -> list[int]:
    """The selected effects (indices) whose reported, form-widened interval no longer excludes
    the null value: rule (c) read on what the report states (since session 11)."""
    return [i for i, c in enumerate(selected) if not reported_excludes_null(c)]


def _refit_without(
    problem: ResponseProblem,
    factors: tuple[float, ...],
    effects: Effects,
    selected: list[Candidate],
    drop: list[int],
) -> tuple[list[Candidate], tuple[float, ...], Effects, np.ndarray]:
    """The selected effects without those at the indices `drop`, refitted together with the
    recalibration on the step correction of what is kept (the final fit's two drop rules)."""
    kept = [c for i, c in enumerate(selected) if i not in drop]
    effects = tuple(e for i, e in enumerate(effects) if i not in drop)
    problem.correct_time_step(factors, effects)
    refit = joint_fit(problem, factors, effects)
    problem.shift_s = refit.shift_s
    for cand, p, iv in zip(kept, refit.parameters, refit.intervals, strict=True):
        cand.parameters, cand.intervals = p, iv
    return kept, refit.factors, refit.effects, refit.pred


def _rank(c: Candidate, selected: list[Candidate]) -> tuple[int, int, int, float]:
    """The report's order: selected effects first, then candidates that passed every check,
    then the other fitted ones, then the screened-only; by score within each."""
    accepted = c.fitted and bool(c.checks) and all(c.checks.values())
    chosen = any(c.effect == s.effect for s in selected)
    return (not chosen, not accepted, not c.fitted, -c.score)


def _diagnose(problem: ResponseProblem, started: float) -> dict[str, Any]:
    problem.correct_time_step(NOMINAL)
    nominal_shift = problem.align(NOMINAL, ())
    nominal_pred = problem.predict(NOMINAL, ())
    if not nominal_pred.success:
        raise RuntimeError(f"baseline simulation failed: {nominal_pred.message}")
    recal = recalibrate(problem, ())
    if recal["factors"] != NOMINAL:
        # the step correction, taken at the nominal model, is moved to the recalibrated one and
        # the recalibration repeated from there, as the final fit does (7 % stiffness error,
        # seed 4, session 13: stiffness-ratio factor 1.1123, 95 % 1.0994-1.1251, for a true
        # 1.0984 with the nominal model's correction)
        problem.correct_time_step(recal["factors"])
        first_pass = recal
        recal = recalibrate(problem, (), start_at=first_pass["factors"])
        recal["first_pass"] = {k: first_pass[k] for k in ("parameters", "evaluations")}
    factors = recal["factors"]
    if factors != NOMINAL:  # the step error of the recalibrated model, from here on
        problem.correct_time_step(factors)
    base_shift = problem.align(factors, ())
    base = problem.predict(factors, ()).accel
    base_metrics = response_metrics(problem.meas - problem.bias(base), base, problem.fs)
    effects: Effects = ()
    current = base
    current_metrics = base_metrics
    all_candidates: list[Candidate] = []
    selected: list[Candidate] = []
    dropped: list[Candidate] = []  # selected, then dropped on the form-widened interval
    for _round in range(MAX_EFFECTS):
        if selected and problem.error(current, problem.fit_mask) <= STOP_NRMSE:
            break
        if effects:  # the step correction now includes the effects found (their own step error)
            current = problem.recorrected(factors, effects)
            current_metrics = response_metrics(
                problem.meas - problem.bias(current), current, problem.fs
            )
        exclude = {c.effect for c in selected}
        screened = screen(problem, factors, effects, current, current_metrics, exclude)
        nominal_effects = None
        if not effects and factors != NOMINAL:
            screened = _screen_nominal_too(problem, screened, nominal_shift, nominal_pred, exclude)
        elif effects and factors != NOMINAL:
            # from the second round on, the same on the nominal model with the effects found so
            # far refitted on it (two effects, seed 4: on factors 0.858 / 0.936 the gap never
            # made the shortlist)
            nominal_effects = _nominal_start(problem, effects)[1]
            shift = problem.shift_s
            on_nominal_shift = problem.align(NOMINAL, nominal_effects)
            on_nominal = problem.predict(NOMINAL, nominal_effects)
            problem.shift_s = shift
            screened = _screen_nominal_too(
                problem, screened, on_nominal_shift, on_nominal, exclude, nominal_effects
            )
        shortlist = [c for c in screened if c.score >= MIN_SCORE][:SHORTLIST]
        # a sharp signature (the structural mode's missing peak) is fitted whatever its score:
        # its linear screen mixes the mode's ringing with its added-mass shift of the pitch,
        # which recalibration has already absorbed (session 6, seeds 6-8: scores 0.02)
        shortlist += [
            c for c in screened if LIBRARY[c.effect].sharp_signature and c not in shortlist
        ]
        fitted = []
        for cand in shortlist:
            cand, after = fit_candidate(
                problem, factors, effects, cand, current, nominal_effects=nominal_effects
            )
            fitted.append((cand, after))
        all_candidates += screened
        accepted = [(c, a) for c, a in fitted if all(c.checks.values())]
        if not accepted:
            # the best candidate that failed the held-out check alone is refitted together with
            # the recalibration, once per round (refit_with_recalibration)
            near = [
                c
                for c, _a in fitted
                if [k for k, ok in c.checks.items() if not ok] == [HELDOUT_CHECK]
            ]
            if near:
                cand = max(near, key=lambda c: c.score)
                after = refit_with_recalibration(problem, cand, current)
                if all(cand.checks.values()):
                    accepted = [(cand, after)]
                else:  # back to the round's step correction
                    problem.correct_time_step(factors, effects)
        if not accepted:
            break
        # among the accepted, the one that predicts the held-out blocks best (the information
        # criterion is dominated by the model's own discrepancy here and ranks less reliably)
        best, after = max(accepted, key=lambda ca: ca[0].heldout["improvement"])
        selected.append(best)
        factors = best.factors
        problem.shift_s = best.shift_s
        if best.base_effects != effects:  # it sits on the nominal-model refit of the others
            for cand, (_name, values) in zip(selected[:-1], best.base_effects, strict=True):
                plist = LIBRARY[cand.effect].parameters_for("accelerometer")
                cand.parameters = {p.name: v for p, v in zip(plist, values, strict=True)}
        effects = (*best.base_effects, (best.effect, tuple(best.parameters.values())))
        current = after
        current_metrics = response_metrics(
            problem.meas - problem.bias(current), current, problem.fs
        )
    if selected:  # final fit: recalibration and the selected effects together (full model)
        problem.step_divisor = FINAL_STEP_DIVISOR  # its correction from the two finest steps
        # starts: the sequential fit and, unless that already sits on the nominal model, the
        # effects refitted on it; the lower SSE on the fitted blocks wins. Then, as often as
        # STEP_PASSES says, the step correction is moved to the fit's point and the fit repeated
        # from there: a gap's step error depends on the gap (clearance seed 2: SSE at the true
        # parameters 5627 with the step correction of the model without the gap, 802 with it)
        for step_pass in range(STEP_PASSES):
            current = problem.recorrected(factors, effects)
            sequential_shift = problem.shift_s
            starts = [(factors, effects)]
            if step_pass == 0 and factors != NOMINAL:
                starts.append(_nominal_start(problem, effects))
            best_fit = min(
                (joint_fit(problem, *start) for start in starts), key=lambda f: f.ssr_fit
            )
            if _heldout(problem, base, best_fit.pred)["improvement_ci95"][0] <= 0.0:
                # the joint refit lost the held-out improvement: keep the sequential fit
                # (joint_fit changes nothing but the alignment)
                problem.shift_s = sequential_shift
                break
            factors, effects, current = best_fit.factors, best_fit.effects, best_fit.pred
            problem.shift_s = best_fit.shift_s
            for cand, p, iv in zip(selected, best_fit.parameters, best_fit.intervals, strict=True):
                cand.parameters, cand.intervals = p, iv
        # an effect added in a later round whose size the final fit no longer tells from zero
        # is dropped, and the others refitted without it (quadratic damping seed 3, session 8:
        # a second-round gap of 1.7e-6 rad, final 95 % interval -7.6e-6..1.1e-5, was kept)
        if unsure := [i for i in doubtful_effects(selected) if i > 0]:
            selected, factors, effects, current = _refit_without(
                problem, factors, effects, selected, unsure
            )
        factors, effects, adopted = form_uncertainty(problem, factors, effects, selected)
        if adopted is not None:
            current = adopted
        # rule (c) once more, on the reported intervals: an effect that one of its own stated
        # laws cannot tell from zero is not found, and the rest are refitted without it
        # (session 11, clearance x0.5 seed 1: the gap not fitted, a 5.3 kg mode at 5.4 Hz
        # selected instead, 1.5-9.0 kg under the stated law, -0.2-10.7 under the heavy form)
        while selected and (doubtful := doubtful_effects(selected)):
            for i in doubtful:
                selected[i].checks[REPORTED_CHECK] = False
            dropped += [selected[i] for i in doubtful]
            if len(doubtful) == len(selected):  # back to the recalibrated model
                selected, effects = [], ()
                factors, current = recal["factors"], base
                problem.correct_time_step(factors)
                problem.shift_s = base_shift
                break
            selected, factors, effects, current = _refit_without(
                problem, factors, effects, selected, doubtful
            )
            factors, effects, adopted = form_uncertainty(problem, factors, effects, selected)
            if adopted is not None:
                current = adopted
        current_metrics = response_metrics(
            problem.meas - problem.bias(current), current, problem.fs
        )
    error_after = problem.error(current, problem.fit_mask)
    if selected:
        verdict = "effect_found"
    elif problem.error(base, problem.fit_mask) > UNEXPLAINED_NRMSE:
        verdict = "unexplained_residual"
    else:
        verdict = "no_missing_effect"
    held = _heldout(problem, base, current)
    unexplained_after = error_after > UNEXPLAINED_NRMSE
    prov = provenance(
        problem.params_for(factors, ()),
        problem.cache.dt,
        dataset=problem.dataset.name,
        test=problem.dataset.conditions["test"],
    )
    # first-round scores per effect (the later rounds' scores are in the report's rounds)
    first: dict[str, Candidate] = {}
    for c in all_candidates:
        first.setdefault(c.effect, c)
    report = {
        "verdict": verdict,
        "baseline": {
            "error": {
                "nrmse_band_fit": problem.error(base, problem.fit_mask),
                "nrmse_band_heldout": problem.error(base, problem.held_mask),
                "nrmse_band_nominal_fit": problem.error(nominal_pred.accel, problem.fit_mask),
                "band_hz": [0.2, 20.0],
            },
            "metrics": {
                "channels": base_metrics,
                "recalibration": recal,
                "time_offset_s": problem.shift_s,
                "sensor_bias_m_per_s2": problem.bias(base).tolist(),
            },
        },
        "candidates": [
            {
                "effect": c.effect,
                "score": c.score,
                "parameters": c.parameters,
                "intervals": c.intervals,
            }
            for c in sorted(first.values(), key=lambda c: _rank(c, selected))
        ],
        "selected": [  # intervals: statistical widened by form uncertainty (form_uncertainty)
            {"effect": c.effect, "parameters": c.parameters, "intervals": c.intervals}
            for c in selected
        ],
        "after": {
            "error": {
                "nrmse_band_fit": error_after,
                "nrmse_band_heldout": problem.error(current, problem.held_mask),
                "band_hz": [0.2, 20.0],
            },
            "metrics": {
                "channels": current_metrics,
                # what is left after the diagnosis, with or without an effect added: an effect
                # outside the library leaves it true (until session 15 it was false whenever
                # nothing was selected, which read as "explained")
                "unexplained_residual_remaining": bool(unexplained_after),
                "recalibration_factors": dict(
                    zip([n for n, *_r in RECALIBRATION], factors, strict=True)
                ),
                "fits": [c.as_dict() for c in all_candidates if c.fitted],
                "form_uncertainty": [
                    {
                        "effect": c.effect,
                        "forms": LIBRARY[c.effect].forms,
                        "estimates": c.form_estimates,
                        "ssr_fit": c.form_ssr_fit,
                        "adopted_form": c.adopted_form or None,
                        "intervals_statistical": c.intervals_statistical,
                        "form_intervals": c.form_intervals,
                        "intervals": c.intervals,
                        "interval_excludes_null": reported_excludes_null(c),
                        "dropped": c in dropped,
                    }
                    for c in [*selected, *dropped]
                ],
                "simulations": problem.simulations,
                "settles": problem.cache.settles,  # at the fit's step; the corrections' below
                "settle_ke_tol_j": problem.cache.settle_ke_tol_j,
                "time_step_correction": {  # to the step-free response (step_correction)
                    "fine_time_step_s": problem.cache.dt / 2,
                    "final_fine_time_steps_s": problem.fine_time_steps_s(FINAL_STEP_DIVISOR),
                    "extrapolation": STEP_EXTRAPOLATION,
                    "at": problem.correction_at,
                    "settles": sum(fine.settles for fine in problem._fine.values()),
                },
                "sensor_filter": (
                    None
                    if problem.sensor_filter is None
                    else {
                        "kind": "causal Butterworth",
                        "cutoff_hz": problem.sensor_filter[0],
                        "order": problem.sensor_filter[1],
                    }
                ),
                "wall_s": time.perf_counter() - started,
                "provenance": {k: v for k, v in prov.items() if k != "params"},
            },
        },
        "heldout": {
            "before": {
                "nrmse_weighted": held["nrmse_before"],
                "nrmse_weighted_ci95": held["nrmse_before_ci95"],
            },
            "after": {
                "nrmse_weighted": held["nrmse_after"],
                "nrmse_weighted_ci95": held["nrmse_after_ci95"],
                "improvement": held["improvement"],
                "improvement_ci95": held["improvement_ci95"],
            },
        },
        "_series": {
            "t_s": problem.t,
            "measured": problem.meas,
            "before": base + problem.bias(base),
            "after": current + problem.bias(current),
            "fit_mask": problem.fit_mask,
        },
    }
    return report
