"""The "diagnose" job kind (sim.jobs.run_job): a dataset in, the report and its figures out."""

from __future__ import annotations

import json
import math
from typing import Any

from sim.limits import InputError
from sim.loop.dataset import parse_dataset
from sim.loop.report import run_diagnosis, split_report


def json_clean(value: Any) -> Any:
    """NaN and infinities to None, numpy scalars to numbers, tuples to lists."""
    if isinstance(value, dict):
        return {str(k): json_clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_clean(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, str):
        return json_clean(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def run_diagnose_job(spec: dict[str, Any]) -> dict[str, Any]:
    dataset = spec.get("dataset")
    if not isinstance(dataset, dict) or not isinstance(dataset.get("metadata"), dict):
        raise InputError("dataset.metadata", None, "the dataset's metadata object")
    if not isinstance(dataset.get("csv"), str):
        raise InputError("dataset.csv", None, "the dataset's CSV text")
    ds = parse_dataset(json.dumps(dataset["metadata"]), dataset["csv"])
    try:
        report = run_diagnosis(ds)
    except RuntimeError as exc:  # a baseline simulation that failed: a result, not a crash
        return {"success": False, "message": str(exc), "verdict": None}
    public, figures = split_report(report)
    public = json_clean(public)
    metrics = public["after"]["metrics"]
    return {
        "success": True,
        "message": "ok",
        "verdict": public["verdict"],
        "report": public,
        "figures": json_clean(figures),
        "wall_s": metrics.get("wall_s"),
        "simulations": metrics.get("simulations", metrics.get("settles")),
        "provenance": metrics.get("provenance"),
    }
