"""Real-time factor of the curb response at the chosen time step, on one core.

    .venv/bin/python benchmarks/realtime_factor.py [--dt 1e-3] [--seconds 8] [--test pothole]
    .venv/bin/python benchmarks/realtime_factor.py --python    # the force elements in Python
    .venv/bin/python benchmarks/realtime_factor.py --profile     # where the us/step go
    .venv/bin/python benchmarks/realtime_factor.py --cprofile    # cProfile of the step loop

The step loop's force elements run in C (sim/_kernel.c) when it is built, else in Python; the
two give the same bits (tests/sim/test_kernel.py). `--python` measures the Python path (it sets
SCISSORLIFT_PURE_PYTHON=1), for the comparison.

Prints simulated seconds per CPU second of the step loop alone (after settling; CPU time, so
other load on the machine does not distort it), and a breakdown: time in pybullet's
stepSimulation vs our Python force code.

`--profile` times each part of `LiftModel.step` separately (every pybullet call of the step
loop and each force-element helper, wrapped with a perf_counter timer) and prints us/step per
part; "rest of step()" is what step() does between them. The timers add a little to each part
(the calibrated cost of one empty timed call is printed), so the sum exceeds the plain run.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time
from collections.abc import Callable
from typing import Any

from sim.model import LiftModel, kernel_available
from sim.params import LiftParams
from sim.validation import build_test

# LiftModel.step's helpers and the pybullet calls it makes (model.raw), timed by --profile
HELPERS = (
    "_base_state",
    "_link_states",
    "_wheels",
    "_bushings",
    "_rollers_on_base",
    "_rollers_on_platform",
    "_stowed_stop",
    "_ppd",
)


def build(args: argparse.Namespace) -> tuple[LiftModel, float]:
    t0 = time.perf_counter()
    model = build_test(args.test, LiftParams.default(), 0.29, args.dt)
    return model, time.perf_counter() - t0


class Timers:
    """Inclusive perf_counter time per name, and the time spent in timed calls made directly
    from step() (not nested in another timed call), so the rest of step() is the difference."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = {}
        self.top_level = 0.0
        self.depth = 0

    def wrap(self, fn: Callable[..., Any], name: str) -> Callable[..., Any]:
        clock, totals = time.perf_counter, self.totals
        totals[name] = 0.0

        def timed(*a: Any, **kw: Any) -> Any:
            self.depth += 1
            s = clock()
            out = fn(*a, **kw)
            dt = clock() - s
            self.depth -= 1
            totals[name] += dt
            if self.depth == 1:  # called by step() itself
                self.top_level += dt
            return out

        return timed


def profile(model: LiftModel, steps: int) -> None:
    """us/step of each part of step(): every pybullet call and each force-element helper."""
    timers = Timers()
    for name in [n for n in vars(model.raw) if n != "client"]:
        setattr(model.raw, name, timers.wrap(getattr(model.raw, name), "pybullet " + name))
    for name in HELPERS:
        if hasattr(model, name):
            setattr(model, name, timers.wrap(getattr(model, name), name))
    if model._kernel is not None:  # the C kernel's one call per step, through a timed proxy
        kernel = model._kernel

        class Proxy:
            forces = staticmethod(timers.wrap(kernel.forces, "C kernel forces()"))
            set_ppd = staticmethod(kernel.set_ppd)

        model._kernel = Proxy()  # type: ignore[assignment]
    step = timers.wrap(model.step, "step()")
    for _ in range(steps):
        step()
    totals = timers.totals
    total = totals.pop("step()")
    engine = totals["pybullet stepSimulation"]
    probe = Timers()
    empty = probe.wrap(lambda: None, "empty")
    for _ in range(100_000):
        empty()
    us = 1e6 / steps
    print(f"profile of step() over {steps} steps, us/step (perf_counter, timers included)")
    for name, t in sorted(totals.items(), key=lambda kv: -kv[1]):
        if t == 0.0:
            continue  # a helper the C kernel replaced
        print(f"  {name:40s} {t * us:7.1f}")
    print(f"  {'rest of step()':40s} {(total - timers.top_level) * us:7.1f}")
    print(f"  {'step() total':40s} {total * us:7.1f}")
    print(f"  {'python: total - stepSimulation':40s} {(total - engine) * us:7.1f}")
    print(f"one empty timed call {probe.totals['empty'] / 100_000 * 1e6:.2f} us")
    print("(times are inclusive: _base_state and _link_states contain their pybullet calls)")


def machine_reference_ms() -> float:
    """CPU ms for 10^6 iterations of a plain Python float loop: a yardstick to compare the
    real-time factor across machines (the VM of one session ran this loop 2.5-3x slower than
    another's, and every figure of this benchmark with it)."""
    c0 = time.process_time()
    acc = 0.0
    for i in range(1_000_000):
        acc += i * 1e-6
    return (time.process_time() - c0) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--test", choices=("curb", "pothole"), default="curb")
    ap.add_argument("--profile", action="store_true", help="time each part of step()")
    ap.add_argument("--cprofile", action="store_true", help="cProfile the step loop")
    ap.add_argument("--python", action="store_true", help="force elements in Python, not C")
    args = ap.parse_args()
    if args.python:
        os.environ["SCISSORLIFT_PURE_PYTHON"] = "1"
    path = "C (sim/_kernel.c)" if kernel_available() else "Python"
    if not args.python and not kernel_available():
        path += " -- the C kernel is not built: `pip install -e .` builds it"
    print(f"force elements       {path}")
    model, setup = build(args)
    steps = int(args.seconds / args.dt)
    if args.profile:
        profile(model, steps)
        return
    if args.cprofile:
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(steps):
            model.step()
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
        return
    step_sim = model.raw.stepSimulation
    engine = 0.0

    def timed_step(*args: Any) -> None:
        nonlocal engine
        s = time.process_time()
        step_sim(*args)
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
    print(f"  the rest (forces)  {(wall - engine) / steps * 1e6:.1f} us/step")
    print(f"real-time factor     {args.seconds / wall:.1f}  (goal >= 10)")
    print(f"machine reference    {machine_reference_ms():.0f} ms CPU per 1e6 Python float adds")


if __name__ == "__main__":
    main()
