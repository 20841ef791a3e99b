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

An energy-absorbing lanyard (the thesis's tests used them, 3.2) is the same webbing in series with
a tear-web absorber (`arrest`): while the webbing's force would exceed the absorber's deployment
force and the manikin still moves down, the absorber tears and the force is the deployment force;
once the manikin turns, the tear stays and the webbing carries the rebound. ANSI Z359.13 holds a
personal absorber's average arrest force to 4.0 kN (900 lbf) and its deployment to 1.2 m. The
deployment force is the user's (the fall arrest's `absorber_force_n`, `scissorlift lanyard`),
since the thesis names no absorber. Without an absorber (infinite deployment force) it is the
elastic model above.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sim.force_history import parse_force_csv
from sim.limits import (
    ABSORBER_FORCE_N,
    DROP_HEIGHT_M,
    LANYARD_DROP_M,
    MANIKIN_MASS,
    InputError,
)
from sim.provenance import code_version

MANIKIN_MASS_KG = 77.0
CALIBRATION_DROP_M = 0.914
CALIBRATION_PEAK_N = 10.7e3
DAMPING_RATIO = 0.35
SAMPLE_RATE_HZ = 1000.0
DURATION_S = 4.0
GRAVITY = 9.81
# ANSI Z359.13-2009, personal energy absorbers: deployment at most 1.2 m (48 in), average arrest
# force at most 4.0 kN (900 lbf) for a 6 ft free fall
MAX_TEAR_M = 1.2


def _simulate(stiffness: float, drop_m: float, duration_s: float = DURATION_S) -> np.ndarray:
    """Rows (t_s, force_N) of the elastic lanyard, t = 0 when it goes taut."""
    return _arrest(stiffness, drop_m, duration_s, math.inf, MANIKIN_MASS_KG)[0]


def _arrest(
    stiffness: float,
    drop_m: float,
    duration_s: float,
    deploy_force_n: float,
    mass_kg: float,
    max_tear_m: float = MAX_TEAR_M,
) -> tuple[np.ndarray, float]:
    """(rows (t_s, force_N), the absorber's torn length m). State: the manikin's fall past the
    taut point x, its speed v (both down +) and the webbing's stretch s; the absorber's tear is
    x - s. Taut and k s + c v above the deployment force: the absorber tears, the force is the
    deployment force and the webbing creeps as k s + c ds/dt = deployment force (tearing rate
    v - ds/dt > 0 exactly then); taut otherwise: ds/dt = v; slack (s <= 0): no force. A fully
    torn absorber (`max_tear_m`) tears no further: the webbing alone takes what is left."""
    m = mass_kg
    c = 2.0 * DAMPING_RATIO * math.sqrt(stiffness * m)
    v0 = math.sqrt(2.0 * GRAVITY * drop_m)  # downward speed when taut
    t = np.arange(0.0, duration_s, 1.0 / SAMPLE_RATE_HZ)
    if math.isinf(deploy_force_n):  # webbing alone: s = x, two states (the shipped histories)

        def tension(x: float, v: float) -> float:  # x: stretch (down +), v: its rate
            return max(0.0, stiffness * x + c * v) if x > 0.0 else 0.0

        def rhs2(t: float, y: np.ndarray) -> list[float]:
            x, v = y
            return [v, GRAVITY - tension(x, v) / m]

        sol = solve_ivp(rhs2, (0.0, duration_s), [0.0, v0], t_eval=t, max_step=2e-4, rtol=1e-9)
        force = np.array([tension(x, v) for x, v in zip(sol.y[0], sol.y[1], strict=True)])
        return np.column_stack([sol.t, force]), 0.0

    def tension_and_rate(x: float, v: float, s: float) -> tuple[float, float]:
        if s <= 0.0:
            return 0.0, v
        pull = stiffness * s + c * v
        if pull > deploy_force_n and x - s < max_tear_m:
            return deploy_force_n, (deploy_force_n - stiffness * s) / c
        return max(0.0, pull), v

    def rhs(t: float, y: np.ndarray) -> list[float]:
        x, v, s = y
        force, ds = tension_and_rate(x, v, s)
        return [v, GRAVITY - force / m, ds]

    sol = solve_ivp(rhs, (0.0, duration_s), [0.0, v0, 0.0], t_eval=t, max_step=2e-4, rtol=1e-9)
    force = np.array([tension_and_rate(*y)[0] for y in sol.y.T])
    torn = float(np.max(sol.y[0] - sol.y[2]))
    return np.column_stack([sol.t, force]), torn


@lru_cache(maxsize=1)
def calibrated_stiffness() -> float:
    """Lanyard stiffness (N/m) whose damped peak matches Harris et al.'s 10.7 kN at 0.914 m."""

    def peak_error(k: float) -> float:
        return float(_simulate(k, CALIBRATION_DROP_M, 0.5)[:, 1].max() - CALIBRATION_PEAK_N)

    return float(brentq(peak_error, 1e4, 1e6, xtol=1.0))


def force_history(drop_m: float, lead_s: float = 0.2) -> np.ndarray:
    """Rows (t_s, force_N) for a drop of `drop_m`, starting `lead_s` before the lanyard bites
    (the elastic lanyard of the shipped histories)."""
    return arrest(drop_m, lead_s=lead_s).rows


@dataclass(frozen=True)
class Arrest:
    """A rebuilt fall arrest: the force history and what produced it."""

    rows: np.ndarray  # (t_s, force_N), `lead_s` of zeros before the lanyard bites
    drop_m: float
    mass_kg: float
    deploy_force_n: float  # inf: no absorber (the elastic lanyard)
    torn_m: float  # the absorber's deployment; 0 without one

    @property
    def peak_force_n(self) -> float:
        return float(self.rows[:, 1].max())


def arrest(
    drop_m: float,
    deploy_force_n: float = math.inf,
    mass_kg: float = MANIKIN_MASS_KG,
    lead_s: float = 0.2,
) -> Arrest:
    """The lanyard force of a manikin of `mass_kg` falling `drop_m` freely before its lanyard
    goes taut, with a tear-web absorber deploying at `deploy_force_n` (inf: none). Inputs are
    checked against sim.limits, and the deployment force must exceed 1.2 times the weight (at
    the weight the absorber would never stop the fall; near it, only after metres of tear)."""
    LANYARD_DROP_M.check("drop_height_m", drop_m)
    MANIKIN_MASS.check("mass_kg", mass_kg)
    if not math.isinf(deploy_force_n):
        ABSORBER_FORCE_N.check("absorber_force_n", deploy_force_n)
        weight = mass_kg * GRAVITY
        if deploy_force_n <= 1.2 * weight:
            raise InputError(
                "absorber_force_n",
                deploy_force_n,
                f"above 1.2 x the manikin's weight ({1.2 * weight:.0f} N for {mass_kg:g} kg)",
            )
    rows, torn = _arrest(calibrated_stiffness(), drop_m, DURATION_S, deploy_force_n, mass_kg)
    lead = np.column_stack(
        [
            np.arange(0.0, lead_s, 1.0 / SAMPLE_RATE_HZ),
            np.zeros(int(round(lead_s * SAMPLE_RATE_HZ))),
        ]
    )
    rows[:, 0] += lead_s
    return Arrest(np.vstack([lead, rows]), drop_m, mass_kg, deploy_force_n, torn)


def check_shipped_drop(drop_m: float) -> float:
    """`drop_m` if it is one of the shipped drops (DROP_HEIGHT_M), else InputError."""
    if drop_m not in DROP_HEIGHT_M:
        raise InputError("drop_height_m", drop_m, "one of " + ", ".join(map(str, DROP_HEIGHT_M)))
    return drop_m


def shipped_history(drop_m: float) -> np.ndarray:
    """The documented history shipped as package data (sim/data/fall_arrest_<h>m.csv)."""
    check_shipped_drop(drop_m)
    text = resources.files("sim").joinpath(f"data/fall_arrest_{drop_m:.2f}m.csv").read_text()
    return parse_force_csv(text)


def _csv(header: str, rows: np.ndarray) -> str:
    out = io.StringIO()
    out.write(f"# {header}\n")
    out.write("time_s,force_N\n")
    for t, f in rows:
        out.write(f"{t:.4f},{f:.2f}\n")
    return out.getvalue()


def write_csv(rows: np.ndarray, drop_m: float) -> str:
    return _csv(
        f"lanyard force for a {drop_m} m manikin drop, rebuilt by sim.scenarios.lanyard: "
        f"{MANIKIN_MASS_KG} kg, k = {calibrated_stiffness():.0f} N/m (10.7 kN at 0.914 m), "
        f"damping ratio {DAMPING_RATIO}",
        rows,
    )


def arrest_csv(a: Arrest) -> str:
    """`a` as a force CSV (`--force-csv`), its inputs and code version in the header."""
    absorber = (
        "no absorber (elastic lanyard)"
        if math.isinf(a.deploy_force_n)
        else f"absorber deploying at {a.deploy_force_n:.0f} N, torn {a.torn_m:.3f} m"
    )
    return _csv(
        f"lanyard force, sim.scenarios.lanyard.arrest (code {code_version()}): drop_height_m "
        f"{a.drop_m:g}, mass_kg {a.mass_kg:g}, webbing k {calibrated_stiffness():.0f} N/m "
        f"(10.7 kN at 0.914 m, 77 kg), damping ratio {DAMPING_RATIO}; {absorber}; "
        f"peak {a.peak_force_n:.0f} N",
        a.rows,
    )
