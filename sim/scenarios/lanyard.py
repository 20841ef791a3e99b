"""Fall-arrest force histories: the lanyard force a falling manikin puts on the lift's top rail.

The thesis applied measured load-cell histories of 1.83 m and 3.35 m manikin drops (its Fig. 10, an
image only). We rebuild them from the physics of the test: a manikin of mass m falls freely through
the drop height h until its lanyard goes taut, then the lanyard (tension only) decelerates it as a
spring with hysteretic damping; it rebounds, goes slack, falls back, and so on until it hangs at
rest (force m g). The lanyard's stiffness is calibrated on the one public figure we have
(modeling-notes.md, Harris et al. 2010): a 77 kg mass dropped 0.914 m (36 in) produced a 10.7 kN
peak. For an undamped spring the peak is m g (1 + sqrt(1 + 2 k h / (m g))), so
k = ((F/(m g) - 1)^2 - 1) m g / (2 h) = 71.5 kN/m; with the damping the calibration is solved
numerically so the damped model reproduces 10.7 kN at 0.914 m. The same lanyard and mass then give
the 1.83 m and 3.35 m histories (peaks ~15 and ~20 kN, ~0.1 s pulses).

Estimates (docs/model.md): manikin mass 77 kg (the calibration test's mass); damping ratio 0.35
(webbing hysteresis and the body's own give: a restitution of ~0.3 per bounce, so a rebound
rises ~10% of the drop); the lift's rail is treated as a fixed
anchor (it moves millimetres while the manikin moves metres).
"""

from __future__ import annotations

import io
import math
from functools import lru_cache
from importlib import resources

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sim.force_history import parse_force_csv
from sim.limits import DROP_HEIGHT_M, InputError

MANIKIN_MASS_KG = 77.0
CALIBRATION_DROP_M = 0.914
CALIBRATION_PEAK_N = 10.7e3
DAMPING_RATIO = 0.35
SAMPLE_RATE_HZ = 1000.0
DURATION_S = 4.0
GRAVITY = 9.81


def _simulate(stiffness: float, drop_m: float, duration_s: float = DURATION_S) -> np.ndarray:
    """Rows (t_s, force_N), t = 0 when the lanyard goes taut."""
    m = MANIKIN_MASS_KG
    c = 2.0 * DAMPING_RATIO * math.sqrt(stiffness * m)
    v0 = math.sqrt(2.0 * GRAVITY * drop_m)  # downward speed when taut

    def tension(x: float, v: float) -> float:  # x: stretch (down +), v: its rate
        return max(0.0, stiffness * x + c * v) if x > 0.0 else 0.0

    def rhs(t: float, y: np.ndarray) -> list[float]:
        x, v = y
        return [v, GRAVITY - tension(x, v) / m]

    t = np.arange(0.0, duration_s, 1.0 / SAMPLE_RATE_HZ)
    sol = solve_ivp(rhs, (0.0, duration_s), [0.0, v0], t_eval=t, max_step=2e-4, rtol=1e-9)
    force = np.array([tension(x, v) for x, v in zip(sol.y[0], sol.y[1], strict=True)])
    return np.column_stack([sol.t, force])


@lru_cache(maxsize=1)
def calibrated_stiffness() -> float:
    """Lanyard stiffness (N/m) whose damped peak matches Harris et al.'s 10.7 kN at 0.914 m."""

    def peak_error(k: float) -> float:
        return float(_simulate(k, CALIBRATION_DROP_M, 0.5)[:, 1].max() - CALIBRATION_PEAK_N)

    return float(brentq(peak_error, 1e4, 1e6, xtol=1.0))


def force_history(drop_m: float, lead_s: float = 0.2) -> np.ndarray:
    """Rows (t_s, force_N) for a drop of `drop_m`, starting `lead_s` before the lanyard bites."""
    rows = _simulate(calibrated_stiffness(), drop_m)
    lead = np.column_stack(
        [
            np.arange(0.0, lead_s, 1.0 / SAMPLE_RATE_HZ),
            np.zeros(int(round(lead_s * SAMPLE_RATE_HZ))),
        ]
    )
    rows[:, 0] += lead_s
    return np.vstack([lead, rows])


def shipped_history(drop_m: float) -> np.ndarray:
    """The documented history shipped as package data (sim/data/fall_arrest_<h>m.csv)."""
    if drop_m not in DROP_HEIGHT_M:
        raise InputError("drop_height_m", drop_m, "one of " + ", ".join(map(str, DROP_HEIGHT_M)))
    text = resources.files("sim").joinpath(f"data/fall_arrest_{drop_m:.2f}m.csv").read_text()
    return parse_force_csv(text)


def write_csv(rows: np.ndarray, drop_m: float) -> str:
    out = io.StringIO()
    out.write(
        f"# lanyard force for a {drop_m} m manikin drop, rebuilt by sim.scenarios.lanyard: "
        f"{MANIKIN_MASS_KG} kg, k = {calibrated_stiffness():.0f} N/m (10.7 kN at 0.914 m), "
        f"damping ratio {DAMPING_RATIO}\n"
    )
    out.write("time_s,force_N\n")
    for t, f in rows:
        out.write(f"{t:.4f},{f:.2f}\n")
    return out.getvalue()
