"""Benchmark: `scissorlift reproduce` over the six stiffness ratios with 1 and 2 processes.

Prints the wall time of each, the simulations each threshold took per scenario, the simulated
seconds and the real-time factor (simulated seconds per wall second of one process), and the
table of thresholds against the thesis. Goal (issue 3): the whole reproduction in under 10 minutes
on 2 cores.

    .venv/bin/python benchmarks/reproduce.py [--jobs 1,2] [--resolution normal] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections import defaultdict

RATIOS = "0.2,0.5,1,2,5,10"


def run(jobs: int, resolution: str) -> tuple[float, dict]:
    exe = os.path.join(os.path.dirname(sys.executable), "scissorlift")
    cmd = [exe, "reproduce", "--ratios", RATIOS, "--jobs", str(jobs), "--json"]
    cmd += ["--resolution", resolution]
    start = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return time.perf_counter() - start, json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", default="1,2")
    parser.add_argument("--resolution", default="normal")
    parser.add_argument("--json", dest="json_out", default=None)
    args = parser.parse_args()
    walls: dict[int, float] = {}
    report: dict = {}
    for jobs in (int(j) for j in args.jobs.split(",")):
        wall, report = run(jobs, args.resolution)
        walls[jobs] = wall
        print(f"reproduce, 6 ratios, {jobs} process(es): {wall:7.1f} s wall")
    if len(walls) > 1 and 1 in walls:
        for jobs, wall in walls.items():
            if jobs != 1:
                print(f"speed-up with {jobs} processes: {walls[1] / wall:.2f}")
    rows = report["rows"]
    sims: dict[str, list[int]] = defaultdict(list)
    simulated = wall_sum = 0.0

    def name(r: dict) -> str:  # the lateral force is read twice: ramp, and held step
        return r["scenario"] + (" step" if r.get("push") == "step" else "")

    for r in rows:
        sims[name(r)].append(r["simulations"])
        simulated += r["details"].get("simulated_s", 0.0)
        wall_sum += r["wall_s"]
    print("simulations per threshold:")
    for scenario, counts in sims.items():
        mean = sum(counts) / len(counts)
        print(f"  {scenario:12s} min {min(counts):2d}  max {max(counts):2d}  mean {mean:.1f}")
    print(f"simulated {simulated:.0f} s in {wall_sum:.0f} s of process time: "
          f"real-time factor {simulated / wall_sum:.1f} (last run, settling included)")  # fmt: skip
    print(f"{'scenario':16s} {'SR':>5s} {'ours':>10s} {'thesis':>8s} {'ISO rigid':>10s}")
    for r in rows:
        label = name(r) + (f" {r['drop_height_m']}" if r.get("drop_height_m") else "")
        thesis = "-" if r["thesis"] is None else f"{r['thesis']:g}"
        ours = "-" if r["threshold"] is None else f"{r['threshold']:.4g}"
        print(f"{label:16s} {r['stiffness_ratio']:5g} {ours:>10s} {thesis:>8s} "
              f"{r['iso16368_rigid']:10.4g} {r['unit']}")  # fmt: skip
    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump({"walls_s": walls, "report": report}, fh, indent=1)


if __name__ == "__main__":
    main()
