"""Fall arrest with an energy-absorbing lanyard: rear-wheel lift at six stiffness ratios.

    .venv/bin/python benchmarks/fall_arrest_absorber.py [--forces 4000,6000,8000]
        [--drops 1.83,3.35] [--ratios 0.2,0.5,1,2,5,10] [--jobs 2]

The shipped histories (sim/data/fall_arrest_*.csv) are the elastic lanyard calibrated on the one
public peak (10.7 kN for 77 kg dropped 0.914 m); they peak at 15.0 and 20.2 kN, above the 13.4 kN
load cell the thesis's tests used (3.2), and the thesis says those tests used energy-absorbing
lanyards. This prints what an absorber deploying at each force does instead (the fall arrest's
absorber_force_n option, sim.scenarios.lanyard.arrest): the rear-wheel lift, mm, and whether the
lift tipped, with the elastic lanyard's row for comparison. Session 15: at 4 / 6 / 8 kN every
curve peaks at SR 0.5-1 and falls on both sides, so the thesis's "grows sharply as SR decreases"
is not what a 0.1-0.2 s absorber pulse gives this model; the elastic pulse gives it for the
1.83 m drop.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor

from sim.scenarios import lanyard, run_threshold


def lift_mm(ratio: float, drop_m: float, deploy_force_n: float) -> tuple[float, bool]:
    options: dict = {"drop_height_m": drop_m}
    if math.isfinite(deploy_force_n):
        options["absorber_force_n"] = deploy_force_n
    r = run_threshold({"scenario": "fall-arrest", "stiffness_ratio": ratio, "options": options})
    return r["threshold"], r["details"]["tipped"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--forces", default="4000,6000,8000")
    ap.add_argument("--drops", default="1.83,3.35")
    ap.add_argument("--ratios", default="0.2,0.5,1,2,5,10")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    ratios = [float(r) for r in args.ratios.split(",")]
    forces = [float(f) for f in args.forces.split(",")] + [math.inf]
    drops = [float(d) for d in args.drops.split(",")]
    cases = [(r, d, f) for d in drops for f in forces for r in ratios]
    with ProcessPoolExecutor(args.jobs) as pool:
        out = list(pool.map(lift_mm, *zip(*cases, strict=True)))
    torn = {(d, f): lanyard.arrest(d, f).torn_m for d in drops for f in forces}
    print("rear-wheel lift, mm (T: tipped); absorber deployment force, N (inf: elastic)")
    print(f"{'drop m':>7} {'absorber N':>10} {'torn m':>7} " + "".join(f"{r:>8g}" for r in ratios))
    for d in drops:
        for f in forces:
            rows = [o for (r, dd, ff), o in zip(cases, out, strict=True) if dd == d and ff == f]
            cells = "".join(f"{m:7.1f}{'T' if t else ' '}" for m, t in rows)
            print(f"{d:>7g} {f:>10g} {torn[(d, f)]:>7.3f} " + cells)


if __name__ == "__main__":
    main()
