"""Instructions per model step, which do not depend on the machine's speed or load: the driven
curb test settled, then N steps, run twice under `valgrind --tool=callgrind` (N = 0 and N =
--steps); the difference over N is what one step costs. An RTF measured on a slow or busy VM
(benchmarks/realtime_factor.py) can then be told apart from a slower step loop.

    .venv/bin/python benchmarks/realtime_factor.py        # seconds, on this VM, now
    .venv/bin/python benchmarks/step_instructions.py [--steps 2000] [--dt 1e-3] [--python]

`--python` runs the force elements in Python (SCISSORLIFT_PURE_PYTHON=1). Session 5, Python
path: 1,279,716 instructions a step. A run takes 1-3 minutes (callgrind is ~50x slower).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def child(steps: int, dt: float) -> None:
    from sim.params import LiftParams
    from sim.validation import build_test

    model = build_test("curb", LiftParams.default(), 0.29, dt)
    for _ in range(steps):
        model.step()
    model.close()


def instructions(steps: int, dt: float, python: bool, tmp: Path) -> int:
    out = tmp / f"callgrind.{steps}"
    env = dict(os.environ, SCISSORLIFT_PURE_PYTHON="1" if python else "0")
    subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
         sys.executable, __file__, "--child", str(steps), "--dt", str(dt)],
        check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    summary = re.search(r"^summary:\s+(\d+)", out.read_text(), re.MULTILINE)
    if summary is None:
        raise RuntimeError(f"no summary line in {out}")
    return int(summary.group(1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--python", action="store_true", help="force elements in Python")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        child(args.child, args.dt)
        return
    if shutil.which("valgrind") is None:
        sys.exit("valgrind is not installed (Debian: apt-get install valgrind)")
    with tempfile.TemporaryDirectory() as tmp:
        base = instructions(0, args.dt, args.python, Path(tmp))
        loaded = instructions(args.steps, args.dt, args.python, Path(tmp))
    per_step = (loaded - base) / args.steps
    path = "Python" if args.python else "C (sim/_kernel.c)"
    print(f"force elements       {path}")
    print(f"time step            {args.dt * 1e3:.3f} ms, {args.steps} steps after settling")
    print(f"set-up (0 steps)     {base:,} instructions")
    print(f"per step             {per_step:,.0f} instructions")


if __name__ == "__main__":
    main()
