"""Where one diagnosis spends its time: a cProfile of `diagnose_response` on one synthetic curb
record, summed by stage, and how many settled simulators it built against how many distinct
parameter sets it asked for.

    .venv/bin/python benchmarks/diagnosis_cost.py [--effect clearance,coulomb_friction]
        [--seed 4] [--duration 6] [--dataset DIR/curb.json]

The default is the suite's longest test (test_diagnosis_two_effects.py). cProfile slows the
Python-side code, so the stage figures are shares, not wall times; the second line is the wall
time under the profiler. Session 16, the two-effect record (seed 4, 6 s): before the Butterworth
designs were cached, 699 s under the profiler, of which stepSimulation 312 s, settles 226 s, the
filter design 47 s; after, 576 s: stepSimulation 278 s (48 %), settles 201 s (35 %: 166
simulators built for 133 distinct parameter sets, 205 tilt-stiffness probes 84 s), time-step
corrections 104 s, the alignment's shift search 38 s, the filter design 0.1 s (90 designs).
Session 17: the cache keeps the most recently used simulators (it dropped the oldest-built),
the corrections' finer steps have caches of their own, and a measured tilt stiffness outlives
its simulator; clearance seed 7 (5 s) then built 79 + 8 simulators, not 80 + 13, and probed 34
tilt stiffnesses, not 43, for the same report. The two-effect record on session 17's VM (a third
slower): 846 s under the profiler; at the 1 ms step 381 asked for, 133 distinct, 147 built (166
before); at 0.5 and 0.25 ms 5 + 3 built for 11 + 7 asked; stepSimulation 47 %, settles 29 %
(tilt probes 11 %), time-step corrections 14 %.
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

from sim.loop import simulate
from sim.loop.dataset import load_dataset
from sim.loop.diagnose import diagnose_response
from sim.loop.synth import synthesize

# stage -> (file suffix, function name) whose cumulative time is the stage's
STAGES = {
    "pybullet stepSimulation": ("~", "<built-in method pybullet.stepSimulation>"),
    "model.step (all of a step)": ("sim/model.py", "step"),
    "settles (assembly, test set-up, probes)": ("sim/assembly.py", "settle"),
    "simulators built (build_test)": ("sim/validation.py", "build_test"),
    "tilt-stiffness probes": ("sim/loop/simulate.py", "tilt_stiffness"),
    "response replays": ("sim/loop/simulate.py", "run"),
    "time-step corrections": ("sim/loop/diagnose.py", "step_correction"),
    "trigger alignment's shift search": ("sim/loop/diagnose.py", "cost"),
    "low-pass filtering": ("sim/loop/residual.py", "lowpass"),
    "Butterworth design (scipy.signal.butter)": ("_filter_design.py", "butter"),
    "least squares (scipy)": ("least_squares.py", "least_squares"),
}


def cumulative(stats: pstats.Stats, suffix: str, name: str) -> tuple[float, int]:
    total, calls = 0.0, 0
    for (path, _line, func), (_cc, nc, _tt, ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        if func == name and path.endswith(suffix):
            total, calls = total + ct, calls + nc
    return total, calls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--effect", default="clearance,coulomb_friction")
    ap.add_argument("--seed", type=int, default=4)
    ap.add_argument("--duration", type=float, default=6.0)
    ap.add_argument("--dataset", type=Path, help="an existing dataset instead of a synthesis")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        path = args.dataset
        if path is None:
            path = synthesize("curb", args.effect, args.seed, Path(tmp), duration_s=args.duration)
        dataset = load_dataset(path)

        # by time step (the fit's and the corrections' finer ones), then parameter hash
        Counts = collections.defaultdict[float, collections.Counter[str]]
        requested: Counts = collections.defaultdict(collections.Counter)
        built: Counts = collections.defaultdict(collections.Counter)
        get = simulate.SimulatorCache.get

        def counting_get(self: simulate.SimulatorCache, params):  # type: ignore[no-untyped-def]
            requested[self.dt][params.hash] += 1
            if params.hash not in self._sims:
                built[self.dt][params.hash] += 1
            return get(self, params)

        simulate.SimulatorCache.get = counting_get  # type: ignore[method-assign]
        profiler = cProfile.Profile()
        started = time.perf_counter()
        profiler.enable()
        report = diagnose_response(dataset)
        profiler.disable()
        wall_s = time.perf_counter() - started
        simulate.SimulatorCache.get = get  # type: ignore[method-assign]

    stats = pstats.Stats(profiler)
    print(f"dataset {path}: verdict {report['verdict']}, selected "
          f"{[s['effect'] for s in report['selected']]}")  # fmt: skip
    print(f"wall under the profiler {wall_s:.1f} s, simulations "
          f"{report['after']['metrics'].get('simulations')}")  # fmt: skip
    for dt in sorted(requested, reverse=True):
        asked, made = requested[dt], built[dt]
        print(f"settled simulators at {dt:g} s: {sum(asked.values())} asked for, {len(asked)} "
              f"distinct parameter sets, {sum(made.values())} built "
              f"({sum(made.values()) - len(made)} rebuilt after eviction)")  # fmt: skip
    print(f"{'stage':44s} {'cum s':>8s} {'share':>6s} {'calls':>9s}")
    for stage, (suffix, name) in STAGES.items():
        ct, calls = cumulative(stats, suffix, name)
        print(f"{stage:44s} {ct:8.1f} {ct / wall_s:6.1%} {calls:9d}")


if __name__ == "__main__":
    main()
