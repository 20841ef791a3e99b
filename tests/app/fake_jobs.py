"""A cheap job runner injected into workers by tests only (production runs sim.jobs.run_job).

Behaviour is driven by the job's options, so a test can queue jobs that log, sleep, fail or
hang once:
  log: path appended with "<ratio> <pid>" when a run starts and "done <ratio>" when it ends
  sleep_s: seconds to sleep;  fail: raise RuntimeError;  input_error: raise sim InputError
  hang_once: path of a marker file; the first run creates it and sleeps 120 s
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from sim.limits import STIFFNESS_RATIO


def _append(path: str, line: str) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, (line + "\n").encode())
    finally:
        os.close(fd)


def run_fake_job(kind: str, spec: dict[str, Any]) -> dict[str, Any]:
    options = spec.get("options", {})
    ratio = float(spec["stiffness_ratio"])
    if options.get("log"):
        _append(options["log"], f"{ratio!r} {os.getpid()}")
    if options.get("input_error"):
        STIFFNESS_RATIO.check("stiffness_ratio", 1e9)
    if options.get("fail"):
        raise RuntimeError("fake job failed on purpose")
    marker = options.get("hang_once")
    if marker and not Path(marker).exists():
        Path(marker).write_text(str(os.getpid()))
        time.sleep(120)
    time.sleep(float(options.get("sleep_s", 0)))
    if options.get("log"):
        _append(options["log"], f"done {ratio!r}")
    result: dict[str, Any] = {
        "scenario": spec.get("scenario"),
        "stiffness_ratio": ratio,
        "threshold": 10.0 + ratio,
        "unit": "deg",
        "simulations": 3,
        "wall_s": 0.001,
        "iso16368_rigid": 12.5,
        "success": True,
        "message": "",
        "provenance": {"code_version": "fake", "time_step_s": 0.001, "pid": os.getpid()},
    }
    if kind == "response":
        result["metrics"] = {"peak_roll_deg": ratio, "pitch_frequency_hz": 1.0 + ratio}
        result["timeseries"] = {
            "columns": ["time_s", "roll_deg"],
            "data": [[0.0, 0.0], [0.1, ratio]],
        }
    return result
