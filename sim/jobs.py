"""The one entry point workers call: run one job of a given kind and return a JSON-able dict.

Contract (the service depends on exactly this):

    run_job(kind: str, spec: dict) -> dict

kinds:
  "threshold": spec = {"scenario": one of sim.limits.SCENARIOS, "stiffness_ratio": float,
                       "options": {...}}; returns {"scenario", "stiffness_ratio", "threshold",
                       "unit", "simulations", "wall_s", "iso16368_rigid", "success", "message",
                       "provenance": {...}}
  "response":  spec = {"test": "curb"|"pothole", "stiffness_ratio": float, "options": {...}};
               returns {"metrics": {...}, "success", "message", "provenance": {...},
                        "timeseries": {"columns": [...], "data": [[...], ...]}}
  "diagnose":  spec = {"dataset": {"metadata": {...}, "csv": "..."}, "stiffness_ratio": 1.0}
               (a sim.loop dataset: its metadata JSON and its CSV text); returns
               {"success", "message", "verdict", "report": {...}, "figures": [...],
                "wall_s", "provenance": {...}} (sim.loop.jobs)

A numerical failure is a result with success=False and a message, never an exception; bad input
raises sim.limits.InputError (field, value, allowed range).
"""

from __future__ import annotations

from typing import Any


def run_job(kind: str, spec: dict[str, Any]) -> dict[str, Any]:
    if kind == "threshold":
        import importlib

        run_threshold = getattr(importlib.import_module("sim.scenarios"), "run_threshold", None)
        if run_threshold is None:  # the scenarios are issue 3; until then the job fails honestly
            return {"success": False, "message": "threshold scenarios are not implemented yet"}
        return run_threshold(spec)
    if kind == "response":
        from sim.validation import run_response_job

        return run_response_job(spec)
    if kind == "diagnose":
        from sim.loop.jobs import run_diagnose_job

        return run_diagnose_job(spec)
    from sim.limits import InputError

    raise InputError("kind", kind, "one of threshold, response, diagnose")
