"""The lift's low modes two ways, and what the roll mode rests on (docs/model.md, "The low modes,
two ways"; issue 2's open pothole lateral frequency).

    .venv/bin/python benchmarks/low_modes.py [--ratios 0.2,1,10] [--record 16] [--no-decay]

Part 1, at each stiffness ratio (5.8 m, rated load, tyres held by the tilt table's stick
anchors): the lowest roll and pitch modes of the two-rigid-body linearisation (sim.modes), and
the multibody's free decays after a 0.2 s, 300 N push on the platform (sideways, then fore-aft),
read by a damped-sine fit over `--record` seconds. tests/sim/test_modes.py asserts 1.5 %.

Part 2, SR 1, the linearisation only: the roll and pitch modes when one estimated or Table 5
value changes (the lateral spacings of the bushings and rollers and the track are our
estimates, docs/model.md; the tyre and bushing stiffnesses are Table 5's). The thesis's
pothole lateral frequency is 0.58 Hz (measured 0.56); the rows say what the roll mode would
need to reach it. None of them is adopted: the lateral frequency is a prediction.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from sim.assembly import settled_lift
from sim.model import LiftModel
from sim.modes import free_decay_hz, held_params, rigid_stack_modes
from sim.params import LiftParams


def held_lift(overrides: dict[str, Any]) -> LiftModel:
    return settled_lift(held_params(overrides), 5.8, 1e-3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ratios", default="0.2,1,10")
    ap.add_argument("--record", type=float, default=16.0, help="free-decay record, s")
    ap.add_argument("--no-decay", action="store_true", help="the linearisation only")
    args = ap.parse_args()
    print("part 1: lowest modes, Hz (linearisation / multibody free decay, difference)")
    print(f"{'SR':>5s} {'roll lin':>9s} {'decay':>7s} {'diff':>7s} {'pitch lin':>9s} "
          f"{'decay':>7s} {'diff':>7s} {'residual_N':>10s} {'wall_s':>6s}")  # fmt: skip
    for ratio in (float(r) for r in args.ratios.split(",")):
        started = time.perf_counter()
        model = held_lift({"stiffness_ratio": ratio})
        lin = rigid_stack_modes(model)
        roll, pitch = lin.lowest("roll").frequency_hz, lin.lowest("pitch").frequency_hz
        cells = [f"{ratio:5g}", f"{roll:9.4f}"]
        if args.no_decay:
            cells += [f"{'-':>7s}", f"{'-':>7s}", f"{pitch:9.4f}", f"{'-':>7s}", f"{'-':>7s}"]
        else:
            snap = model.snapshot()
            roll_d = free_decay_hz(model, 1, roll, args.record)
            model.restore(snap)
            pitch_d = free_decay_hz(model, 0, pitch, args.record)
            cells += [f"{roll_d:7.4f}", f"{100 * (roll_d / roll - 1):+6.2f}%"]
            cells += [f"{pitch:9.4f}", f"{pitch_d:7.4f}", f"{100 * (pitch_d / pitch - 1):+6.2f}%"]
        model.close()
        cells += [f"{lin.residual_force_N:10.1f}", f"{time.perf_counter() - started:6.1f}"]
        print(" ".join(cells))

    print("\npart 2: SR 1, linearisation; one value changed (thesis pothole lateral: 0.58 Hz)")
    print(f"{'change':<44s} {'roll_hz':>8s} {'pitch_hz':>8s}")
    k_tyre = LiftParams.default().to_dict()["contacts"]["1"]["k_N_per_m_pow_e"]
    rows: list[tuple[str, dict[str, Any]]] = [
        ("none (in use)", {}),
        ("roller lateral spacing 0.70 -> 0.50 m", {"geometry.roller_lateral_spacing_m": 0.50}),
        ("bushing lateral spacing 0.595 -> 0.45 m", {"geometry.bushing_lateral_spacing_m": 0.45}),
        ("both spacings -> 0.40 m", {"geometry.roller_lateral_spacing_m": 0.40,
                                     "geometry.bushing_lateral_spacing_m": 0.40}),
        ("track 0.708 -> 0.60 m", {"geometry.track_m": 0.60}),
        ("tyre stiffness x 0.5", {"contacts.1.k_N_per_m_pow_e": 0.5 * k_tyre}),
        ("stiffness ratio 0.5", {"stiffness_ratio": 0.5}),
        ("stiffness ratio 0.4", {"stiffness_ratio": 0.4}),
        ("unloaded platform", {"loads_on": False}),
    ]  # fmt: skip
    for label, over in rows:
        model = held_lift(over)
        lin = rigid_stack_modes(model)
        model.close()
        roll, pitch = lin.lowest("roll").frequency_hz, lin.lowest("pitch").frequency_hz
        print(f"{label:<44s} {roll:8.3f} {pitch:8.3f}")


if __name__ == "__main__":
    main()
