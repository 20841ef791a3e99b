"""An effect's own time-step error and law difference, and what each does to its fitted size.

    .venv/bin/python benchmarks/effect_step.py [--effect structural_mode,trapped_air] [--test curb]

The diagnosis fits two effects with a bias larger than their intervals (sessions 11 and 12): the
structural mode's modal mass 5-7 % high at every seed, and trapped air's softening 0.1-0.3 %
low. This script isolates the effect from the rest of the diagnosis. On the nominal test (loads
on, no sensor chain, no noise, no recalibration) it takes the effect's own contribution, the
response with the effect minus the response without it at the same step, at the truth of one
synthetic seed, and prints:

- the contribution's RMS (longitudinal specific force) at 1, 0.5 and 0.25 ms (the generator's
  step) for the library's element, its first-order extrapolation to a zero step, and the
  generator's element at 0.25 ms;
- the size that a one-parameter fit finds (the structural mode's frequency held at the truth):
  the 1 ms model on its own 1 ms contribution (a check: it must return the truth); on the
  generator's contribution, the 1 ms model uncorrected, with the diagnosis's step correction
  (2 x the 0.5 ms model minus the 1 ms one, STEP_EXTRAPOLATION = 2), and the 0.5 ms model as
  it is (a correction that assumed a high order of convergence, factor 1); the corrected
  model on the library element at 0.25 ms (the step alone); and the library at 0.25 ms on the
  generator at 0.25 ms (the law alone).

What the structural mode shows: its element couples the oscillator to the platform explicitly
(the force computed at a step's start acts over the whole step; a one-step lag in a spring k
acts as a damper -k h, at 1 ms about two-thirds of the mode's 1.5 % damping), so the
contribution converges at first order and the generator at 0.25 ms is not converged either.
Session 12: RMS 0.4694 / 0.4568 / 0.4502 m/s^2 at 1 / 0.5 / 0.25 ms (0.4441 extrapolated); the
corrected model fits the modal mass +2.2 % on the generator, +2.2 % on the library at 0.25 ms
(so the step, not the law: the law alone +0.02 %), the uncorrected 1 ms model -7.9 %, the
0.5 ms model as it is -2.9 %: the two corrections bracket the truth.

What trapped air shows: its contribution converges faster than first order (0.1256 / 0.1232 /
0.1228: differences 0.0024 then 0.0004), so the correction's first-order factor, measured on the
stiffness ratio, over-corrects it (0.1207 extrapolated). In isolation that fits the softening
+0.37 % (step) and +0.44 % (step and law; the law alone +0.07 %), the 0.5 ms model as it is
+0.19 %, the uncorrected model -0.09 %. The diagnosis fits it 0.1-0.3 % low, so its bias is
not the isolated effect's: it comes through the recalibration. With the diagnosis's correction
aimed at the generator's 0.25 ms (factor 1.5), its misses come inside (docs/loop.md, session 12).
Common to both: one extrapolation factor for every effect, though each converges at its own
order.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from sim.loop import elements
from sim.loop.simulate import ResponseSimulator
from sim.loop.synth import GENERATOR_SETTLE_KE_TOL_J, GENERATOR_TIME_STEP_S, _generator_elements
from sim.params import LiftParams

SAMPLE_HZ, DURATION_S = 200.0, 6.0
STEPS_S = (1e-3, 5e-4, GENERATOR_TIME_STEP_S)


@dataclass(frozen=True)
class Case:
    parameter: str
    truth: float  # the synthetic seed's true value
    seed: str
    library: Callable[[float], elements.Element]
    generator_values: Callable[[float], dict[str, float]]  # synth.py builds its element from them
    bounds: tuple[float, float]
    xatol: float


MODE_HZ = 3.098930323216777  # structural mode seed 1's frequency
CASES = {
    "structural_mode": Case(
        "modal_mass_kg",
        35.38379336564692,
        "structural mode seed 1",
        lambda m: elements.StructuralMode(m, MODE_HZ, 0.015),  # the generator's damping ratio
        lambda m: {"modal_mass_kg": m, "frequency_hz": MODE_HZ},
        (20.0, 50.0),
        0.01,
    ),
    "trapped_air": Case(
        "softening",
        0.45716,
        "trapped air seed 5",
        lambda s: elements.TrappedAir(softening=s),
        lambda s: {"softening": s},
        (0.40, 0.52),
        2e-6,
    ),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--effect", default="structural_mode,trapped_air")
    ap.add_argument("--test", default="curb", choices=["curb", "pothole"])
    args = ap.parse_args()
    params = LiftParams.default().with_overrides({"loads_on": True})
    t_s = np.arange(0.0, DURATION_S, 1.0 / SAMPLE_HZ)
    sims: dict[float, ResponseSimulator] = {}
    started = time.perf_counter()

    def simulator(dt: float) -> ResponseSimulator:
        if dt not in sims:  # settled as synth.py settles the generator, else as the diagnosis
            extra = (GENERATOR_SETTLE_KE_TOL_J,) if dt == GENERATOR_TIME_STEP_S else ()
            sims[dt] = ResponseSimulator(args.test, params, 0.29, dt, DURATION_S + 0.1, *extra)
        return sims[dt]

    def run(dt: float, els: list[elements.Element]) -> np.ndarray:
        out = simulator(dt).run(els)
        a = out.accel_m_per_s2
        return np.column_stack([np.interp(t_s, out.t_s, a[:, i]) for i in range(3)])

    without = {dt: run(dt, []) for dt in STEPS_S}
    gen_dt = GENERATOR_TIME_STEP_S

    def rms_x(a: np.ndarray) -> float:
        return float(np.sqrt(np.mean(a[:, 0] ** 2)))

    for name in args.effect.split(","):
        case = CASES[name]

        def library(dt: float, value: float, case: Case = case) -> np.ndarray:
            return run(dt, [case.library(value)]) - without[dt]

        def corrected(value: float) -> np.ndarray:
            return 2 * library(5e-4, value) - library(1e-3, value)

        gen_els = _generator_elements(name, case.generator_values(case.truth), simulator(gen_dt))
        generator = run(gen_dt, gen_els) - without[gen_dt]
        print(f"\n{name} ({case.seed}: {case.parameter} = {case.truth:.5g})")
        print("  contribution, RMS of the longitudinal specific force (m/s^2):")
        rms = {dt: rms_x(library(dt, case.truth)) for dt in STEPS_S}
        for dt, r in rms.items():
            print(f"    library element   {dt * 1e3:4.2f} ms: {r:.4f}")
        print(f"    library, extrapolated to 0 ms: {2 * rms[5e-4] - rms[1e-3]:.4f}")
        print(f"    generator element 0.25 ms: {rms_x(generator):.4f}")

        def fitted(
            model: Callable[[float], np.ndarray], target: np.ndarray, c: Case = case
        ) -> float:
            res = minimize_scalar(
                lambda v: float(np.sum((model(v) - target)[:, [0, 2]] ** 2)),
                bounds=c.bounds,
                method="bounded",
                options={"xatol": c.xatol},
            )
            return float(res.x)

        fits = (
            ("1 ms model on its own 1 ms (check)",
             lambda v: library(1e-3, v), library(1e-3, case.truth)),
            ("1 ms model, uncorrected, on the generator", lambda v: library(1e-3, v), generator),
            ("corrected model (the diagnosis's) on the generator", corrected, generator),
            ("0.5 ms model, as it is (correction factor 1), on the generator",
             lambda v: library(5e-4, v), generator),
            ("corrected model on the library at 0.25 ms (step alone)",
             corrected, library(gen_dt, case.truth)),
            ("library at 0.25 ms on the generator (law alone)",
             lambda v: library(gen_dt, v), generator),
        )  # fmt: skip
        print(f"  {case.parameter} fitted (truth {case.truth:.5g}):")
        for label, model, target in fits:
            found = fitted(model, target)
            print(f"    {label:64s} {found:9.5g} ({100 * (found / case.truth - 1):+.3f} %)")
    print(f"\nwall {time.perf_counter() - started:.0f} s")
    for sim in sims.values():
        sim.close()


if __name__ == "__main__":
    main()
