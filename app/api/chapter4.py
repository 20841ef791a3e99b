"""The thesis's Chapter 4 at a glance: the five tip-over scenarios side by side, from stored sweeps.

Seven readings make the chapter: tilt, the lateral force as a slow ramp and as a held step, curb,
pothole, and the fall arrest at both drops. Each is drawn from the newest stored threshold sweep
run at the thesis's conditions (no option but the search resolution, and the reading's own push or
drop height), beside the thesis's values and the ISO 16368 rigid-body value. `batch` is the body
that queues all seven at the thesis's six ratios; the dashboard's Chapter 4 page posts it to
POST /api/batches. Nothing here simulates.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import plotly.graph_objects as go
from fastapi import APIRouter, Query, Response
from plotly.subplots import make_subplots
from pydantic import BaseModel, Field
from sqlalchemy.orm import Session

from app.api import figures
from app.api.dashboard import FigureOut, figure_response
from app.api.deps import SessionsDep
from app.api.routes import CSV_RESPONSE, ERROR_RESPONSES, result_rows
from app.store import sweeps
from app.store.db import transaction
from app.store.models import Sweep
from sim.limits import PLATFORM_HEIGHT_M, STIFFNESS_RATIO

router = APIRouter(prefix="/api", responses=ERROR_RESPONSES)

THESIS_RATIOS = [0.2, 0.5, 1.0, 2.0, 5.0, 10.0]  # the thesis's sweep (3.8)
SEARCHED = 500  # newest sweeps looked through for each reading's match
ACTIVE = {"queued", "running"}
PANEL_HEIGHT_PX = 300
PRIMARY, SECOND = figures.SWEEP_COLOURS[0], figures.SWEEP_COLOURS[1]


# the conditions of thesis 3.8, which a sweep may also state explicitly: full height, the 1 ms
# step, and the rated loads on (the fall arrest: unloaded; sim.scenarios.common.DEFAULT_LOADS)
MISSING = object()
THESIS_CONDITIONS: dict[str, Any] = {"platform_height_m": PLATFORM_HEIGHT_M.high,
                                     "time_step_s": 1e-3}  # fmt: skip


@dataclass(frozen=True)
class Reading:
    """One curve of the chapter: a scenario and the options that make it this reading."""

    key: str
    scenario: str
    label: str
    options: tuple[tuple[str, Any], ...] = ()  # besides the resolution, exactly these
    defaults: tuple[tuple[str, Any], ...] = ()  # what an absent option means
    second: bool = False  # the panel's second curve (drawn in the second colour)

    def _normal(self, options: dict[str, Any]) -> dict[str, Any]:
        """The options that make a difference: without the resolution, and without any given at
        the value it means when absent (the thesis's conditions, the reading's defaults)."""
        absent = {
            **THESIS_CONDITIONS,
            "loads": self.scenario != "fall-arrest",
            **dict(self.defaults),
        }
        return {
            k: v for k, v in options.items() if k != "resolution" and absent.get(k, MISSING) != v
        }

    def matches(self, sweep: Sweep) -> bool:
        if sweep.kind != "threshold" or sweep.scenario != self.scenario:
            return False
        return self._normal(sweep.options or {}) == self._normal(dict(self.options))


READINGS = [
    Reading("tilt", "tilt", "tilt table"),
    Reading("lateral-ramp", "lateral", "lateral force, slow ramp", defaults=(("push", "ramp"),)),
    Reading(
        "lateral-step",
        "lateral",
        "lateral force, held step",
        (("push", "step"),),
        (("push", "ramp"),),
        second=True,
    ),
    Reading("curb", "curb", "curb impact"),
    Reading("pothole", "pothole", "pothole"),
    Reading(
        "fall-arrest-1.83",
        "fall-arrest",
        "fall arrest, 1.83 m drop",
        defaults=(("drop_height_m", 1.83),),
    ),
    Reading(
        "fall-arrest-3.35",
        "fall-arrest",
        "fall arrest, 3.35 m drop",
        (("drop_height_m", 3.35),),
        (("drop_height_m", 1.83),),
        second=True,
    ),
]
PANELS = ["tilt", "lateral", "curb", "pothole", "fall-arrest"]


def preset_batch(resolution: str | None = None) -> dict[str, Any]:
    """POST /api/batches body: every reading at the thesis's six ratios."""
    out = []
    for reading in READINGS:
        options = dict(reading.options)
        if resolution:
            options["resolution"] = resolution
        out.append(
            {
                "kind": "threshold",
                "scenario": reading.scenario,
                "stiffness_ratios": THESIS_RATIOS,
                "options": options,
            }
        )
    return {"sweeps": out}


class PointOut(BaseModel):
    stiffness_ratio: float
    threshold: float = Field(description="in the reading's unit")
    thesis: float | None = Field(description="the thesis model's value at this ratio, same unit")
    vs_thesis_pct: float | None = Field(description="(ours - thesis) / thesis, per cent")
    iso16368_rigid: float | None = Field(description="the rigid-body value, same unit")
    result_id: int


class ReadingOut(BaseModel):
    key: str
    scenario: str
    label: str
    options: dict[str, Any] = Field(description="the options that make this reading")
    sweep_id: int | None = Field(description="the newest matching sweep; null: none stored yet")
    status: str | None
    resolution: str | None = Field(description="that sweep's search resolution (null: normal)")
    pending_sweep_id: int | None = Field(
        description="a newer matching sweep still queued or running (shown once it has a result)"
    )
    unit: str | None
    points: list[PointOut]
    sr_0_2_vs_sr_1_pct: float | None = Field(
        description="what worn (softer) base connections do: ours at SR 0.2 against SR 1"
    )
    thesis_sr_0_2_vs_sr_1_pct: float | None = Field(description="the same from the thesis's values")
    sr_10_vs_sr_1_pct: float | None = Field(description="stiffer: ours at SR 10 against SR 1")
    thesis_sr_10_vs_sr_1_pct: float | None = Field(description="the same from the thesis's values")


class Chapter4Out(BaseModel):
    """Each reading's newest sweep at the thesis's conditions, and the batch that queues them."""

    readings: list[ReadingOut]
    batch: dict[str, Any] = Field(description="POST /api/batches body for all seven readings")
    stiffness_ratios: list[float]


@dataclass
class Chosen:
    reading: Reading
    sweep: Sweep | None
    status: str | None
    data: figures.SweepData | None
    pending_sweep_id: int | None


def _choose(session: Session) -> list[Chosen]:
    """Each reading's newest matching sweep with a result (else its newest matching sweep), and
    a newer matching sweep still queued or running, if there is one."""
    newest = sweeps.list_sweeps(session, limit=SEARCHED)
    matching = {r.key: [s for s in newest if r.matches(s)] for r in READINGS}
    counts = sweeps.progress(session, [s.id for m in matching.values() for s in m])
    out = []
    for reading in READINGS:
        candidates = matching[reading.key]
        chosen = next((s for s in candidates if counts[s.id].done), None)
        if chosen is None and candidates:
            chosen = candidates[0]
        if chosen is None:
            out.append(Chosen(reading, None, None, None, None))
            continue
        pending = next(
            (
                s.id
                for s in candidates
                if s.id > chosen.id and sweeps.sweep_status(s, counts[s.id]) in ACTIVE
            ),
            None,
        )
        status = sweeps.sweep_status(chosen, counts[chosen.id])
        rows = [r.model_dump() for r in result_rows(session, chosen.id)]
        data = figures.SweepData(chosen.id, chosen.kind, chosen.scenario, chosen.options, rows)
        out.append(Chosen(reading, chosen, status, data, pending))
    return out


def _ok_rows(data: figures.SweepData | None) -> list[dict[str, Any]]:
    if data is None:
        return []
    return [r for r in data.rows if r.get("success") and figures.finite(r.get("threshold"))]


def _reading_out(chosen: Chosen) -> ReadingOut:
    reading, sweep = chosen.reading, chosen.sweep
    rows = _ok_rows(chosen.data)
    unit = next((r["unit"] for r in rows if r.get("unit")), None)
    points = []
    for r in rows:
        ratio, value = float(r["stiffness_ratio"]), float(r["threshold"])
        thesis = figures.thesis_threshold(reading.scenario, ratio, unit or "")
        points.append(
            PointOut(
                stiffness_ratio=ratio,
                threshold=value,
                thesis=thesis,
                vs_thesis_pct=None if not thesis else 100 * (value - thesis) / abs(thesis),
                iso16368_rigid=r.get("iso16368_rigid"),
                result_id=int(r["result_id"]),
            )
        )
    ours: dict[float, float | None] = {p.stiffness_ratio: p.threshold for p in points}

    def change(values: dict[float, float | None], ratio: float) -> float | None:
        at, unit_value = values.get(ratio), values.get(1.0)
        return None if at is None or not unit_value else 100 * (at - unit_value) / abs(unit_value)

    theirs = {
        r: figures.thesis_threshold(
            reading.scenario, r, unit or figures.SCENARIOS[reading.scenario].thesis_unit
        )
        for r in (0.2, 1.0, 10.0)
    }
    return ReadingOut(
        sr_0_2_vs_sr_1_pct=change(ours, 0.2),
        thesis_sr_0_2_vs_sr_1_pct=change(theirs, 0.2),
        sr_10_vs_sr_1_pct=change(ours, 10.0),
        thesis_sr_10_vs_sr_1_pct=change(theirs, 10.0),
        key=reading.key,
        scenario=reading.scenario,
        label=reading.label,
        options=dict(reading.options),
        sweep_id=None if sweep is None else sweep.id,
        status=chosen.status,
        resolution=None if sweep is None else (sweep.options or {}).get("resolution"),
        unit=unit,
        points=points,
        pending_sweep_id=chosen.pending_sweep_id,
    )


def chapter4_figure(chosen: list[Chosen], columns: int = 3) -> go.Figure:
    """Five panels (thesis Figs. 14-22): each reading's threshold against SR, the thesis's values
    as open diamonds, the rigid-body value dashed in its reading's colour. On 2 or 3 columns
    the legend takes the sixth cell; on 1 (a phone) it goes below the panels."""
    grid_rows = len(PANELS) if columns == 1 else math.ceil(6 / columns)
    cells: list[list[dict[str, Any] | None]] = [
        [{} if r * columns + c < len(PANELS) else None for c in range(columns)]
        for r in range(grid_rows)
    ]
    titles = [
        f"{figures.SCENARIOS[s].label} (Fig. {figures.SCENARIOS[s].thesis_figure})" for s in PANELS
    ]
    fig = make_subplots(
        rows=grid_rows,
        cols=columns,
        subplot_titles=titles,
        horizontal_spacing=0.08 if columns == 3 else 0.12,
        vertical_spacing=0.32 / grid_rows,
        specs=cells,
    )
    legend_shown: set[str] = set()

    def once(name: str) -> bool:
        new = name not in legend_shown
        legend_shown.add(name)
        return new

    fig.update_annotations(font_size=13)  # the panels' titles
    for index, scenario in enumerate(PANELS):
        row, col = divmod(index, columns)
        where = {"row": row + 1, "col": col + 1}
        panel = [c for c in chosen if c.reading.scenario == scenario]
        units = {r["unit"] for c in panel for r in _ok_rows(c.data) if r.get("unit")}
        unit = units.pop() if len(units) == 1 else figures.SCENARIOS[scenario].thesis_unit
        # plotly.js leaves a subplot without a trace undrawn: an empty trace keeps the axes
        fig.add_trace(
            go.Scatter(x=[], y=[], showlegend=False, hoverinfo="skip", meta={"role": "axes"}),
            **where,
        )
        drawn = False
        for c in panel:
            rows = _ok_rows(c.data)
            if not rows or c.sweep is None:
                continue
            drawn = True
            colour = SECOND if c.reading.second else PRIMARY
            name = f"{c.reading.label}: sweep {c.sweep.id}" + (
                f" ({c.status})" if c.status != "done" else ""
            )
            fig.add_trace(
                go.Scatter(
                    x=[float(r["stiffness_ratio"]) for r in rows],
                    y=[float(r["threshold"]) for r in rows],
                    customdata=[figures.provenance_cells(r) for r in rows],
                    hovertemplate=figures.hover("threshold", unit, name),
                    mode="lines+markers",
                    name=name,
                    legendgroup=c.reading.key,
                    marker={"size": 7, "color": colour},
                    line={"color": colour, "width": 2},
                    meta={"role": "sweep", "reading": c.reading.key, "sweep_id": c.sweep.id},
                ),
                **where,
            )
            rigid = {
                float(r["iso16368_rigid"]) for r in rows if r.get("iso16368_rigid") is not None
            }
            if len(rigid) == 1:
                value = rigid.pop()
                fig.add_trace(
                    go.Scatter(
                        x=[STIFFNESS_RATIO.low, STIFFNESS_RATIO.high],
                        y=[value, value],
                        mode="lines",
                        name="ISO 16368 rigid (dashed, its reading's colour)",
                        legendgroup="iso",
                        showlegend=once("iso"),
                        line={"color": colour, "dash": "dash", "width": 1.2},
                        hovertemplate=f"{c.reading.label}: ISO 16368 rigid-body value "
                        f"%{{y:.4g}} {unit}<extra></extra>",
                        meta={"role": "iso16368", "reading": c.reading.key},
                    ),
                    **where,
                )
        thesis = figures.thesis_trace(scenario, unit, figures.THESIS_NAME, size=11)
        if thesis is not None:
            thesis.update(legendgroup="thesis", showlegend=once("thesis"))
            fig.add_trace(thesis, **where)
        if not drawn:
            axis = "" if index == 0 else str(index + 1)
            fig.add_annotation(
                text="no result stored yet",
                xref=f"x{axis} domain",
                yref=f"y{axis} domain",
                x=0.5,
                y=0.5,
                showarrow=False,
                font={"color": "#6b7280"},
            )
        fig.update_yaxes(title_text=unit or "mm", showgrid=True, **where)
    figures.base_layout(fig, "Thesis Chapter 4: tip-over thresholds against stiffness ratio")
    fig.update_xaxes(
        type="log",
        tickvals=figures.RATIO_TICKS[1:-1],
        ticktext=[f"{t:g}" for t in figures.RATIO_TICKS[1:-1]],
        range=[math.log10(0.15), math.log10(13)],
        showgrid=True,
    )
    for index in range(len(PANELS)):  # an SR title under each panel with nothing below it
        row, col = divmod(index, columns)
        if index + columns >= len(PANELS):
            fig.update_xaxes(title_text="SR (–)", row=row + 1, col=col + 1)
    if columns == 1:
        legend = {"orientation": "h", "x": 0, "y": -0.03, "yanchor": "top"}
    else:  # in the empty last cell
        legend = {"orientation": "v", "x": 1 - 1 / columns + 0.02, "y": 1 / grid_rows - 0.02,
                  "xanchor": "left", "yanchor": "top"}  # fmt: skip
    fig.update_layout(
        height=PANEL_HEIGHT_PX * grid_rows + (260 if columns == 1 else 120),
        legend=legend,
        margin={"l": 60, "r": 20, "t": 80, "b": 50},
        font={"size": 12},
    )
    return fig


CSV_COLUMNS = [
    "reading", "scenario", "sweep_id", "resolution", "stiffness_ratio", "threshold", "unit",
    "thesis", "vs_thesis_pct", "iso16368_rigid", "result_id",
]  # fmt: skip


@router.get("/chapter4", response_model=Chapter4Out, responses=CSV_RESPONSE)
def read_chapter4(
    sessions: SessionsDep,
    resolution: Annotated[
        str | None,
        Query(pattern="^(coarse|normal|fine)$", description="the preset batch's resolution"),
    ] = None,
    format: Literal["json", "csv"] = "json",
) -> Any:
    """Each of the seven readings' newest sweep at the thesis's conditions, point by point beside
    the thesis's values, and the batch body that queues all of them at SR 0.2-10. `?format=csv`:
    a row a point, each with the result id whose provenance GET /api/results/{id} gives."""
    with transaction(sessions) as session:
        chosen = _choose(session)
        readings = [_reading_out(c) for c in chosen]
    if format == "json":
        return Chapter4Out(
            readings=readings, batch=preset_batch(resolution), stiffness_ratios=THESIS_RATIOS
        )
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS)
    writer.writeheader()
    for reading in readings:
        for point in reading.points:
            writer.writerow(
                {
                    "reading": reading.key,
                    "scenario": reading.scenario,
                    "sweep_id": reading.sweep_id,
                    "resolution": reading.resolution or "normal",
                    "unit": reading.unit,
                    **point.model_dump(),
                }
            )
    headers = {"Content-Disposition": 'attachment; filename="chapter4.csv"'}
    return Response(buffer.getvalue(), media_type="text/csv", headers=headers)


@router.get("/figures/chapter4", response_model=FigureOut)
def chapter4_figure_route(
    sessions: SessionsDep,
    columns: Annotated[int, Query(ge=1, le=3, description="panels per row (1 on a phone)")] = 3,
) -> Response:
    """The five scenarios' panels (thesis Figs. 14-22) as Plotly JSON."""
    with transaction(sessions) as session:
        fig = chapter4_figure(_choose(session), columns)
    return figure_response(fig)
