"""Diagnosis of a CG table (Table 6 of the thesis is the real example).

The model is settled at each measured platform height and its CG compared with the measured one
(x from the middle of the wheelbase, as force plates measure it). Residuals are scaled by an
assumed measurement uncertainty (3 mm in z, 1 mm in x: Table 6 prints whole millimetres and
comes from force plates plus a tilt test). Recalibration first fits the height of the bottom
scissor pins, an estimate (Table 1's outer frame 1 CM less half a level) that sets where the
stack sits for a given platform height (+-30 mm allowed). (The tyre radius would be the obvious
candidate, but in this model it only places the wheel centres: the CG does not depend on it.)
The only static candidate in the library is `mass_offset` (a platform mass offset and
a chassis CM height offset). Held-out: leave one height out, refitted on the linearisation of
the full model at the solution; intervals by a bootstrap over heights.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from sim.assembly import settled_lift
from sim.loop import fitting
from sim.loop.dataset import Dataset
from sim.loop.effects import LIBRARY
from sim.loop.residual import cg_metrics
from sim.params import LiftParams
from sim.provenance import provenance

SIGMA_Z_M = 3e-3
SIGMA_X_M = 1e-3
RECAL_PATH = "geometry.bottom_pin_z_m"
RECAL_BOUNDS_M = (0.4779, 0.5379)  # the estimate 0.5079 m +-30 mm
ACCEPT_DELTA_IC = -6.0


class CGProblem:
    def __init__(self, dataset: Dataset, time_step_s: float):
        cols = dataset.columns
        self.dataset = dataset
        self.heights = cols["platform_height_m"]
        self.z_meas, self.x_meas = cols["z_m"], cols["x_m"]
        self.dt = time_step_s
        self.base = LiftParams.default().with_overrides(
            {"loads_on": bool(dataset.conditions["loads_on"])}
        )
        self._memo: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.settles = 0

    def params(self, pin_z_m: float, effect_values: dict[str, float] | None) -> LiftParams:
        p = self.base.with_overrides({RECAL_PATH: float(pin_z_m)})
        if effect_values:
            p = LIBRARY["mass_offset"].params(p, effect_values)
        return p

    def cg(self, params: LiftParams) -> tuple[np.ndarray, np.ndarray]:
        if params.hash not in self._memo:
            xs, zs = [], []
            x_ref = params.geometry["wheel_centre_x_m"]
            for h in self.heights:
                model = settled_lift(params, float(h), self.dt)
                x, _y, z = model.centre_of_gravity()
                model.close()
                self.settles += 1
                xs.append(x - x_ref)
                zs.append(z)
            self._memo[params.hash] = (np.array(xs), np.array(zs))
        return self._memo[params.hash]

    def residual(self, params: LiftParams) -> np.ndarray:
        x, z = self.cg(params)
        return np.concatenate([(z - self.z_meas) / SIGMA_Z_M, (x - self.x_meas) / SIGMA_X_M])


def _loo(jac: np.ndarray, r: np.ndarray, n_heights: int) -> np.ndarray:
    """Leave-one-height-out residuals of a linearised fit (r = current residual, jac its
    Jacobian): refit on the other heights, predict the left-out one (z and x rows)."""
    out = np.zeros_like(r)
    for j in range(n_heights):
        keep = np.array([i % n_heights != j for i in range(len(r))])
        delta, *_ = np.linalg.lstsq(jac[keep], -r[keep], rcond=None)
        out[~keep] = r[~keep] + jac[~keep] @ delta
    return out


def _fd_jac(fun: Any, x: np.ndarray, span: np.ndarray, step: float = 0.02) -> np.ndarray:
    r0 = fun(x)
    cols = []
    for i in range(len(x)):
        dx = np.array(x, float)
        dx[i] += step * span[i]
        cols.append((fun(dx) - r0) / (step * span[i]))
    return np.column_stack(cols)


def diagnose_cg(dataset: Dataset, time_step_s: float = 1e-3) -> dict[str, Any]:
    started = time.perf_counter()
    pr = CGProblem(dataset, time_step_s)
    n_h = len(pr.heights)
    nominal_pin_z = float(pr.base.geometry["bottom_pin_z_m"])
    nominal = pr.params(nominal_pin_z, None)
    r_nominal = pr.residual(nominal)

    lo, hi = RECAL_BOUNDS_M

    def f_recal(x: np.ndarray) -> np.ndarray:
        return pr.residual(pr.params(float(x[0]), None))

    recal = fitting.bounded_fit(
        f_recal, np.array([nominal_pin_z]), np.array([lo]), np.array([hi]), lambda r: 1.0,
        max_nfev=4,
    )  # fmt: skip
    pin_z = float(recal.values[0])
    r_base = recal.residual

    effect = LIBRARY["mass_offset"]
    plist = effect.parameters_for("cg_table")
    low = np.array([lo] + [p.low for p in plist])
    high = np.array([hi] + [p.high for p in plist])

    def unpack(x: np.ndarray) -> tuple[float, dict[str, float]]:
        return float(x[0]), {p.name: float(v) for p, v in zip(plist, x[1:], strict=True)}

    def f_joint(x: np.ndarray) -> np.ndarray:
        pin, values = unpack(x)
        return pr.residual(pr.params(pin, values))

    x0 = np.array([pin_z] + [0.0 for _p in plist])
    fit = fitting.bounded_fit(f_joint, x0, low, high, lambda r: 1.0, max_nfev=4)
    r_after = fit.residual
    n = len(r_base)
    ic0 = fitting.information_criterion(float(r_base @ r_base), n, n, 1)
    ic1 = fitting.information_criterion(float(r_after @ r_after), n, n, 1 + len(plist))
    # held out: leave one height out on the linearisation at each solution
    jac_base = _fd_jac(f_recal, recal.values, high[:1] - low[:1])
    jac_after = _fd_jac(f_joint, fit.values, high - low)
    loo_before = _loo(jac_base, r_base, n_h)
    loo_after = _loo(jac_after, r_after, n_h)
    per_h_before = np.array([loo_before[j] ** 2 + loo_before[j + n_h] ** 2 for j in range(n_h)])
    per_h_after = np.array([loo_after[j] ** 2 + loo_after[j + n_h] ** 2 for j in range(n_h)])
    held = fitting.block_bootstrap(per_h_before, per_h_after, np.ones(n_h), 1)
    pin_z_after, values = unpack(fit.values)
    intervals = {
        p.name: [float(a), float(b)] for p, (a, b) in zip(plist, fit.intervals[1:], strict=True)
    }
    size_ok = any(
        iv[0] > p.null or iv[1] < p.null for p, iv in zip(plist, intervals.values(), strict=True)
    )
    plausible = all(p.plausible[0] <= values[p.name] <= p.plausible[1] for p in plist)
    checks = {
        "information_criterion_improves": bool(ic1 - ic0 < ACCEPT_DELTA_IC),
        "heldout_improvement_ci_excludes_zero": bool(held["improvement_ci95"][0] > 0.0),
        "parameter_ci_excludes_null": bool(size_ok),
        "parameter_plausible": bool(plausible),
    }
    accepted = all(checks.values())
    final_params = pr.params(pin_z_after, values) if accepted else pr.params(pin_z, None)
    x_before, z_before = pr.cg(pr.params(pin_z, None))
    x_after, z_after = pr.cg(final_params)
    _x_nom, z_nom = pr.cg(nominal)
    chi_base = math.sqrt(float(r_base @ r_base) / n)
    if accepted:
        verdict = "effect_found"
    elif chi_base > 2.0:  # residual larger than twice the stated measurement uncertainty
        verdict = "unexplained_residual"
    else:
        verdict = "no_missing_effect"

    def err(z: np.ndarray) -> dict[str, float]:
        pct = (z - pr.z_meas) / pr.z_meas * 100.0
        return {
            "max_abs_error_z_percent": float(np.max(np.abs(pct))),
            "rms_error_z_mm": float(np.sqrt(np.mean((z - pr.z_meas) ** 2)) * 1e3),
        }

    prov = provenance(final_params, time_step_s, dataset=dataset.name, kind="cg_table")
    score = max(0.0, 1.0 - float(r_after @ r_after) / max(float(r_base @ r_base), 1e-300))
    return {
        "verdict": verdict,
        "baseline": {
            "error": {**err(z_before), "nominal": err(z_nom)},
            "metrics": {
                "per_height": cg_metrics(pr.heights, pr.z_meas, z_before),
                "per_height_nominal": cg_metrics(pr.heights, pr.z_meas, z_nom),
                "x_error_mm": ((x_before - pr.x_meas) * 1e3).tolist(),
                "recalibration": {
                    "parameters": {"bottom_pin_z_m": pin_z},
                    "intervals": {"bottom_pin_z_m": [float(v) for v in recal.intervals[0]]},
                    "bounds": {"bottom_pin_z_m": list(RECAL_BOUNDS_M)},
                    "nominal": {"bottom_pin_z_m": nominal_pin_z},
                },
                "chi_per_residual": chi_base,
                "nominal_chi_per_residual": math.sqrt(float(r_nominal @ r_nominal) / n),
                "assumed_uncertainty_m": {"z": SIGMA_Z_M, "x": SIGMA_X_M},
            },
        },
        "candidates": [
            {"effect": "mass_offset", "score": score, "parameters": values, "intervals": intervals}
        ],
        "selected": (
            [{"effect": "mass_offset", "parameters": values, "intervals": intervals}]
            if accepted
            else []
        ),
        "after": {
            "error": err(z_after),
            "metrics": {
                "per_height": cg_metrics(pr.heights, pr.z_meas, z_after),
                "x_error_mm": ((x_after - pr.x_meas) * 1e3).tolist(),
                "fit": {
                    "bottom_pin_z_m": pin_z_after,
                    **values,
                    "delta_information_criterion": ic1 - ic0,
                    "checks": checks,
                },
                "other_effects": "the dynamic effects of the library leave a static CG alone",
                "settles": pr.settles,
                "wall_s": time.perf_counter() - started,
                "provenance": {k: v for k, v in prov.items() if k != "params"},
            },
        },
        "heldout": {
            "before": {
                "loo_rms_scaled": math.sqrt(float(per_h_before.mean())),
                "nrmse_weighted_ci95": held["nrmse_before_ci95"],
            },
            "after": {
                "loo_rms_scaled": math.sqrt(float(per_h_after.mean())),
                "improvement": held["improvement"],
                "improvement_ci95": held["improvement_ci95"],
            },
        },
        "_series": {
            "heights_m": pr.heights.tolist(),
            "measured_z_m": pr.z_meas.tolist(),
            "before_z_m": z_before.tolist(),
            "after_z_m": z_after.tolist(),
        },
    }
