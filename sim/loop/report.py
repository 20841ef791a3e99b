"""The diagnosis report: dispatch by dataset kind, and plots as Plotly figure JSON.

`run_diagnosis(dataset)` returns the report (the CLI's and the job's JSON, plus the series the
plots are drawn from); `split_report` separates the public JSON from the figures. The figures are
plain Plotly figure dicts ({"data": [...], "layout": {...}}) built here, so the dashboard and the
CLI's HTML file draw exactly the same thing without this package importing plotly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.limits import InputError
from sim.loop.dataset import Dataset

SUPPORTED = ("accelerometer", "cg_table")


def run_diagnosis(dataset: Dataset, time_step_s: float = 1e-3) -> dict[str, Any]:
    if dataset.kind == "accelerometer":
        from sim.loop.diagnose import diagnose_response

        return diagnose_response(dataset, time_step_s)
    if dataset.kind == "cg_table":
        from sim.loop.cgtable import diagnose_cg

        return diagnose_cg(dataset, time_step_s)
    raise InputError(
        "kind",
        dataset.kind,
        f"{' or '.join(SUPPORTED)} for a diagnosis (other kinds are validated and stored)",
    )


def split_report(report: dict[str, Any]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    public = {k: v for k, v in report.items() if not k.startswith("_")}
    return public, figures(report)


def figures(report: dict[str, Any]) -> list[dict[str, Any]]:
    series = report.get("_series")
    if series is None:
        return []
    if "heights_m" in series:
        return [_cg_figure(series)]
    t = np.asarray(series["t_s"])
    step = max(1, len(t) // 1200)
    out = []
    for i, axis in enumerate("xyz"):
        data = []
        for key, name, style in (
            ("measured", "measured", {"color": "#222", "width": 1.5}),
            ("before", "model before", {"color": "#d62728", "width": 1, "dash": "dot"}),
            ("after", "model after", {"color": "#1f77b4", "width": 1.2}),
        ):
            y = np.asarray(series[key])[:, i]
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "name": name,
                    "x": np.round(t[::step], 4).tolist(),
                    "y": np.round(y[::step], 5).tolist(),
                    "line": style,
                }
            )
        out.append(
            {
                "data": data,
                "layout": {
                    "title": {"text": f"specific force {axis}: measurement and model"},
                    "xaxis": {"title": {"text": "t_s"}},
                    "yaxis": {"title": {"text": f"accel_{axis}_m_per_s2"}},
                    "legend": {"orientation": "h"},
                    "margin": {"t": 40, "r": 10},
                },
            }
        )
    return out


def _cg_figure(series: dict[str, Any]) -> dict[str, Any]:
    h = list(series["heights_m"])
    data = [
        {"type": "scatter", "mode": "markers+lines", "name": name, "x": h, "y": list(series[key])}
        for key, name in (
            ("measured_z_m", "measured"),
            ("before_z_m", "model before"),
            ("after_z_m", "model after"),
        )
    ]
    return {
        "data": data,
        "layout": {
            "title": {"text": "CG height: measurement and model"},
            "xaxis": {"title": {"text": "platform_height_m"}},
            "yaxis": {"title": {"text": "cg_z_m"}},
        },
    }
