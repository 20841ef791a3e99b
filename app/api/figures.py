"""Sweep figures of stored results, built server-side and drawn by the dashboard's plotly.js.

Threshold against bushing stiffness ratio on a log axis as in the thesis's Figs. 14-22, the thesis
model's values as markers, the ISO 16368 rigid value as a reference line; response sweeps draw
pitch frequency and log decrement. Pure functions of stored rows: nothing here simulates.
Run figures (Figs. 10-12) are in app.api.run_figures.
"""

from __future__ import annotations

import json
import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from typing import Any

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from sim.limits import STIFFNESS_RATIO, InputError

RATIO_AXIS = "Bushing stiffness ratio SR (–)"
RATIO_TICKS = [0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20]
FONT = {"size": 14}
SWEEP_COLOURS = ["#1f5fa8", "#c2410c", "#15803d", "#7e22ce", "#a16207", "#0e7490"]
THESIS_NAME = "Hartsell (2010) ADAMS model"
UNIT_FACTORS = {  # (from, to): factor; thesis values are converted into the result's unit
    ("deg", "rad"): math.pi / 180,
    ("rad", "deg"): 180 / math.pi,
    ("mm", "m"): 1e-3,
    ("m", "mm"): 1e3,
    ("N", "kN"): 1e-3,
    ("kN", "N"): 1e3,
}


@dataclass(frozen=True)
class ScenarioFigure:
    """How one threshold scenario is drawn: its quantity and the thesis's figure and values."""

    label: str
    thesis_key: str
    thesis_unit: str
    thesis_figure: str


SCENARIOS = {
    "tilt": ScenarioFigure("Tilt-table rollover angle", "tilt_table_rollover_deg", "deg", "14"),
    "lateral": ScenarioFigure("Lateral force at rollover", "lateral_force_rollover_N", "N", "16"),
    "curb": ScenarioFigure(
        "Curb impact tip-over speed", "curb_impact_tipover_speed_m_per_s", "m/s", "18"
    ),
    "pothole": ScenarioFigure(
        "Pothole protection device height at rollover",
        "pothole_device_height_rollover_mm",
        "mm",
        "20",
    ),
    "fall-arrest": ScenarioFigure(
        "Rear wheel lift in fall arrest", "fall_arrest_rear_wheel_lift", "", "22"
    ),
}
# Response sweeps (curb and pothole validation runs): the metrics drawn.
VALIDATION_KEYS = {"curb": "curb_impact", "pothole": "pothole"}  # thesis_results.json's names
RESPONSE_METRICS = [  # drawn with the thesis's values that VALIDATION_METRIC_KEYS finds
    ("pitch_frequency_hz", "Pitch frequency", "Hz"),
    ("log_decrement", "Log decrement", "–"),
]


@dataclass
class SweepData:
    """One sweep as stored: its identity and the rows of GET /api/sweeps/{id}/results."""

    sweep_id: int
    kind: str
    scenario: str
    options: dict[str, Any] = field(default_factory=dict)
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def name(self) -> str:
        shown = ", ".join(f"{k} {v}" for k, v in sorted(self.options.items()) if k != "force_csv")
        return f"sweep {self.sweep_id}: {self.scenario}" + (f" ({shown})" if shown else "")


@lru_cache(maxsize=1)
def thesis_results() -> dict[str, Any]:
    """sim/data/thesis_results.json: the thesis model's stated values (package data)."""
    text = (resources.files("sim") / "data" / "thesis_results.json").read_text()
    return json.loads(text)  # type: ignore[no-any-return]


def convert(value: float, from_unit: str, to_unit: str) -> float | None:
    """value in to_unit, or None if the units are unrelated."""
    if from_unit == to_unit:
        return value
    factor = UNIT_FACTORS.get((from_unit, to_unit))
    return None if factor is None else value * factor


def thesis_points(scenario: str, unit: str) -> tuple[list[float], list[float]]:
    """The thesis model's (stiffness ratio, threshold) pairs for a scenario, in `unit`."""
    spec = SCENARIOS[scenario]
    values = thesis_results()["thresholds"].get(spec.thesis_key) or {}
    xs, ys = [], []
    for key, value in values.items():
        try:
            ratio = float(key)
        except ValueError:
            continue  # "trend", "values"
        converted = convert(float(value), spec.thesis_unit, unit)
        if converted is not None:
            xs.append(ratio)
            ys.append(converted)
    return xs, ys


def thesis_trace(scenario: str, unit: str, name: str, size: int = 13) -> go.Scatter | None:
    """The thesis model's values for a scenario as open diamonds (meta role "thesis"), in
    `unit`; None where it prints none in a unit ours converts to."""
    xs, ys = thesis_points(scenario, unit)
    if not xs:
        return None
    return go.Scatter(
        x=xs,
        y=ys,
        mode="markers",
        name=name,
        marker={"symbol": "diamond-open", "size": size, "color": "#111827", "line": {"width": 2}},
        hovertemplate=f"thesis: SR %{{x:g}}, %{{y:.4g}} {unit}<extra>{THESIS_NAME}</extra>",
        meta={"role": "thesis", "scenario": scenario},
    )


def provenance_cells(row: dict[str, Any]) -> list[Any]:
    """What produced a point, for its hover: result, cost, code, parameters, step, engine, and
    the scenario's tip-over criterion (wrapped)."""
    prov = row.get("provenance") or {}
    return [
        row.get("result_id"),
        row.get("simulations") if row.get("simulations") is not None else "–",
        f"{row['wall_s']:.1f}" if isinstance(row.get("wall_s"), int | float) else "–",
        prov.get("code_version", "unknown"),
        str(prov.get("params_hash", "unknown"))[:12],
        prov.get("time_step_s", "–"),
        prov.get("engine", "unknown"),
        "reused" if row.get("reused") else "computed",
        "<br>".join(textwrap.wrap(str(row.get("criterion") or "–"), 60)),
    ]


def hover(quantity: str, unit: str, sweep_name: str) -> str:
    return (
        "SR %{x:.3~g}<br>" + f"{quantity} %{{y:.4~g}} {unit}<br>"
        "result %{customdata[0]} (%{customdata[7]}): %{customdata[1]} simulation(s), "
        "%{customdata[2]} s<br>code %{customdata[3]}<br>params %{customdata[4]}, "
        "dt %{customdata[5]} s<br>%{customdata[6]}<br>criterion: %{customdata[8]}"
        + f"<extra>{sweep_name}</extra>"
    )


def base_layout(fig: go.Figure, title: str) -> None:
    fig.update_layout(
        title={"text": title, "x": 0.01, "xanchor": "left"},
        template="plotly_white",
        font=FONT,
        hovermode="closest",
        showlegend=True,
        legend={"orientation": "h", "y": -0.2, "x": 0, "yanchor": "top"},
        margin={"l": 70, "r": 20, "t": 60, "b": 40},
    )


def _ratio_axis(fig: go.Figure, **where: Any) -> None:
    fig.update_xaxes(
        type="log",
        title_text=RATIO_AXIS,
        tickvals=RATIO_TICKS,
        ticktext=[f"{t:g}" for t in RATIO_TICKS],
        range=[math.log10(STIFFNESS_RATIO.low) - 0.05, math.log10(STIFFNESS_RATIO.high) + 0.05],
        showgrid=True,
        **where,
    )


def _failed_note(fig: go.Figure, sweeps: Sequence[SweepData]) -> None:
    """Name the points without a result above the plot, one line per sweep and reason."""
    reasons: dict[tuple[int, str], list[float]] = {}
    for sweep in sweeps:
        for r in sweep.rows:
            if not r.get("success"):
                key = (sweep.sweep_id, str(r.get("message") or "failed"))
                reasons.setdefault(key, []).append(float(r["stiffness_ratio"]))
    if not reasons:
        return
    lines = [
        f"sweep {sweep_id}, SR {', '.join(f'{x:g}' for x in ratios)}: {message}"
        for (sweep_id, message), ratios in reasons.items()
    ]
    shown = lines[:4] + ([f"… and {len(lines) - 4} more"] if len(lines) > 4 else [])
    fig.add_annotation(
        text="Not drawn (no result):<br>" + "<br>".join(shown),
        xref="paper",
        yref="paper",
        x=1.0,
        y=1.01,
        xanchor="right",
        yanchor="bottom",
        showarrow=False,
        align="left",
        bgcolor="rgba(255,255,255,0.85)",
        bordercolor="#b91c1c",
        font={"color": "#7f1d1d", "size": 12},
    )
    fig.update_layout(margin_t=70 + 16 * len(shown))


def sweeps_figure(sweeps: Sequence[SweepData]) -> go.Figure:
    """Threshold (or, for response sweeps, pitch frequency) against stiffness ratio, overlaid."""
    if not sweeps:
        raise InputError("ids", [], "at least one sweep")
    kinds = {s.kind for s in sweeps}
    if len(kinds) > 1:
        raise InputError("ids", [s.sweep_id for s in sweeps], "sweeps of one kind")
    if kinds == {"response"}:
        return response_sweeps_figure(sweeps)
    return threshold_sweeps_figure(sweeps)


def threshold_sweeps_figure(sweeps: Sequence[SweepData]) -> go.Figure:
    scenarios = {s.scenario for s in sweeps}
    if len(scenarios) > 1 or not scenarios <= set(SCENARIOS):
        raise InputError(
            "ids", [s.sweep_id for s in sweeps], "threshold sweeps of one scenario to overlay"
        )
    scenario = scenarios.pop()
    spec = SCENARIOS[scenario]
    units = {r["unit"] for s in sweeps for r in s.rows if r.get("success") and r.get("unit")}
    if len(units) > 1:
        raise InputError(
            "ids", [s.sweep_id for s in sweeps], "sweeps whose thresholds share a unit"
        )
    unit = units.pop() if units else spec.thesis_unit
    fig = go.Figure()
    iso_lines: dict[tuple[tuple[float, ...], tuple[float, ...]], list[tuple[int, str]]] = {}
    for index, sweep in enumerate(sweeps):
        colour = SWEEP_COLOURS[index % len(SWEEP_COLOURS)]
        rows = [r for r in sweep.rows if r.get("success") and r.get("threshold") is not None]
        fig.add_trace(
            go.Scatter(
                x=[float(r["stiffness_ratio"]) for r in rows],
                y=[float(r["threshold"]) for r in rows],
                customdata=[provenance_cells(r) for r in rows],
                hovertemplate=hover("threshold", unit, sweep.name),
                mode="lines+markers",
                name=sweep.name,
                marker={"size": 9, "color": colour},
                line={"color": colour, "width": 2},
                meta={"role": "sweep", "sweep_id": sweep.sweep_id},
            )
        )
        iso = [(float(r["stiffness_ratio"]), r["iso16368_rigid"]) for r in rows]
        iso = [(x, float(y)) for x, y in iso if y is not None]
        if iso:
            values = {y for _x, y in iso}
            line: tuple[tuple[float, ...], tuple[float, ...]]
            if len(values) == 1:  # a rigid-body value does not depend on SR: a line across
                line = ((STIFFNESS_RATIO.low, STIFFNESS_RATIO.high), (values.pop(),) * 2)
            else:
                line = (tuple(x for x, _y in iso), tuple(y for _x, y in iso))
            iso_lines.setdefault(line, []).append((sweep.sweep_id, colour))
    for (xs_iso, ys_iso), owners in iso_lines.items():
        shared = len(owners) == len(sweeps)  # one line says it for every sweep drawn
        fig.add_trace(
            go.Scatter(
                x=list(xs_iso),
                y=list(ys_iso),
                mode="lines",
                name="ISO 16368 rigid"
                + ("" if shared else f" (sweep {', '.join(str(i) for i, _c in owners)})"),
                line={"color": "#374151" if shared else owners[0][1], "dash": "dash", "width": 1.5},
                hovertemplate=f"ISO 16368 rigid-body value %{{y:.4g}} {unit}<extra></extra>",
                meta={"role": "iso16368", "sweep_ids": [i for i, _c in owners]},
            )
        )
    thesis = thesis_trace(scenario, unit, f"{THESIS_NAME}, thesis Fig. {spec.thesis_figure}")
    if thesis is not None:
        fig.add_trace(thesis)
    base_layout(fig, f"{spec.label} against stiffness ratio (cf. thesis Fig. {spec.thesis_figure})")
    _ratio_axis(fig)
    fig.update_yaxes(title_text=f"{spec.label} ({unit})" if unit else spec.label, showgrid=True)
    _failed_note(fig, sweeps)
    return fig


def response_sweeps_figure(sweeps: Sequence[SweepData]) -> go.Figure:
    """Pitch frequency and log decrement against stiffness ratio (thesis section 4.1 values)."""
    tests = {s.scenario for s in sweeps}
    validation = thesis_results()["dynamic_validation"]
    fig = make_subplots(rows=len(RESPONSE_METRICS), cols=1, shared_xaxes=True, vertical_spacing=0.1)
    for row_index, (metric, label, unit) in enumerate(RESPONSE_METRICS, start=1):
        for index, sweep in enumerate(sweeps):
            colour = SWEEP_COLOURS[index % len(SWEEP_COLOURS)]
            rows = [
                r
                for r in sweep.rows
                if r.get("success") and finite((r.get("metrics") or {}).get(metric))
            ]
            fig.add_trace(
                go.Scatter(
                    x=[float(r["stiffness_ratio"]) for r in rows],
                    y=[float(r["metrics"][metric]) for r in rows],
                    customdata=[provenance_cells(r) for r in rows],
                    hovertemplate=hover(label.lower(), unit, sweep.name),
                    mode="lines+markers",
                    name=sweep.name,
                    legendgroup=sweep.name,
                    showlegend=row_index == 1,
                    marker={"size": 9, "color": colour},
                    line={"color": colour, "width": 2},
                    meta={"role": "sweep", "sweep_id": sweep.sweep_id, "metric": metric},
                ),
                row=row_index,
                col=1,
            )
        for test in sorted(tests):
            thesis = _validation_value(validation.get(VALIDATION_KEYS.get(test, test), {}), metric)
            if thesis is None:
                continue
            model, measured = thesis
            if model is not None:
                fig.add_trace(
                    go.Scatter(
                        x=[1.0],
                        y=[model],
                        mode="markers",
                        name=f"{THESIS_NAME} ({test}, SR 1)",
                        legendgroup=f"thesis-{test}",
                        showlegend=row_index == 1,
                        marker={
                            "symbol": "diamond-open",
                            "size": 13,
                            "color": "#111827",
                            "line": {"width": 2},
                        },
                        hovertemplate=f"thesis model, {test}: %{{y:.3g}} {unit}<extra></extra>",
                        meta={"role": "thesis", "metric": metric},
                    ),
                    row=row_index,
                    col=1,
                )
            if measured is not None:
                low, high = measured
                fig.add_trace(
                    go.Scatter(
                        x=[
                            STIFFNESS_RATIO.low,
                            STIFFNESS_RATIO.high,
                            STIFFNESS_RATIO.high,
                            STIFFNESS_RATIO.low,
                            STIFFNESS_RATIO.low,
                        ],
                        y=[low, low, high, high, low],
                        mode="lines",
                        fill="toself",
                        fillcolor="rgba(21,128,61,0.12)",
                        line={"color": "#15803d", "width": 1},
                        name=f"measured on the lift ({test})",
                        legendgroup=f"measured-{test}",
                        showlegend=row_index == 1,
                        hovertemplate=f"measured, {test}: {low:g}–{high:g} {unit}<extra></extra>",
                        meta={"role": "measured", "metric": metric},
                    ),
                    row=row_index,
                    col=1,
                )
        fig.update_yaxes(title_text=f"{label} ({unit})", row=row_index, col=1, showgrid=True)
    shown = ", ".join(sorted(tests))
    base_layout(fig, f"Response runs ({shown}): pitch frequency and log decrement against SR")
    fig.update_layout(height=700)
    _ratio_axis(fig)
    fig.update_xaxes(title_text="", row=1, col=1)
    _failed_note(fig, sweeps)
    return fig


# Our response metrics and where thesis_results.json's dynamic_validation keeps each (a key, or a
# key prefix): the thesis model's value at SR 1 and the measured value or range (section 4.1).
VALIDATION_METRIC_KEYS = {
    "pitch_frequency_hz": "pitch_frequency_Hz",
    "log_decrement": "log_decrement",
    "lateral_frequency_hz": "lateral_frequency_Hz",
    "vertical_frequency_hz": "vertical_frequency_Hz",
}


def _validation_value(
    test: dict[str, Any], metric: str
) -> tuple[float | None, tuple[float, float] | None] | None:
    """(thesis model value, measured range) of a dynamic-validation metric, if the thesis has it."""
    key = VALIDATION_METRIC_KEYS.get(metric)
    if key is None:
        return None
    entry = next((v for k, v in test.items() if k.startswith(key)), None)
    if isinstance(entry, list):  # "vertical_frequency_Hz_measured_range": [4.08, 6.75]
        entry = {"measured_range": entry}
    if not isinstance(entry, dict):
        return None
    model = entry.get("thesis_model")
    measured = entry.get("measured_range", entry.get("measured"))
    if isinstance(measured, int | float):
        measured = [measured, measured]
    span = (float(measured[0]), float(measured[1])) if measured else None
    return (float(model) if model is not None else None), span


def validation_targets(test: str) -> dict[str, dict[str, float | None]]:
    """The thesis's section 4.1 values for a response test's metrics, each in the metric's own
    unit: {"pitch_frequency_hz": {"thesis_model": 1.1, "measured_low": 1.08, ...}}."""
    validation = thesis_results()["dynamic_validation"].get(VALIDATION_KEYS.get(test, test), {})
    targets: dict[str, dict[str, float | None]] = {}
    for metric in VALIDATION_METRIC_KEYS:
        found = _validation_value(validation, metric)
        if found is None:
            continue
        model, measured = found
        low, high = measured if measured else (None, None)
        targets[metric] = {"thesis_model": model, "measured_low": low, "measured_high": high}
    return targets


def thesis_threshold(scenario: str, ratio: float, unit: str) -> float | None:
    """The thesis model's threshold at this stiffness ratio, in `unit`, where it gives one."""
    if scenario not in SCENARIOS:
        return None
    xs, ys = thesis_points(scenario, unit)
    return next((y for x, y in zip(xs, ys, strict=True) if math.isclose(x, ratio)), None)


def metric_value(metrics: dict[str, Any], name: str) -> float | None:
    value = metrics.get(name)
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


def finite(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)
