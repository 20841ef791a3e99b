"""Issue 3, done-when 4 for every scenario: each threshold at the time step and at half of it.

    .venv/bin/python benchmarks/time_step_halving.py [--ratios 0.2,1,10] [--dt 1e-3] [--jobs 2]

The tests assert it for tilt and curb at SR 1 (tests/sim/test_scenarios.py); this prints all
five scenarios (fall arrest at both drops) at each ratio: the threshold at dt and dt/2, the
change, and the allowance, twice the scenario's resolution or 1 % of the threshold, whichever is
larger (fall arrest has no search and no resolution: 1 %). A row that moves more is marked FAIL.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from sim.scenarios import run_threshold

RESOLUTION = {"tilt": 0.01, "lateral": 1.0, "curb": 0.005, "pothole": 0.1, "fall-arrest": 0.0}
CASES = [
    ("tilt", {}),
    ("lateral", {}),
    ("curb", {}),
    ("pothole", {}),
    ("fall-arrest", {"drop_height_m": 1.83}),
    ("fall-arrest", {"drop_height_m": 3.35}),
]


def one(scenario: str, ratio: float, dt: float, options: dict[str, Any]) -> tuple[Any, int]:
    r = run_threshold(
        {"scenario": scenario, "stiffness_ratio": ratio, "options": {**options, "time_step_s": dt}}
    )
    return r["threshold"], r["simulations"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ratios", default="0.2,1,10")
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    ratios = [float(r) for r in args.ratios.split(",")]
    jobs = [(s, r, dt, o) for s, o in CASES for r in ratios for dt in (args.dt, args.dt / 2)]
    with ProcessPoolExecutor(args.jobs) as pool:
        out = list(pool.map(one, *zip(*jobs, strict=True)))
    got = {(s, str(o), r, dt): v for (s, r, dt, o), v in zip(jobs, out, strict=True)}
    print(f"threshold at dt = {args.dt:g} s and dt/2; allowance max(2 x resolution, 1 %)")
    print(f"{'scenario':<22}{'SR':>5}{'dt':>11}{'dt/2':>11}{'change':>9}{'allowed':>9}  sims")
    failed = 0
    for s, o in CASES:
        label = s + (f" {o['drop_height_m']} m" if o else "")
        for r in ratios:
            (a, na), (b, nb) = got[(s, str(o), r, args.dt)], got[(s, str(o), r, args.dt / 2)]
            change = abs(b - a)
            allowed = max(2 * RESOLUTION[s], 0.01 * abs(a))
            ok = change < allowed
            failed += not ok
            print(
                f"{label:<22}{r:>5g}{a:>11.3f}{b:>11.3f}{change:>9.3f}{allowed:>9.3f}"
                f"  {na}/{nb}{'' if ok else '  FAIL'}"
            )
    print(f"{failed} of {len(CASES) * len(ratios)} rows outside the allowance")


if __name__ == "__main__":
    main()
