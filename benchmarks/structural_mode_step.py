"""The structural mode's time-step error, and what it does to the fitted modal mass.

    .venv/bin/python benchmarks/structural_mode_step.py [--test curb]

The diagnosis fits the structural mode's modal mass 5-7 % high at every seed (session 11). This
script isolates the mode: on the nominal curb test (loads on, no sensor chain, no noise) it takes
the mode's own contribution, the response with the mode minus the response without it, at the
truth of structural mode seed 1 (35.38 kg, 3.099 Hz). It prints:

- the contribution's RMS (longitudinal) at 1, 0.5 and 0.25 ms, the generator's step, for the
  library's element (damping ratio 1.5 %) and the generator's (1.5 %, cubic stiffening, four
  substeps), and the first-order extrapolation to a zero step;
- the modal mass that a one-parameter fit (frequency held at the truth) finds on the 0.25 ms
  generator's contribution with the model at 1 ms, uncorrected, and with the diagnosis's
  correction (2 x the 0.5 ms model minus the 1 ms one, STEP_EXTRAPOLATION = 2);
- the same fit on the model's own 1 ms contribution, as a check of the fit (it must return the
  truth).

The element couples the oscillator to the platform explicitly: its force, computed at the
step's start, acts over the whole step. A lag of one step in a spring of stiffness k acts as a
damper of -k h, which at 1 ms is about two-thirds of the mode's own 1.5 % damping. So the
contribution converges at first order, and the generator at 0.25 ms is not converged either.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import minimize_scalar

from sim.loop import elements
from sim.loop.simulate import ResponseSimulator
from sim.params import LiftParams

TRUE_MASS_KG, TRUE_FREQUENCY_HZ = 35.38379336564692, 3.098930323216777  # structural mode seed 1
DAMPING_RATIO = 0.015  # the generator's (synth.py)
SAMPLE_HZ, DURATION_S = 200.0, 6.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--test", default="curb", choices=["curb", "pothole"])
    args = ap.parse_args()
    params = LiftParams.default().with_overrides({"loads_on": True})
    t_s = np.arange(0.0, DURATION_S, 1.0 / SAMPLE_HZ)
    sims: dict[float, ResponseSimulator] = {}
    started = time.perf_counter()

    def run(dt: float, mass_kg: float, generator: bool = False) -> np.ndarray:
        if dt not in sims:
            tol = 1e-7 if dt < 5e-4 else 1e-4  # as synth.py and the diagnosis settle
            sims[dt] = ResponseSimulator(args.test, params, 0.29, dt, DURATION_S + 0.1, tol)
        els = []
        if mass_kg > 0.0:
            cubic, sub = (200.0, 4) if generator else (0.0, 1)
            els = [elements.StructuralMode(mass_kg, TRUE_FREQUENCY_HZ, DAMPING_RATIO, cubic, sub)]
        out = sims[dt].run(els)
        a = out.accel_m_per_s2
        return np.column_stack([np.interp(t_s, out.t_s, a[:, i]) for i in range(3)])

    def rms_x(a: np.ndarray) -> float:
        return float(np.sqrt(np.mean(a[:, 0] ** 2)))

    without = {dt: run(dt, 0.0) for dt in (1e-3, 5e-4, 2.5e-4)}

    def contribution(dt: float, mass_kg: float, generator: bool = False) -> np.ndarray:
        return run(dt, mass_kg, generator) - without[dt]

    print("mode's contribution, RMS of the longitudinal specific force (m/s^2):")
    library = {dt: rms_x(contribution(dt, TRUE_MASS_KG)) for dt in (1e-3, 5e-4, 2.5e-4)}
    for dt, v in library.items():
        print(f"  library element   {dt * 1e3:5.2f} ms: {v:.4f}")
    print(f"  library element, extrapolated to 0 ms: {2 * library[5e-4] - library[1e-3]:.4f}")
    generator = contribution(2.5e-4, TRUE_MASS_KG, generator=True)
    print(f"  generator element  0.25 ms: {rms_x(generator):.4f}")

    def fitted_mass(model, target: np.ndarray) -> float:  # type: ignore[no-untyped-def]
        res = minimize_scalar(
            lambda m: float(np.sum((model(m) - target)[:, [0, 2]] ** 2)),
            bounds=(0.6 * TRUE_MASS_KG, 1.4 * TRUE_MASS_KG),
            method="bounded",
            options={"xatol": 0.01},
        )
        return float(res.x)

    def corrected(m: float) -> np.ndarray:
        return 2 * contribution(5e-4, m) - contribution(1e-3, m)

    print(f"\nmodal mass fitted (truth {TRUE_MASS_KG:.2f} kg, frequency held at the truth):")
    cases = (
        ("model 1 ms on the model's own 1 ms (check)", lambda m: contribution(1e-3, m),
         contribution(1e-3, TRUE_MASS_KG)),
        ("model 1 ms, uncorrected, on the generator", lambda m: contribution(1e-3, m), generator),
        ("model 2 x 0.5 ms - 1 ms (the diagnosis's) on the generator", corrected, generator),
    )  # fmt: skip
    for label, model, target in cases:
        m = fitted_mass(model, target)
        print(f"  {label:60s} {m:6.2f} kg ({100 * (m / TRUE_MASS_KG - 1):+.1f} %)")
    print(f"\nwall {time.perf_counter() - started:.0f} s")
    for sim in sims.values():
        sim.close()


if __name__ == "__main__":
    main()
