"""Is the thesis's low lateral-force threshold a fast-ramp artefact? Lift-off force against the
rate of a push ramped from zero.

    .venv/bin/python benchmarks/lateral_ramp_from_zero.py [--ratios 0.2,1,10]
        [--rates 5,100,200,400,800,1600] [--jobs 2]

The scenario (sim/scenarios/lateral.py) preloads quasi-statically and ramps at 5 N/s, and its
threshold does not depend on the rate (5 vs 10 N/s within 1 %, tests). The thesis gives no rate
for its push (3.8) and its 416 / 518 / 574 N at SR 0.2 / 1 / 10 sit 116-145 N below ours. Here the
push starts at zero on the settled lift (no preload, no settling damping) and rises at each rate;
printed is the push when the high-side (+Y) wheels' summed normal force first reaches zero. A
fast ramp lets the lift lag the push, so if the thesis ramped fast its numbers would lie above
the slow ones, not below (session 15: 542-1176 N over 100-1600 N/s at SR 0.2, 637-890 N at SR 1,
702-790 N at SR 10; never the thesis's pattern).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

from sim.assembly import settled_lift
from sim.model import ExternalLoad
from sim.scenarios.common import HIGH_SIDE_WHEELS, Options
from sim.scenarios.lateral import force_point

MAX_FORCE_N = 3000.0


def lift_off_force_n(ratio: float, rate_n_per_s: float) -> float:
    options = Options(ratio, 1e-3, "normal", {}, {})
    params = options.params(loads=True, high_friction=True)
    x, y, above = force_point(params)
    model = settled_lift(params, options.platform_height_m, options.time_step_s)
    push = {"n": 0.0}
    model.external_loads.append(
        ExternalLoad(model.platform_point_local(x, y, above), lambda t: (0.0, -push["n"], 0.0))
    )
    try:
        while push["n"] < MAX_FORCE_N:
            push["n"] += rate_n_per_s * model.dt
            model.step()
            if sum(model.last_wheel_forces[j] for j in HIGH_SIDE_WHEELS) <= 0.0:
                return push["n"]
        return float("nan")
    finally:
        model.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ratios", default="0.2,1,10")
    ap.add_argument("--rates", default="5,100,200,400,800,1600")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    ratios = [float(r) for r in args.ratios.split(",")]
    rates = [float(r) for r in args.rates.split(",")]
    cases = [(r, q) for r in ratios for q in rates]
    with ProcessPoolExecutor(args.jobs) as pool:
        forces = list(pool.map(lift_off_force_n, *zip(*cases, strict=True)))
    print("lift-off push, N, by ramp rate (from zero, no preload)")
    print("SR      " + "".join(f"{q:>9g}" for q in rates) + "   N/s")
    for r in ratios:
        row = [f for (rr, _q), f in zip(cases, forces, strict=True) if rr == r]
        print(f"{r:<8g}" + "".join(f"{f:9.1f}" for f in row))


if __name__ == "__main__":
    main()
