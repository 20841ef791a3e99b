"""Is a diagnosis's estimate where the step-free residual is least, or only a fixed point of the
time-step correction?

The final fit adds to the model at the fit's step (1 ms) a correction, the step-free response
minus the model, taken at one point and moved to the fit's result between passes
(`ResponseProblem.correct_time_step`, docs/loop.md section 6). Where the correction changes
quickly with the parameters (a gap's sharp corners), the passes can settle on a point at which
the model with *that point's* correction fits best, while the step-free residual

    S(x) = SSR(x | correction taken at x)

is least elsewhere. This script reads one diagnosis record from a `benchmarks/diagnosis.py` log
and its dataset (the synthesised directory, with truth.json), and prints:

- S along the straight line from the estimate (t = 0) to the truth (t = 1), beside the SSR with
  the correction held at the truth;
- with `--direct-fit N`, a bounded least-squares fit of S itself from the estimate (the
  correction recomputed at every point: two fine simulations per evaluation), at most N
  evaluations besides the Jacobian's, with its intervals.

    python benchmarks/step_fixed_point.py --log LOG --case clearance --seed 3 --dataset DIR \
        [--direct-fit 3]

Session 14, clearance seed 3 (gap 1.0499e-3 rad, 95 % from 1.0427e-3, for a true 1.0329e-3):
S 810.3 at the estimate, 772.8 at t = 0.75, 776.6 at the truth; the direct fit 1.0390e-3
(1.0340-1.0439e-3), S 727.1, 12 evaluations, 114 s. Seed 5 (0.92645e-3 for 0.91432e-3): S least
near the estimate (828.6 at t = 0, 882.7 at the truth), and the direct fit does not move.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from sim.loop import diagnose as D
from sim.loop import fitting
from sim.loop.dataset import load_dataset

LINE = (-0.5, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--log", type=Path, required=True, help="a benchmarks/diagnosis.py log")
    ap.add_argument("--case", required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--dataset", type=Path, required=True, help="the case's synth directory")
    ap.add_argument("--direct-fit", type=int, default=0, metavar="N")
    args = ap.parse_args()
    rows = [json.loads(ln) for ln in args.log.read_text().splitlines()]
    rec = next(r for r in rows if r["case"] == args.case and r["seed"] == args.seed)
    if len(rec["selected_detail"]) != 1 or len(rec["truth"]) != 1:
        raise SystemExit("one selected and one true effect are needed")
    truth = json.loads((args.dataset / "truth.json").read_text())
    effect = rec["selected_detail"][0]["effect"]
    if truth["effects"][0]["effect"] != effect:
        raise SystemExit(f"the record selected {effect}, the truth is another effect")
    est_f = np.array(list(rec["recalibration"].values()))
    est_e = np.array(list(rec["selected_detail"][0]["parameters"].values()))
    tf = truth["parameter_factors"]
    true_f = np.array(
        [tf["stiffness_ratio"], tf["wheel_stiffness_factor"], tf["wheel_damping_factor"]]
    )
    true_e = np.array(list(truth["effects"][0]["parameters"].values()))
    print(f"estimate: factors {np.round(est_f, 5)}, {effect} {est_e}")
    print(f"truth:    factors {np.round(true_f, 5)}, {effect} {true_e}")

    problem = D.ResponseProblem(load_dataset(args.dataset / "curb.json"))
    problem.step_divisor = D.FINAL_STEP_DIVISOR  # the final fit's correction
    nrec = len(D.RECALIBRATION)

    def point(x: np.ndarray) -> tuple[tuple[float, ...], D.Effects]:
        return tuple(float(v) for v in x[:nrec]), ((effect, tuple(float(v) for v in x[nrec:])),)

    def ssr_corrected_at(x: np.ndarray, at: np.ndarray) -> float:
        problem.correct_time_step(*point(at))
        r = problem.aligned_residual(*point(x))
        return float(r @ r)

    x_est, x_true = np.concatenate([est_f, est_e]), np.concatenate([true_f, true_e])
    print("t (0 estimate, 1 truth)   S(x)      SSR, correction at the truth")
    for t in LINE:
        x = x_est + t * (x_true - x_est)
        s = ssr_corrected_at(x, x)
        held = ssr_corrected_at(x, x_true)
        print(f"{t:5.2f}                  {s:9.1f}   {held:9.1f}")

    if args.direct_fit:
        plist = D.resolve(effect)[0].parameters_for("accelerometer")
        low = np.array([lo for *_a, lo, _hi in D.RECALIBRATION] + [p.low for p in plist])
        high = np.array([hi for *_a, hi in D.RECALIBRATION] + [p.high for p in plist])
        evaluations = 0

        def fun(x: np.ndarray) -> np.ndarray:
            nonlocal evaluations
            evaluations += 1
            problem.correct_time_step(*point(x))
            return problem.aligned_residual(*point(x))

        started = time.perf_counter()
        fit = fitting.bounded_fit(
            fun,
            x_est,
            low,
            high,
            problem.n_eff_ratio,
            step=np.array([D.JOINT_STEP] * nrec + D.unit_steps(plist, D.JOINT_STEP)),
            max_nfev=args.direct_fit,
            channels=D.AXES,
        )
        r = fun(fit.values)
        ivs = [[float(a), float(b)] for a, b in fit.intervals[nrec:]]
        print(
            f"direct fit of S: factors {np.round(fit.values[:nrec], 5)}, {effect} "
            f"{fit.values[nrec:]} (95 % {ivs}), "
            f"S {float(r @ r):.1f}, {evaluations} evaluations, "
            f"{time.perf_counter() - started:.0f} s"
        )
    problem.close()


if __name__ == "__main__":
    main()
