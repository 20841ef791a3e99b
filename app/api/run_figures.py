"""Run figures of stored time series, as in the thesis's Figs. 10-12: platform accelerations x, y, z
in their own panels on one time axis, the input force of a fall arrest, and the pitch frequency
and log decrement marked. Pure functions of stored rows: nothing here simulates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.api.figures import SWEEP_COLOURS, base_layout, finite, metric_value
from sim.limits import InputError

UNIT_SUFFIXES = [
    ("_m_per_s2", "m/s²"),
    ("_m_per_s", "m/s"),
    ("_deg", "deg"),
    ("_mm", "mm"),
    ("_N", "N"),
    ("_m", "m"),
    ("_s", "s"),
    ("_hz", "Hz"),
]
LATERAL_RESPONSE_RATIO = 0.01  # below this a "lateral frequency" is the spectrum of numerical noise
AXIS_NAMES = {"x": "x, longitudinal", "y": "y, lateral", "z": "z, vertical"}


def split_unit(column: str) -> tuple[str, str]:
    """'accel_x_m_per_s2' -> ('accel_x', 'm/s²'); a column without a known suffix has no unit."""
    for suffix, unit in UNIT_SUFFIXES:
        if column.endswith(suffix):
            return column.removesuffix(suffix), unit
    return column, ""


def column_label(column: str) -> str:
    name, unit = split_unit(column)
    if name.startswith("accel_") and name[-1] in AXIS_NAMES:
        text = f"Platform acceleration {AXIS_NAMES[name[-1]]}"
    elif "force" in name.lower():
        text = "Input force" if name.lower() in ("force", "input_force") else name.replace("_", " ")
    else:
        text = name.replace("_", " ")
    return f"{text} ({unit})" if unit else text


def run_figure(
    kind: str,
    target: str,
    stiffness_ratio: float,
    metrics: dict[str, Any] | None,
    columns: Sequence[str],
    data: Sequence[Sequence[Any]],
) -> go.Figure:
    """One run's time series: each acceleration (then force, then anything else) in its own panel,
    sharing the time axis; the pitch frequency and log decrement marked on the x acceleration."""
    if len(columns) < 2:
        raise InputError("columns", list(columns), "a time column and at least one signal")
    time_column = next((c for c in columns if c in ("t_s", "time_s")), columns[0])
    signals = [c for c in columns if c != time_column]
    accels = sorted(c for c in signals if c.startswith("accel_"))
    forces = [c for c in signals if "force" in c.lower() and c not in accels]
    panels = accels + forces + [c for c in signals if c not in accels and c not in forces]
    index = {c: i for i, c in enumerate(columns)}
    t = [_number_or_none(row[index[time_column]]) for row in data]
    fig = make_subplots(
        rows=len(panels),
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.08 - 0.01 * (len(panels) > 3),
        subplot_titles=[column_label(c) for c in panels],
    )
    for row_number, column in enumerate(panels, start=1):
        values = [_number_or_none(row[index[column]]) for row in data]
        _name, unit = split_unit(column)
        fig.add_trace(
            go.Scatter(
                x=t,
                y=values,
                mode="lines",
                name=column_label(column),
                line={"width": 1.3, "color": SWEEP_COLOURS[(row_number - 1) % len(SWEEP_COLOURS)]},
                hovertemplate=f"t %{{x:.3f}} s<br>%{{y:.4g}} {unit}<extra>{column}</extra>",
                meta={"role": "signal", "column": column},
            ),
            row=row_number,
            col=1,
        )
        fig.update_yaxes(title_text=unit or None, row=row_number, col=1, showgrid=True)
    metrics = metrics or {}
    if "accel_x_m_per_s2" in panels:
        _mark_pitch(fig, panels.index("accel_x_m_per_s2") + 1, t, data, index, metrics)
    marks = [
        ("accel_y_m_per_s2", "lateral_frequency_hz", "lateral"),
        ("accel_z_m_per_s2", "vertical_frequency_hz", "vertical"),
    ]
    for column, metric, name in marks:
        if column not in panels or not finite(metrics.get(metric)):
            continue
        ratio = metric_value(metrics, "lateral_to_longitudinal_peak_ratio")
        if name == "lateral" and ratio is not None and ratio < LATERAL_RESPONSE_RATIO:
            text = "no lateral response (peak below 1% of the longitudinal)"
        else:
            text = f"{name} {metrics[metric]:.2f} Hz"
        _panel_note(fig, panels.index(column) + 1, text)
    what = f"{target} response run" if kind == "response" else f"{target} run"
    title = f"{what.capitalize()} at SR {stiffness_ratio:g} (cf. thesis Figs. 10–12)"
    base_layout(fig, title)
    fig.update_layout(height=190 * len(panels) + 150, showlegend=False)
    fig.update_xaxes(title_text="Time (s)", row=len(panels), col=1)
    return fig


def _mark_pitch(
    fig: go.Figure,
    row_number: int,
    t: list[float | None],
    data: Sequence[Sequence[Any]],
    index: dict[str, int],
    metrics: dict[str, Any],
) -> None:
    """Mark the pitch frequency (one line per period from the largest peak) and the log decrement
    (the envelope A exp(-delta f (t - t_peak)) it implies, thesis section 4.1)."""
    frequency = metric_value(metrics, "pitch_frequency_hz")
    decrement = metric_value(metrics, "log_decrement")
    if frequency is None or frequency <= 0:
        return
    cycles = int(metric_value(metrics, "log_decrement_cycles") or 3)
    start = metric_value(metrics, "impact_time_s") or 0.0
    column = index["accel_x_m_per_s2"]
    samples = [
        (ti, float(row[column]))
        for ti, row in zip(t, data, strict=True)
        if ti is not None and ti >= start and finite(row[column])
    ]
    if len(samples) < 8:
        return
    times = np.array([s[0] for s in samples])
    # A centred moving average a quarter pitch period wide keeps the pitch swing and drops the
    # impact spike and the vertical (~7 Hz) ringing, so the peak found is the pitch's.
    width = max(1, int(round(0.25 / frequency / float(np.median(np.diff(times))))))
    smooth = np.convolve([s[1] for s in samples], np.ones(width) / width, mode="same")
    valid = slice(width // 2, len(smooth) - width // 2)
    mean = float(np.mean(smooth[valid]))
    peak_index = int(np.argmax(smooth[valid])) + width // 2
    t_peak, peak = float(times[peak_index]), float(smooth[peak_index])
    amplitude = peak - mean
    t_end = float(times[-1])
    periods = [t_peak + k / frequency for k in range(cycles + 1) if t_peak + k / frequency <= t_end]
    for k, moment in enumerate(periods):
        fig.add_vline(
            x=moment, line={"dash": "dot", "color": "#6b7280", "width": 1}, row=row_number, col=1
        )
        if k == 0:
            fig.add_trace(
                go.Scatter(
                    x=[moment],
                    y=[peak],
                    mode="markers",
                    name="largest pitch peak",
                    marker={"size": 9, "symbol": "circle-open", "color": "#111827"},
                    hovertemplate="pitch peak (smoothed) %{y:.3g} m/s², %{x:.3f} s<extra></extra>",
                    meta={"role": "peak"},
                ),
                row=row_number,
                col=1,
            )
    note = f"pitch {frequency:.2f} Hz (period {1 / frequency:.2f} s, dotted lines)"
    if decrement is not None and amplitude > 0:
        after = times[times >= t_peak]
        envelope = mean + amplitude * np.exp(-decrement * frequency * (after - t_peak))
        fig.add_trace(
            go.Scatter(
                x=after.tolist(),
                y=envelope.tolist(),
                mode="lines",
                name="log-decrement envelope",
                line={"dash": "dash", "color": "#b91c1c", "width": 1.5},
                hovertemplate="envelope of δ %{y:.3g}<extra></extra>",
                meta={"role": "envelope", "log_decrement": decrement},
            ),
            row=row_number,
            col=1,
        )
        note += f"<br>log decrement δ = {decrement:.2f} over {cycles} cycle(s) (red dashes)"
    _panel_note(fig, row_number, note)


def _panel_note(fig: go.Figure, row_number: int, text: str) -> None:
    axis = "" if row_number == 1 else str(row_number)
    fig.add_annotation(
        text=text,
        xref=f"x{axis} domain",
        yref=f"y{axis} domain",
        x=0.99,
        y=0.97,
        xanchor="right",
        yanchor="top",
        showarrow=False,
        align="right",
        bgcolor="rgba(255,255,255,0.85)",
        font={"size": 12},
    )


def _number_or_none(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None
