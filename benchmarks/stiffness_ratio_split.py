"""Which connection a stiffness ratio acts through: each scenario's threshold with only the
bushings' Z stiffness and damping scaled (ids 6), only outer frame 1's roller contacts (ids 4),
and both (which is the stiffness ratio, thesis eq. 27 and 3.8).

    .venv/bin/python benchmarks/stiffness_ratio_split.py [--ratio 0.2]
        [--scenarios tilt,lateral,curb,pothole]

The ratio is applied through parameter overrides at SR 1, so the "both" row must equal the
scenario run at that stiffness ratio (a check on the split). The piston is re-adjusted to full
height in every case, as for a stiffness ratio.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from sim.params import LiftParams
from sim.scenarios import run_threshold


def cases(ratio: float) -> dict[str, dict[str, Any]]:
    d = LiftParams.default().to_dict()
    b, r = d["bushing"], d["contacts"]["4"]
    bushings = {
        "bushing.k_trans_N_per_m.z": ratio * b["k_trans_N_per_m"]["z"],
        "bushing.c_trans_N_s_per_m.z": ratio * b["c_trans_N_s_per_m"]["z"],
    }
    rollers = {
        "contacts.4.k_N_per_m_pow_e": ratio * r["k_N_per_m_pow_e"],
        "contacts.4.cmax_N_s_per_m": ratio * r["cmax_N_s_per_m"],
    }
    return {"SR 1": {}, "bushings only": bushings, "rollers only": rollers,
            "both": {**bushings, **rollers}}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ratio", type=float, default=0.2)
    ap.add_argument("--scenarios", default="tilt,lateral,curb,pothole")
    args = ap.parse_args()
    print(f"thresholds with the connections scaled by {args.ratio:g}, one at a time")
    print(f"{'scenario':8s} {'case':14s} {'threshold':>10s} {'unit':5s} {'from SR 1':>9s} "
          f"{'wall_s':>6s}")  # fmt: skip
    for scenario in args.scenarios.split(","):
        base = None
        for name, overrides in cases(args.ratio).items():
            started = time.perf_counter()
            r = run_threshold(
                {"scenario": scenario, "stiffness_ratio": 1.0, "options": {"overrides": overrides}}
            )
            base = r["threshold"] if base is None else base
            print(f"{scenario:8s} {name:14s} {r['threshold']:10.3f} {r['unit']:5s} "
                  f"{100 * (r['threshold'] / base - 1):+8.1f}% "
                  f"{time.perf_counter() - started:6.1f}", flush=True)  # fmt: skip
        direct = run_threshold({"scenario": scenario, "stiffness_ratio": args.ratio})
        print(f"{scenario:8s} {'SR ' + format(args.ratio, 'g'):14s} {direct['threshold']:10.3f} "
              f"{direct['unit']:5s} {100 * (direct['threshold'] / base - 1):+8.1f}%  "
              "(the stiffness ratio itself)")  # fmt: skip


if __name__ == "__main__":
    main()
