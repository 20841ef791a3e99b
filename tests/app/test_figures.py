"""The figure builder on stored result rows: what each sweep and run figure must show."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from app.api import dashboard, figures, run_figures
from sim.limits import InputError

PROVENANCE = {
    "code_version": "0.1.0+abc123",
    "params_hash": "0123456789abcdef0123",
    "time_step_s": 0.001,
    "engine": "pybullet 3.2.7",
}


def row(ratio: float, threshold: float | None, unit: str = "deg", **extra: Any) -> dict[str, Any]:
    """A row as GET /api/sweeps/{id}/results returns it (the sim.jobs threshold contract)."""
    base = {
        "stiffness_ratio": ratio,
        "threshold": threshold,
        "unit": unit,
        "simulations": 9,
        "wall_s": 12.5,
        "iso16368_rigid": 8.1,
        "success": threshold is not None,
        "message": "" if threshold is not None else "search did not bracket the threshold",
        "result_id": int(ratio * 100),
        "job_id": 1,
        "reused": False,
        "has_timeseries": False,
        "metrics": None,
        "provenance": PROVENANCE,
    }
    return {**base, **extra}


def traces(fig, role: str) -> list[Any]:
    return [t for t in fig.data if (t.meta or {}).get("role") == role]


def tilt_sweep(sweep_id: int = 1, ratios=(0.2, 0.5, 1, 2, 5, 10), **options) -> figures.SweepData:
    rows = [row(r, 6.5 + 0.1 * math.log(r)) for r in ratios]
    return figures.SweepData(sweep_id, "threshold", "tilt", options, rows)


def test_threshold_figure_draws_each_point_on_a_log_axis_with_unit_and_provenance():
    sweep = tilt_sweep()
    fig = figures.sweeps_figure([sweep])
    (points,) = traces(fig, "sweep")
    assert list(points.x) == [0.2, 0.5, 1, 2, 5, 10]
    assert list(points.y) == [r["threshold"] for r in sweep.rows]
    assert fig.layout.xaxis.type == "log"
    assert fig.layout.yaxis.title.text == "Tilt-table rollover angle (deg)"
    assert "stiffness ratio" in fig.layout.xaxis.title.text.lower()
    assert "Fig. 14" in fig.layout.title.text
    # hover names what produced the point: result id, code version, parameters, step, engine
    first = list(points.customdata[0])
    assert first[0] == 20 and first[3] == PROVENANCE["code_version"]
    assert first[4] == PROVENANCE["params_hash"][:12] and first[6] == PROVENANCE["engine"]
    assert "%{customdata[3]}" in points.hovertemplate and "deg" in points.hovertemplate
    assert first[8] == "–" and "criterion: %{customdata[8]}" in points.hovertemplate


def test_hover_names_the_tip_over_criterion_wrapped():
    criterion = "high-side (+Y) wheels' summed normal force reaches zero (wheel lift-off)"
    sweep = figures.SweepData(1, "threshold", "tilt", {}, [row(1.0, 7.3, criterion=criterion)])
    (points,) = traces(figures.sweeps_figure([sweep]), "sweep")
    cell = points.customdata[0][8]
    assert cell.replace("<br>", " ") == criterion and "<br>" in cell


def test_thesis_values_are_markers_and_the_iso_value_a_line_across():
    fig = figures.sweeps_figure([tilt_sweep()])
    (thesis,) = traces(fig, "thesis")
    assert dict(zip(thesis.x, thesis.y, strict=True)) == {0.2: 6.55, 1.0: 7.21, 10.0: 7.39}
    (iso,) = traces(fig, "iso16368")
    assert list(iso.y) == [8.1, 8.1] and list(iso.x) == [0.05, 20.0]


@pytest.mark.parametrize(
    ("scenario", "unit", "expected"),
    [
        ("lateral", "N", {0.2: 416, 1.0: 518, 10.0: 574}),
        ("curb", "m/s", {1.0: 1.60, 10.0: 1.72}),
        ("pothole", "mm", {0.2: 21.0, 10.0: 28.5}),
        ("pothole", "m", {0.2: 0.021, 10.0: 0.0285}),  # converted into the result's unit
        ("lateral", "kN", {0.2: 0.416, 1.0: 0.518, 10.0: 0.574}),
    ],
)
def test_thesis_markers_per_scenario_in_the_results_unit(scenario, unit, expected):
    sweep = figures.SweepData(1, "threshold", scenario, {}, [row(1.0, 1.0, unit=unit)])
    fig = figures.sweeps_figure([sweep])
    (thesis,) = traces(fig, "thesis")
    got = dict(zip(thesis.x, thesis.y, strict=True))
    assert got.keys() == expected.keys()
    assert all(math.isclose(got[k], v, rel_tol=1e-12) for k, v in expected.items())
    assert fig.layout.yaxis.title.text.endswith(f"({unit})")


def test_fall_arrest_has_no_thesis_values_and_unrelated_units_draw_no_markers():
    fall = figures.SweepData(1, "threshold", "fall-arrest", {}, [row(1.0, 3.2, unit="mm")])
    assert traces(figures.sweeps_figure([fall]), "thesis") == []
    odd = figures.SweepData(1, "threshold", "tilt", {}, [row(1.0, 0.12, unit="m")])
    assert traces(figures.sweeps_figure([odd]), "thesis") == []  # no deg -> m conversion


def test_failed_points_are_not_drawn_but_named():
    sweep = figures.SweepData(4, "threshold", "tilt", {}, [row(0.5, 6.9), row(2.0, None)])
    fig = figures.sweeps_figure([sweep])
    (points,) = traces(fig, "sweep")
    assert list(points.x) == [0.5]
    notes = " ".join(a.text for a in fig.layout.annotations)
    assert "sweep 4, SR 2: search did not bracket the threshold" in notes


def test_points_failing_for_one_reason_are_named_on_one_line():
    rows = [row(r, None, message="threshold scenarios are not implemented yet") for r in (1, 2, 5)]
    fig = figures.sweeps_figure([figures.SweepData(3, "threshold", "tilt", {}, rows)])
    (note,) = fig.layout.annotations
    assert note.text.endswith("sweep 3, SR 1, 2, 5: threshold scenarios are not implemented yet")


def test_overlaid_sweeps_each_get_a_trace_and_share_one_iso_line():
    a, b = tilt_sweep(1), tilt_sweep(2, ratios=(0.3, 3, 20), resolution="coarse")
    fig = figures.sweeps_figure([a, b])
    sweeps_drawn = traces(fig, "sweep")
    assert [t.meta["sweep_id"] for t in sweeps_drawn] == [1, 2]
    assert "resolution coarse" in sweeps_drawn[1].name
    assert sweeps_drawn[0].marker.color != sweeps_drawn[1].marker.color
    (iso,) = traces(fig, "iso16368")
    assert iso.meta["sweep_ids"] == [1, 2]


def test_overlay_refuses_mixed_scenarios_kinds_and_units():
    lateral = figures.SweepData(2, "threshold", "lateral", {}, [row(1.0, 500, unit="N")])
    with pytest.raises(InputError, match="one scenario"):
        figures.sweeps_figure([tilt_sweep(), lateral])
    response = figures.SweepData(3, "response", "curb", {}, [])
    with pytest.raises(InputError, match="one kind"):
        figures.sweeps_figure([tilt_sweep(), response])
    radians = figures.SweepData(4, "threshold", "tilt", {}, [row(1.0, 0.12, unit="rad")])
    with pytest.raises(InputError, match="share a unit"):
        figures.sweeps_figure([tilt_sweep(), radians])


def response_row(ratio: float, frequency: float, decrement: float) -> dict[str, Any]:
    metrics = {"pitch_frequency_hz": frequency, "log_decrement": decrement}
    return row(ratio, None, unit=None, success=True, message="ok", metrics=metrics)


def test_response_sweep_draws_pitch_frequency_and_log_decrement_with_thesis_values():
    rows = [response_row(0.5, 0.8, 0.9), response_row(1.0, 1.16, 0.84)]
    fig = figures.sweeps_figure([figures.SweepData(7, "response", "curb", {}, rows)])
    frequency, decrement = traces(fig, "sweep")
    assert frequency.meta["metric"] == "pitch_frequency_hz" and list(frequency.y) == [0.8, 1.16]
    assert decrement.meta["metric"] == "log_decrement" and list(decrement.y) == [0.9, 0.84]
    thesis = {t.meta["metric"]: (list(t.x), list(t.y)) for t in traces(fig, "thesis")}
    assert thesis == {"pitch_frequency_hz": ([1.0], [1.1]), "log_decrement": ([1.0], [0.36])}
    band = next(t for t in traces(fig, "measured") if t.meta["metric"] == "pitch_frequency_hz")
    assert min(band.y) == 1.08 and max(band.y) == 1.25
    assert fig.layout.yaxis.title.text == "Pitch frequency (Hz)"


def damped_series(frequency: float, decrement: float, duration: float = 6.0, rate: float = 200):
    """A pitch-like damped sine in x with an impact spike, flat y, 1 g in z."""
    rows = []
    for i in range(int(duration * rate)):
        t = i / rate
        x = math.exp(-decrement * frequency * t) * math.sin(2 * math.pi * frequency * t)
        x += 4.0 if i == 3 else 0.0  # an impact spike that must not be taken for the pitch peak
        rows.append([t, x, 0.0, 9.81])
    return ["t_s", "accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2"], rows


def test_run_figure_has_three_acceleration_panels_with_units():
    columns, data = damped_series(1.0, 0.3)
    fig = run_figures.run_figure("response", "curb", 1.0, {}, columns, data)
    signals = traces(fig, "signal")
    assert [t.meta["column"] for t in signals] == columns[1:]
    assert [len(t.y) for t in signals] == [len(data)] * 3
    titles = [a.text for a in fig.layout.annotations]
    assert "Platform acceleration x, longitudinal (m/s²)" in titles
    assert "Platform acceleration z, vertical (m/s²)" in titles
    assert fig.layout.xaxis3.title.text == "Time (s)"


def test_run_figure_marks_frequency_and_log_decrement_where_the_signal_has_them():
    frequency, decrement = 1.25, 0.4
    columns, data = damped_series(frequency, decrement)
    metrics = {"pitch_frequency_hz": frequency, "log_decrement": decrement, "impact_time_s": 0.0,
               "log_decrement_cycles": 3.0}  # fmt: skip
    fig = run_figures.run_figure("response", "curb", 1.0, metrics, columns, data)
    period_lines = [s.x0 for s in fig.layout.shapes if s.type == "line"]
    assert len(period_lines) == 4
    steps = [b - a for a, b in zip(period_lines, period_lines[1:], strict=False)]
    assert all(math.isclose(step, 1 / frequency) for step in steps)
    # the first line sits on the largest pitch peak (tan(2 pi f t) = 2 pi / delta), not the spike
    first_peak = math.atan(2 * math.pi / decrement) / (2 * math.pi * frequency)
    assert period_lines[0] == pytest.approx(first_peak, abs=0.02)
    (envelope,) = traces(fig, "envelope")

    def at(t: float) -> float:
        return envelope.y[min(range(len(envelope.x)), key=lambda i: abs(envelope.x[i] - t))]

    y0, y1, y2 = (at(envelope.x[0] + k / frequency) for k in range(3))
    ratio = (y1 - y2) / (y0 - y1)  # per period the swing about the mean shrinks by e^-delta
    assert ratio == pytest.approx(math.exp(-decrement), rel=0.05)  # one period: e^-delta
    notes = " ".join(a.text for a in fig.layout.annotations)
    assert "1.25 Hz" in notes and "δ = 0.40" in notes


def test_run_figure_adds_the_input_force_of_a_fall_arrest():
    columns, data = damped_series(1.0, 0.3, duration=1.0)
    columns = [*columns, "input_force_N"]
    data = [[*r, 1000.0 * r[0]] for r in data]
    fig = run_figures.run_figure("threshold", "fall-arrest", 0.5, None, columns, data)
    assert [t.meta["column"] for t in traces(fig, "signal")][-1] == "input_force_N"
    assert "Input force (N)" in [a.text for a in fig.layout.annotations]
    assert traces(fig, "envelope") == []  # no metrics: nothing is marked


def test_figures_serialise_to_plain_json():
    fig = figures.sweeps_figure([tilt_sweep()])
    parsed = json.loads(fig.to_json())
    assert parsed["data"][0]["x"] == [0.2, 0.5, 1, 2, 5, 10]  # lists, not base64 typed arrays
    with pytest.raises(InputError):
        run_figures.run_figure("response", "curb", 1.0, {}, ["t_s"], [[0.0]])


def test_warm_up_builds_every_kind_of_figure():
    dashboard.warm_up()  # raises if any builder breaks on a minimal row
