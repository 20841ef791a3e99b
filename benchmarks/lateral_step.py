"""The lateral force applied at once and held (sim.scenarios.lateral, push=step) against the
slow ramp and the thesis, with the two checks behind docs/model.md's "Lateral force":

    .venv/bin/python benchmarks/lateral_step.py [--ratios 0.2,0.5,1,2,5,10] [--jobs 2]
        [--friction-probe 0.2,1,10] [--half-step 1]

1. Over the ratios: the held-step threshold (the scenario, normal resolution), the slow ramp's
   lift-off, their ratio, and the thesis's value (session 21: 389.0 / 479.8 / 524.8 / 554.4 /
   577.2 / 586.7 N; ramp 561 / 635 / 662 / 677 / 686 / 690; thesis 416 / 518 / 574 at 0.2 / 1 /
   10).
2. Half the time step at the --half-step ratios (session 21: 524.81 -> 525.09 N at SR 1).
3. The held step on the road's own friction (Table 5: 0.04 / 0.03) instead of held tyres. The
   lift then slides, so the tipping line is taken through the low-side wheels where they are at
   each check, not where they started (the scenario's fixed line would read a slide as a tip).
   Printed with how far the lift slid in the first run that tipped. Session 21: 498 / 710 /
   808 N at SR 0.2 / 1 / 10, sliding 0.1-2 m; the same probe with the tyres held read 524.4 N
   at SR 1.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from sim.scenarios import run_threshold
from sim.scenarios.common import Options, TippingAxis
from sim.scenarios.lateral import STEP_DURATION_S, StepPushRig
from sim.search import Evaluation, find_threshold

THESIS_N = {0.2: 416.0, 1.0: 518.0, 10.0: 574.0}


def scenario(ratio: float, push: str, time_step_s: float = 1e-3) -> dict[str, Any]:
    options = {"push": push, "time_step_s": time_step_s}
    return run_threshold({"scenario": "lateral", "stiffness_ratio": ratio, "options": options})


def on_road_friction(ratio: float, held: bool = False) -> tuple[float, float, int]:
    """(threshold N, sideways slide of the first tipping run m, simulations): the held step with
    a tipping line through the low-side (-Y) wheels as they are at each check."""
    rig = StepPushRig(Options.from_spec({"stiffness_ratio": ratio}), held_tyres=held)
    model, weight = rig.model, rig.weight_n

    def axis() -> TippingAxis:
        wheels = model.wheel_points()
        front, rear = wheels[1], wheels[3]  # the -Y wheels
        dx, dy = front[0] - rear[0], front[1] - rear[1]
        n = math.hypot(dx, dy)
        mid = ((front[0] + rear[0]) / 2, (front[1] + rear[1]) / 2, 0.0)
        return TippingAxis(mid, (dx / n, dy / n, 0.0), (-dy / n, dx / n, 0.0))

    def simulate(force_n: float) -> Evaluation:
        model.restore(rig.snap)
        rig.state["force"] = force_n
        y0 = model.wheel_points()[1][1]
        start = least = axis().height_margin_m(model.centre_of_gravity())
        t_least = model.t
        for i in range(1, int(STEP_DURATION_S / model.dt) + 1):
            model.step()
            if i % 5:
                continue
            m = axis().height_margin_m(model.centre_of_gravity())
            if m < 0.0:
                slid = model.wheel_points()[1][1] - y0
                return Evaluation(force_n, -model.kinetic_energy() / weight, True, {"slid": slid})
            if m < least:
                least, t_least = m, model.t
            if model.t - t_least > 0.5 and m > least + 0.5 * (start - least):
                break
        return Evaluation(force_n, least, False)

    found = find_threshold(simulate, 450.0, 650.0, 2.0, 50.0, 3000.0)
    tipped = [e for e in found.evaluations if e.tipped]
    first = min(tipped, key=lambda e: e.x)
    model.close()
    return found.threshold, abs(first.details["slid"]), found.simulations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratios", default="0.2,0.5,1,2,5,10")
    parser.add_argument("--half-step", default="1")
    parser.add_argument("--friction-probe", default="0.2,1,10")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    ratios = [float(r) for r in args.ratios.split(",") if r]
    halves = [float(r) for r in args.half_step.split(",") if r]
    probes = [float(r) for r in args.friction_probe.split(",") if r]
    with ProcessPoolExecutor(args.jobs) as pool:
        steps = list(pool.map(scenario, ratios, ["step"] * len(ratios)))
        ramps = list(pool.map(scenario, ratios, ["ramp"] * len(ratios)))
        fine = list(pool.map(scenario, halves, ["step"] * len(halves), [5e-4] * len(halves)))
        slides = list(pool.map(on_road_friction, probes))
    print("lateral force, N (tyres held): held step, slow ramp, step/ramp, thesis, step off it")
    for ratio, step, ramp in zip(ratios, steps, ramps, strict=True):
        thesis = THESIS_N.get(ratio)
        off = f"{100 * (step['threshold'] / thesis - 1):+6.1f} %" if thesis else ""
        print(
            f"  SR {ratio:5g}: {step['threshold']:7.2f}  {ramp['threshold']:7.2f}  "
            f"{step['threshold'] / ramp['threshold']:.3f}  {thesis or '-':>5}  {off}"
            f"   ({step['simulations']} simulations, {step['wall_s']:.1f} s)"
        )
    by_ratio = dict(zip(ratios, steps, strict=True))
    for ratio, half in zip(halves, fine, strict=True):
        full = (by_ratio.get(ratio) or scenario(ratio, "step"))["threshold"]
        print(f"half the time step, SR {ratio:g}: {full:.2f} -> {half['threshold']:.2f} N")
    print("held step on the road's own friction (0.04 / 0.03), tipping line following the wheels:")
    for ratio, (force, slid, sims) in zip(probes, slides, strict=True):
        print(f"  SR {ratio:5g}: {force:7.1f} N (first run to tip slid {slid:.2f} m; {sims} runs)")


if __name__ == "__main__":
    main()
