"""Real-time factor of the curb response at the chosen time step, on one core.

    .venv/bin/python benchmarks/realtime_factor.py [--dt 1e-3] [--seconds 8]

Prints simulated seconds per CPU second of the step loop alone (after settling; CPU time, so
other load on the machine does not distort it), and a breakdown: time in pybullet's
stepSimulation vs our Python force code.
"""

from __future__ import annotations

import argparse
import time

from sim.params import LiftParams
from sim.validation import build_test


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--seconds", type=float, default=8.0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    model = build_test("curb", LiftParams.default(), 0.29, args.dt)
    setup = time.perf_counter() - t0
    steps = int(args.seconds / args.dt)
    step_sim = model.raw.stepSimulation
    engine = 0.0

    def timed_step() -> None:
        nonlocal engine
        s = time.process_time()
        step_sim()
        engine += time.process_time() - s

    model.raw.stepSimulation = timed_step  # type: ignore[method-assign]
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        model.step()
    elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
    wall = cpu  # CPU time of this process: what one dedicated core gives, whatever else runs
    per_step = wall / steps * 1e6
    print(f"time step            {args.dt * 1e3:.3f} ms, {steps} steps, {args.seconds:.1f} s sim")
    print(f"assemble + settle    {setup:.2f} s wall")
    print(f"step loop            {cpu:.2f} s CPU ({elapsed:.2f} s wall), {per_step:.1f} us/step")
    print(f"  stepSimulation     {engine / steps * 1e6:.1f} us/step")
    print(f"  python forces      {(wall - engine) / steps * 1e6:.1f} us/step")
    print(f"real-time factor     {args.seconds / wall:.1f}  (goal >= 10)")


if __name__ == "__main__":
    main()
