"""The curb scenario's threshold against the curb's height, which the thesis does not give
(issue 3, done-when 1's open curb items; docs/model.md, "Curb at SR 1").

    .venv/bin/python benchmarks/curb_height.py [--heights 0.08,0.09,0.10,0.11,0.12]
        [--ratios 0.2,1,10]

For each height, `scissorlift threshold curb --ratio R` with the scenario's `curb_height_m`
option, at each ratio, and the changes from SR 1. The estimate in use is 0.10 m, not tuned. The
question is whether another height would give the thesis's shape: unchanged below SR 1 (within
2 %), 1.60 m/s at SR 1 and 1.72 at SR 10.
"""

from __future__ import annotations

import argparse
import time

from sim.scenarios import run_threshold
from sim.scenarios.curb import CURB_HEIGHT_M


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--heights", default="0.08,0.09,0.10,0.11,0.12")
    ap.add_argument("--ratios", default="0.2,1,10")
    args = ap.parse_args()
    ratios = [float(r) for r in args.ratios.split(",")]
    print(f"curb threshold, m/s; the estimate in use: {CURB_HEIGHT_M:g} m; thesis: 1.60 at "
          "SR 1, 1.72 at SR 10, SR 0.2 within 2 % of SR 1")  # fmt: skip
    print(f"{'height_m':>8s} " + " ".join(f"{'SR ' + format(r, 'g'):>8s}" for r in ratios)
          + "  change from SR 1 (%)   sims  wall_s")  # fmt: skip
    for h in (float(x) for x in args.heights.split(",")):
        started = time.perf_counter()
        results = [
            run_threshold(
                {"scenario": "curb", "stiffness_ratio": r, "options": {"curb_height_m": h}}
            )
            for r in ratios
        ]
        v = [res["threshold"] for res in results]
        one = v[ratios.index(1.0)] if 1.0 in ratios else float("nan")
        changes = " ".join(f"{100 * (x / one - 1):+5.1f}" for x in v)
        sims = sum(res["simulations"] for res in results)
        print(f"{h:8.3f} " + " ".join(f"{x:8.3f}" for x in v)
              + f"  {changes:20s} {sims:5d} {time.perf_counter() - started:7.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
