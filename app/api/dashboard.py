"""Routes the dashboard needs beyond the sweep API: input limits, figures, the local plotly.js.

Figures are Plotly figure JSON built by app.api.figures from stored rows; the page only draws them.
"""

from __future__ import annotations

import math
from pathlib import Path as FilePath
from typing import Annotated, Any

import plotly
from fastapi import APIRouter, Query, Response
from fastapi.responses import FileResponse
from pydantic import BaseModel, Field

from app.api import figures, run_figures
from app.api.deps import SessionsDep
from app.api.routes import ERROR_RESPONSES, RowId, result_rows
from app.api.schemas import BODY_FIELDS, COUNT_RANGES, FIELD_RANGES, MAX_FORCE_CSV_CHARS
from app.store import sweeps
from app.store.db import transaction
from sim import limits
from sim.limits import InputError

router = APIRouter(prefix="/api", responses=ERROR_RESPONSES)
assets = APIRouter(include_in_schema=False)
MAX_OVERLAID_SWEEPS = 8
PLOTLY_JS = FilePath(plotly.__file__).parent / "package_data" / "plotly.min.js"
RESOLUTIONS = ["coarse", "normal", "fine"]
# Where each option is read: the threshold scenarios and response tests whose simulations use it.
# The form offers an option only there. SweepIn refuses drop_height_m, force_csv,
# absorber_force_n, speed_m_per_s, push and duration_s elsewhere; sim.scenarios refuses an option a
# scenario does not use.
ALL_SCENARIOS = list(limits.SCENARIOS)
ALL_TESTS = list(limits.RESPONSE_TESTS)
OPTION_SCOPES: dict[str, dict[str, list[str]]] = {
    "platform_height_m": {"threshold": ALL_SCENARIOS, "response": []},
    "loads": {"threshold": ALL_SCENARIOS, "response": []},
    "time_step_s": {"threshold": ALL_SCENARIOS, "response": ALL_TESTS},
    "resolution": {"threshold": ALL_SCENARIOS, "response": []},
    "speed_m_per_s": {"threshold": ["pothole"], "response": ALL_TESTS},
    "drop_height_m": {"threshold": ["fall-arrest"], "response": []},
    "force_csv": {"threshold": ["fall-arrest"], "response": []},
    "absorber_force_n": {"threshold": ["fall-arrest"], "response": []},
    "duration_s": {"threshold": [], "response": ALL_TESTS},
    "push": {"threshold": ["lateral"], "response": []},
}


class RangeOut(BaseModel):
    low: float
    high: float
    unit: str
    text: str


class LimitsOut(BaseModel):
    """Everything the page validates against: the same numbers and wording as the API's 422s."""

    ranges: dict[str, RangeOut]
    counts: dict[str, RangeOut]
    scenarios: list[str]
    response_tests: list[str]
    resolutions: list[str]
    resolution_help: str
    choices: dict[str, list[str]] = Field(description="the allowed values of each choice option")
    push_help: str
    options: dict[str, dict[str, list[str]]]
    fields: dict[str, list[str]]
    max_overlaid_sweeps: int
    max_force_csv_chars: int
    messages: dict[str, str]


class FigureOut(BaseModel):
    """A Plotly figure (`Plotly.newPlot(element, figure.data, figure.layout)`)."""

    data: list[dict[str, Any]]
    layout: dict[str, Any]


def _range(r: limits.Range) -> RangeOut:
    return RangeOut(low=r.low, high=r.high, unit=r.unit, text=r.describe())


def figure_response(fig: Any) -> Response:
    return Response(fig.to_json(), media_type="application/json")


@router.get("/limits", response_model=LimitsOut)
def read_limits() -> LimitsOut:
    """Allowed ranges of every sweep input (from sim.limits) and the 422 message formats."""
    return LimitsOut(
        ranges={name: _range(r) for name, r in FIELD_RANGES.items()},
        counts={name: _range(r) for name, r in COUNT_RANGES.items()},
        scenarios=list(limits.SCENARIOS),
        response_tests=list(limits.RESPONSE_TESTS),
        resolutions=RESOLUTIONS,
        resolution_help=limits.RESOLUTION_HELP,
        choices={"resolution": RESOLUTIONS, "push": list(limits.PUSHES)},
        push_help=limits.PUSH_HELP,
        options=OPTION_SCOPES,
        fields=BODY_FIELDS,
        max_overlaid_sweeps=MAX_OVERLAID_SWEEPS,
        max_force_csv_chars=MAX_FORCE_CSV_CHARS,
        messages={
            "range": "{field}={value} is outside the allowed range {allowed}",
            "count": "{field} must have {allowed} items (got {count})",
        },
    )


def _sweep_data(sweep_ids: list[int], sessions: SessionsDep) -> list[figures.SweepData]:
    with transaction(sessions) as session:
        out = []
        for sweep_id in sweep_ids:
            sweep = sweeps.get_sweep(session, sweep_id)
            rows = [r.model_dump() for r in result_rows(session, sweep_id)]
            out.append(figures.SweepData(sweep.id, sweep.kind, sweep.scenario, sweep.options, rows))
        return out


@router.get("/sweeps/{sweep_id}/figure", response_model=FigureOut)
def sweep_figure(sweep_id: RowId, sessions: SessionsDep) -> Response:
    """The sweep's threshold against stiffness ratio (thesis Figs. 14-22) as Plotly JSON."""
    return figure_response(figures.sweeps_figure(_sweep_data([sweep_id], sessions)))


@router.get("/figures/sweeps", response_model=FigureOut)
def overlaid_sweeps_figure(
    sessions: SessionsDep,
    ids: Annotated[
        list[int],
        Query(min_length=1, max_length=MAX_OVERLAID_SWEEPS, description="sweep ids to overlay"),
    ],
) -> Response:
    """Several sweeps of one scenario (or response test kind) in one figure."""
    for position, sweep_id in enumerate(ids):
        if not 1 <= sweep_id <= 2**31 - 1:
            raise InputError(f"ids[{position}]", sweep_id, "1..2147483647")
    unique = list(dict.fromkeys(ids))
    return figure_response(figures.sweeps_figure(_sweep_data(unique, sessions)))


@router.get("/results/{result_id}/figure", response_model=FigureOut)
def result_figure(result_id: RowId, sessions: SessionsDep) -> Response:
    """A run's stored time series (accelerations x, y, z; input force) as in thesis Figs. 10-12."""
    with transaction(sessions) as session:
        result = sweeps.get_result(session, result_id)
        series = sweeps.get_timeseries(session, result_id)
        payload = result.payload or {}
        target = payload.get("test") or payload.get("scenario") or "?"
        fig = run_figures.run_figure(
            result.kind,
            str(target),
            result.stiffness_ratio,
            payload.get("metrics"),
            series.columns,
            series.data,
        )
    return figure_response(fig)


def warm_up() -> None:
    """Build one small figure of each kind, so plotly's lazily imported validators are loaded
    before the first page asks (the first build otherwise costs ~0.3 s more)."""
    metrics = {"pitch_frequency_hz": 1.0, "log_decrement": 0.5}
    row = {"stiffness_ratio": 1.0, "threshold": 7.0, "unit": "deg", "iso16368_rigid": 8.0,
           "success": True, "metrics": metrics}  # fmt: skip
    figures.sweeps_figure([figures.SweepData(0, "threshold", "tilt", {}, [row])]).to_json()
    figures.sweeps_figure([figures.SweepData(0, "response", "curb", {}, [row])]).to_json()
    columns = ["t_s", "accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2"]
    data = [[i / 200, math.sin(i / 20), 0.0, 9.81] for i in range(400)]
    run_figures.run_figure("response", "curb", 1.0, metrics, columns, data).to_json()


@assets.get("/vendor/plotly.min.js")
def plotly_js() -> FileResponse:
    """The plotly.js bundled with the installed plotly package (no CDN: labs are often offline)."""
    return FileResponse(
        PLOTLY_JS,
        media_type="text/javascript",
        headers={"Cache-Control": "public, max-age=3600"},
    )
