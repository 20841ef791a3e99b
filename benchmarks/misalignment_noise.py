"""Coverage of the sensor-misalignment intervals on a perfect model, over noise draws (issue 6).

    nice -n 10 .venv/bin/python benchmarks/misalignment_noise.py [--seed 1] [--draws 60]

The generator's own platform response (same parameters, same step, no effect) is the model, so
the only differences between it and the data are the sensor chain's: rotation, anti-alias
filter, timing jitter, bias, noise, quantisation. For each noise draw the chain is applied with
the seed's true angles, the three angles are fitted (fitting.bounded_fit, as the diagnosis fits
them, bias as a closed-form nuisance), and the 95 % intervals are judged against the truth, once
with one residual variance pooled over the three axes (channels=1) and once per axis
(channels=3, fitting.channel_covariance). Prints, per angle, the z-score's spread and how many
intervals hold the truth. Session 13, seed 1, 60 draws: pooled, pitch / roll / yaw z sd
0.61 / 1.71 / 1.59, inside 60 / 45 / 50; per axis (heteroscedasticity-consistent) 1.09 / 1.18 /
1.05, inside 56 / 55 / 58. A plain variance per axis had given 1.22 / 1.07 / 1.00 and 53 / 56 /
58: the timing jitter's noise is proportional to the signal's slope, largest where the pitch's
regressors are.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from sim.loop import fitting, synth
from sim.loop.dataset import load_dataset
from sim.loop.diagnose import ResponseProblem
from sim.loop.effects import LIBRARY, rotate_sensor
from sim.loop.residual import lowpass, sensor_filter
from sim.loop.simulate import ResponseSimulator


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--draws", type=int, default=60)
    args = ap.parse_args()
    started = time.perf_counter()
    out = Path(tempfile.mkdtemp(prefix="misalignment-noise-"))
    path = synth.synthesize("curb", "sensor_misalignment", args.seed, out)
    truth = json.loads((out / "truth.json").read_text())
    roll, pitch, yaw = truth["sensor"]["roll_pitch_yaw_rad"]
    trigger = truth["sensor"]["trigger_offset_s"]
    prob = ResponseProblem(load_dataset(path))
    params, _factors = synth.perturbed_params(np.random.default_rng(args.seed), 0.0)
    dt = synth.GENERATOR_TIME_STEP_S
    sim = ResponseSimulator("curb", params, 0.29, dt, 6.1, synth.GENERATOR_SETTLE_KE_TOL_J)
    try:
        resp = sim.run([])
    finally:
        sim.close()
    aa = (synth.ANTI_ALIAS_HZ, synth.ANTI_ALIAS_ORDER)
    platform = sensor_filter(resp.accel_m_per_s2, 1 / dt, *aa)
    n = len(prob.t)
    t_nominal = np.arange(n) / synth.SAMPLE_RATE_HZ
    plist = LIBRARY["sensor_misalignment"].parameters  # pitch, roll, yaw
    true = np.array([pitch, roll, yaw])
    low, high = np.array([p.low for p in plist]), np.array([p.high for p in plist])

    def measured(rng: np.random.Generator) -> np.ndarray:
        a = sensor_filter(rotate_sensor(resp.accel_m_per_s2, roll, pitch, yaw), 1 / dt, *aa)
        ta = np.clip(trigger + t_nominal + rng.normal(0, synth.JITTER_S, n), 0.0, resp.t_s[-1])
        cols = []
        for i in range(3):
            y = np.interp(ta, resp.t_s, a[:, i]) + rng.normal(0, synth.BIAS_M_PER_S2)
            y = y + rng.normal(0, synth.NOISE_M_PER_S2, n)
            cols.append(np.round(y / synth.LSB_M_PER_S2) * synth.LSB_M_PER_S2)
        return lowpass(np.column_stack(cols), prob.fs)

    def residual(x: np.ndarray) -> np.ndarray:
        pred = prob._on_grid(resp.t_s, rotate_sensor(platform, x[1], x[0], x[2]), trigger)
        return prob.residual(pred, prob.fit_mask)

    z: dict[int, list[np.ndarray]] = {1: [], 3: []}
    for k in range(args.draws):
        prob.meas = measured(np.random.default_rng(10_000 + k))
        for channels in (1, 3):
            fit = fitting.bounded_fit(
                residual, true * 0.5, low, high, prob.n_eff_ratio, step=1e-3, max_nfev=20,
                channels=channels,
            )  # fmt: skip
            half = (fit.intervals[:, 1] - fit.intervals[:, 0]) / 2
            z[channels].append((fit.values - true) / (half / fitting.Z95))
    print(f"seed {args.seed}, {args.draws} noise draws, truth pitch/roll/yaw "
          f"{true[0] * 1e3:.2f} / {true[1] * 1e3:.2f} / {true[2] * 1e3:.2f} mrad")  # fmt: skip
    for channels, label in ((1, "pooled over the axes"), (3, "per axis")):
        zs = np.array(z[channels])
        inside = (np.abs(zs) <= fitting.Z95).sum(axis=0)
        print(
            f"{label:22s} z sd pitch/roll/yaw {' / '.join(f'{v:.2f}' for v in zs.std(axis=0))}; "
            f"inside the 95 % interval {' / '.join(str(int(v)) for v in inside)} of {len(zs)}"
        )
    print(f"wall {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
