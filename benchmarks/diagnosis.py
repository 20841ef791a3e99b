"""Benchmark of the measured-data loop on synthetic curb data (issue 6, done-when 1-3 and 5).

    nice -n 10 .venv/bin/python benchmarks/diagnosis.py [--seeds 10] [--sizes 0.5,1.0]
        [--cases all|clearance,none,...] [--log results.jsonl] [--workdir DIR]

For every case (each library effect at its realistic size, `none`, a 7 % stiffness error, an
effect outside the library, two effects at once) and seed: synthesize a dataset, diagnose it,
compare with truth.json. Prints the confusion matrix (true effect x effect ranked first and
effect selected), detection rate against effect size, truth-in-interval and held-out rates, and
the wall time of one diagnosis. Every finished case is appended to the log (JSON lines), and a
rerun skips cases already logged, so a long run can be stopped and resumed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import sim.loop.diagnose as diagnose_module
from sim.loop.dataset import load_dataset
from sim.loop.diagnose import diagnose_response
from sim.loop.effects import EFFECT_NAMES
from sim.loop.synth import synthesize

SPECIAL = {
    "none": {"effect": "none"},
    "stiffness_7pct": {"effect": "none", "stiffness_error": 0.07},
    "time_delay": {"effect": "time_delay"},
    "clearance+coulomb_friction": {"effect": "clearance,coulomb_friction"},
}


def truth_inside(report: dict[str, Any], truth: dict[str, Any]) -> bool | None:
    """True parameters of the (first) true effect inside the selected effect's intervals."""
    if not truth["effects"]:
        return None
    true = truth["effects"][0]
    match = [s for s in report["selected"] if s["effect"] == true["effect"]]
    if not match:
        return False
    values = dict(true["parameters"])
    if true["effect"] == "sensor_misalignment":  # the nuisance tilt adds to the effect's
        roll, pitch, yaw = truth["sensor"]["roll_pitch_yaw_rad"]
        values = {"roll_rad": roll, "pitch_rad": pitch, "yaw_rad": yaw}
    intervals = match[0]["intervals"]
    checks = [lo <= values[k] <= hi for k, (lo, hi) in intervals.items() if k in values]
    return bool(checks) and all(checks)


def run_case(name: str, spec: dict[str, Any], seed: int, size: float, work: Path) -> dict[str, Any]:
    out = work / f"{name}_{size}_{seed}"
    path = synthesize(
        "curb", spec["effect"], seed, out, spec.get("stiffness_error", 0.0), size=size
    )
    truth = json.loads((out / "truth.json").read_text())
    started = time.perf_counter()
    report = diagnose_response(load_dataset(path))
    wall = time.perf_counter() - started
    report.pop("_series", None)
    ranked = report["candidates"][0]["effect"] if report["candidates"] else None
    held = report["heldout"]["after"]
    return {
        "case": name,
        "seed": seed,
        "size": size,
        "true": [e["effect"] for e in truth["effects"]],
        "verdict": report["verdict"],
        "ranked_first": ranked,
        "selected": [s["effect"] for s in report["selected"]],
        "truth_inside_interval": truth_inside(report, truth),
        "heldout_improvement": held["improvement"],
        "heldout_improvement_ci95": held["improvement_ci95"],
        "error_before": report["baseline"]["error"]["nrmse_band_fit"],
        "error_after": report["after"]["error"]["nrmse_band_fit"],
        "unexplained_remaining": report["after"]["metrics"]["unexplained_residual_remaining"],
        "wall_s": wall,
        "simulations": report["after"]["metrics"]["simulations"],
        "selected_detail": report["selected"],
        "form_uncertainty": report["after"]["metrics"].get("form_uncertainty", []),
        "truth": truth["effects"],
        "recalibration": report["after"]["metrics"]["recalibration_factors"],
        "true_factors": truth["parameter_factors"],
        "step_extrapolation": diagnose_module.STEP_EXTRAPOLATION,
        "final_step_divisor": diagnose_module.FINAL_STEP_DIVISOR,
        "generator_time_step_s": truth["generator_time_step_s"],
    }


def summarise(rows: list[dict[str, Any]]) -> None:
    cases = sorted({r["case"] for r in rows}, key=lambda c: (c not in EFFECT_NAMES, c))
    cols = [*EFFECT_NAMES, "(none)"]
    print("\nconfusion: rows = true case at size 1, columns = effect selected (first), n seeds")
    print(f"{'case':28s}" + "".join(f"{c[:9]:>10s}" for c in cols) + "   verdicts")
    for case in cases:
        sub = [r for r in rows if r["case"] == case and r["size"] == 1.0]
        if not sub:
            continue
        counts = {c: 0 for c in cols}
        for r in sub:
            counts[r["selected"][0] if r["selected"] else "(none)"] += 1
        verdicts: dict[str, int] = {}
        for r in sub:
            verdicts[r["verdict"]] = verdicts.get(r["verdict"], 0) + 1
        print(f"{case:28s}" + "".join(f"{counts[c]:10d}" for c in cols) + f"   {verdicts}")
    print("\nper effect at size 1: ranked first, selected, truth in interval, held-out CI > 0")
    for case in cases:
        sub = [r for r in rows if r["case"] == case and r["size"] == 1.0]
        if not sub or case not in EFFECT_NAMES:
            continue
        n = len(sub)
        first = sum(r["ranked_first"] == case for r in sub)
        sel = sum(case in r["selected"] for r in sub)
        inside = sum(bool(r["truth_inside_interval"]) for r in sub)
        held = sum(r["heldout_improvement_ci95"][0] > 0 for r in sub)
        print(f"  {case:24s} {first}/{n} {sel}/{n} {inside}/{n} {held}/{n}")
    print("\ndetection rate (true effect selected) against size")
    for case in cases:
        if case not in EFFECT_NAMES:
            continue
        parts = []
        for size in sorted({r["size"] for r in rows if r["case"] == case}):
            sub = [r for r in rows if r["case"] == case and r["size"] == size]
            parts.append(f"x{size:g}: {sum(case in r['selected'] for r in sub)}/{len(sub)}")
        print(f"  {case:24s} " + "  ".join(parts))
    walls = [r["wall_s"] for r in rows]
    sims = [r["simulations"] for r in rows]
    print(
        f"\nwall time of one diagnosis: median {statistics.median(walls):.1f} s "
        f"(min {min(walls):.1f}, max {max(walls):.1f}); full-model simulations per diagnosis: "
        f"median {statistics.median(sims):.0f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--sizes", default="1.0")
    ap.add_argument("--cases", default="all")
    ap.add_argument("--log", type=Path, default=Path("benchmarks/diagnosis_results.jsonl"))
    ap.add_argument("--workdir", type=Path, default=None)
    ap.add_argument("--summary-only", action="store_true")
    ap.add_argument(
        "--step-extrapolation",
        type=float,
        default=None,
        help="an experiment: the step correction's factor instead of STEP_EXTRAPOLATION (2); "
        "1.5 aims it at a 0.25 ms response under first order, the generator's own step",
    )
    args = ap.parse_args()
    if args.step_extrapolation is not None:
        diagnose_module.STEP_EXTRAPOLATION = args.step_extrapolation
    all_cases = {**{e: {"effect": e} for e in EFFECT_NAMES}, **SPECIAL}
    names = list(all_cases) if args.cases == "all" else args.cases.split(",")
    sizes = [float(s) for s in args.sizes.split(",")]
    rows = [json.loads(ln) for ln in args.log.read_text().splitlines()] if args.log.exists() else []
    done = {(r["case"], r["seed"], r["size"]) for r in rows}
    work = args.workdir or Path(tempfile.mkdtemp(prefix="diagnosis-bench-"))
    if not args.summary_only:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for size in sizes:
                for name in names:
                    if (name, seed, size) in done:
                        continue
                    if size != 1.0 and name not in EFFECT_NAMES:
                        continue
                    row = run_case(name, all_cases[name], seed, size, work)
                    rows.append(row)
                    with args.log.open("a") as fh:
                        fh.write(json.dumps(row) + "\n")
                    print(
                        f"{name:28s} seed {seed} x{size:g}: {row['verdict']:22s} "
                        f"selected {row['selected']} first {row['ranked_first']} "
                        f"truth-in-CI {row['truth_inside_interval']} {row['wall_s']:.0f} s",
                        flush=True,
                    )
    if rows:
        summarise(rows)


if __name__ == "__main__":
    main()
