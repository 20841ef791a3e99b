"""Routes under /api: sweeps, batches, results, time series, health. Enqueue and read only."""

from __future__ import annotations

import csv
import io
import json
from typing import Annotated, Any, Literal

from fastapi import APIRouter, File, Path, Query, Response, UploadFile, status
from sqlalchemy.orm import Session

from app.api import figures
from app.api.deps import SessionsDep, SettingsDep, TokenDep
from app.api.schemas import (
    MAX_FORCE_CSV_CHARS,
    BatchIn,
    BatchOut,
    ErrorOut,
    ForceHistoryOut,
    HealthOut,
    PointOut,
    ProgressOut,
    ResultOut,
    StoredResultOut,
    SweepIn,
    SweepOut,
    TimeseriesOut,
    ValidationTargetOut,
    parse_force_csv,
)
from app.settings import Settings
from app.store import migrate, queue, sweeps
from app.store.db import transaction
from app.store.models import Result, Sweep
from app.store.versions import physics_code_version
from sim.limits import InputError

ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorOut, "description": text}
    for code, text in [
        (400, "malformed request body (not JSON or not UTF-8)"),
        (401, "missing or wrong API token (write routes, when the server has one)"),
        (404, "no such sweep, batch or result"),
        (409, "conflicts with the sweep's state"),
        (413, "request body too large"),
        (503, "database unavailable or at another schema revision"),
    ]
}
router = APIRouter(prefix="/api", responses=ERROR_RESPONSES)
RowId = Annotated[int, Path(ge=1, le=2**31 - 1, description="row id")]
CSV_COLUMNS = [
    "stiffness_ratio", "threshold", "unit", "simulations", "wall_s", "iso16368_rigid",
    "success", "message", "result_id", "job_id", "reused", "metrics", "provenance",
]  # fmt: skip
CSV_RESPONSE: dict[int | str, dict[str, Any]] = {
    200: {"content": {"text/csv": {"schema": {"type": "string"}}}}
}


def code_version(settings: Settings) -> str:
    return settings.code_version or physics_code_version()


def _request(body: SweepIn) -> sweeps.SweepRequest:
    options = body.options.model_dump(exclude_none=True)
    return sweeps.SweepRequest(body.kind, body.target, body.stiffness_ratios, options)


def _sweep_out(session: Session, items: list[Sweep]) -> list[SweepOut]:
    counts = sweeps.progress(session, [s.id for s in items])
    ratios = sweeps.stiffness_ratios(session, [s.id for s in items])
    out = []
    for sweep in items:
        p = counts.get(sweep.id, sweeps.Progress())
        out.append(
            SweepOut(
                id=sweep.id,
                status=sweeps.sweep_status(sweep, p),  # type: ignore[arg-type]
                kind=sweep.kind,
                scenario=sweep.scenario,
                batch_id=sweep.batch_id,
                options=sweep.options,
                stiffness_ratios=ratios.get(sweep.id, []),
                progress=ProgressOut(**p.__dict__),
                created_at=sweep.created_at,
                cancelled_at=sweep.cancelled_at,
            )
        )
    return out


def _stored_fields(result: Result, has_series: bool) -> dict[str, Any]:
    """What a stored result row says, as both ResultOut and StoredResultOut name it."""
    payload = result.payload
    return {
        "result_id": result.id,
        "threshold": result.threshold,
        "unit": result.unit,
        "simulations": result.simulations,
        "wall_s": result.wall_s,
        "iso16368_rigid": result.iso16368_rigid,
        "success": result.success,
        "message": result.message,
        "has_timeseries": has_series,
        "metrics": payload.get("metrics"),
        "criterion": payload.get("criterion"),
        "details": payload.get("details"),
        "provenance": payload.get("provenance"),
    }


def result_rows(session: Session, sweep_id: int) -> list[ResultOut]:
    """The computed points of a sweep in stiffness-ratio order (also drawn by app.api.figures)."""
    return [
        ResultOut(
            stiffness_ratio=job.stiffness_ratio,
            job_id=job.id,
            reused=job.reused,
            **_stored_fields(result, has_series),
        )
        for job, result, has_series in sweeps.sweep_points(session, sweep_id)
        if result is not None
    ]


@router.post("/sweeps", status_code=status.HTTP_201_CREATED, response_model=SweepOut)
def submit_sweep(body: SweepIn, sessions: SessionsDep, settings: SettingsDep, _: TokenDep):
    """Queue one job per stiffness ratio; points already computed are reused at once."""
    with transaction(sessions, write=True) as session:
        sweep = sweeps.create_sweep(
            session,
            _request(body),
            code_version=code_version(settings),
            max_attempts=settings.max_attempts,
        )
        return _sweep_out(session, [sweep])[0]


@router.post("/batches", status_code=status.HTTP_201_CREATED, response_model=BatchOut)
def submit_batch(body: BatchIn, sessions: SessionsDep, settings: SettingsDep, _: TokenDep):
    """Many sweeps in one request, all queued in one transaction."""
    with transaction(sessions, write=True) as session:
        batch, items = sweeps.create_batch(
            session,
            [_request(s) for s in body.sweeps],
            code_version=code_version(settings),
            max_attempts=settings.max_attempts,
        )
        return BatchOut(id=batch.id, created_at=batch.created_at, sweeps=_sweep_out(session, items))


@router.get("/batches/{batch_id}", response_model=BatchOut)
def read_batch(batch_id: RowId, sessions: SessionsDep):
    with transaction(sessions) as session:
        batch, items = sweeps.get_batch(session, batch_id)
        return BatchOut(id=batch.id, created_at=batch.created_at, sweeps=_sweep_out(session, items))


@router.get("/sweeps", response_model=list[SweepOut])
def list_sweeps(
    sessions: SessionsDep,
    limit: int = Query(100, ge=1, le=1000),
    offset: int = Query(0, ge=0, le=10**9),
):
    with transaction(sessions) as session:
        return _sweep_out(session, sweeps.list_sweeps(session, limit=limit, offset=offset))


@router.get("/sweeps/{sweep_id}", response_model=SweepOut)
def read_sweep(sweep_id: RowId, sessions: SessionsDep):
    with transaction(sessions) as session:
        return _sweep_out(session, [sweeps.get_sweep(session, sweep_id)])[0]


@router.get("/sweeps/{sweep_id}/points", response_model=list[PointOut])
def read_points(sweep_id: RowId, sessions: SessionsDep):
    """Every point with its status, attempts and last error."""
    with transaction(sessions) as session:
        return [
            PointOut(
                job_id=job.id,
                stiffness_ratio=job.stiffness_ratio,
                status=job.status,  # type: ignore[arg-type]
                attempts=job.attempts,
                last_error=job.last_error,
                result_id=job.result_id,
            )
            for job, _result, _series in sweeps.sweep_points(session, sweep_id)
        ]


@router.get("/sweeps/{sweep_id}/results", response_model=list[ResultOut], responses=CSV_RESPONSE)
def read_results(
    sweep_id: RowId, sessions: SessionsDep, format: Literal["json", "csv"] = "json"
) -> Any:
    """The computed points in stiffness-ratio order; `?format=csv` for a spreadsheet."""
    with transaction(sessions) as session:
        rows = result_rows(session, sweep_id)
    if format == "json":
        return rows
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        record = row.model_dump()
        for key in ("metrics", "provenance"):
            record[key] = json.dumps(record[key], sort_keys=True)
        writer.writerow(record)
    headers = {"Content-Disposition": f'attachment; filename="sweep-{sweep_id}.csv"'}
    return Response(buffer.getvalue(), media_type="text/csv", headers=headers)


@router.post("/sweeps/{sweep_id}/cancel", response_model=SweepOut)
def cancel_sweep(sweep_id: RowId, sessions: SessionsDep, _: TokenDep):
    """Cancel the queued points; points already running finish and are kept."""
    with transaction(sessions, write=True) as session:
        return _sweep_out(session, [sweeps.cancel_sweep(session, sweep_id)])[0]


@router.delete("/sweeps/{sweep_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_sweep(sweep_id: RowId, sessions: SessionsDep, _: TokenDep) -> Response:
    """Delete a sweep with its jobs and the results no other sweep uses."""
    with transaction(sessions, write=True) as session:
        sweeps.delete_sweep(session, sweep_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get("/results/{result_id}/timeseries", response_model=TimeseriesOut)
def read_timeseries(result_id: RowId, sessions: SessionsDep):
    with transaction(sessions) as session:
        series = sweeps.get_timeseries(session, result_id)
        return TimeseriesOut(result_id=result_id, columns=series.columns, data=series.data)


@router.get("/results/{result_id}", response_model=StoredResultOut)
def read_result(result_id: RowId, sessions: SessionsDep) -> StoredResultOut:
    """One stored result with the thesis's values beside ours and the sweeps that hold it."""
    with transaction(sessions) as session:
        result = sweeps.get_result(session, result_id)
        jobs = sweeps.jobs_of_result(session, result_id)
        has_series = sweeps.has_timeseries(session, result_id)
    payload = result.payload
    spec = jobs[0].spec if jobs else {}
    # a threshold names its scenario, a response run its test (the job spec, if the payload not)
    named = next((d[k] for d in (payload, spec) for k in ("scenario", "test") if d.get(k)), None)
    scenario = str(named) if named else None
    thesis = None
    if result.kind == "threshold" and scenario and result.unit:
        thesis = figures.thesis_threshold(scenario, result.stiffness_ratio, result.unit)
    validation = {}
    if result.kind == "response" and scenario:
        validation = figures.validation_targets(scenario)
    return StoredResultOut(
        kind=result.kind,
        scenario=scenario,
        stiffness_ratio=result.stiffness_ratio,
        thesis_threshold=thesis,
        thesis_validation={k: ValidationTargetOut(**v) for k, v in validation.items()},
        sweep_ids=sorted({job.sweep_id for job in jobs}),
        **_stored_fields(result, has_series),
    )


@router.post("/force-histories", response_model=ForceHistoryOut)
async def upload_force_history(
    file: Annotated[UploadFile, File(description="CSV time_s,force_N")], _: TokenDep
) -> ForceHistoryOut:
    """Check an uploaded fall-arrest force history; use the returned `force_csv` as an option."""
    raw = await file.read(MAX_FORCE_CSV_CHARS + 1)
    if len(raw) > MAX_FORCE_CSV_CHARS:
        raise InputError("file", f"{len(raw)} bytes", f"at most {MAX_FORCE_CSV_CHARS} bytes")
    try:
        text = raw.decode("utf-8")
        rows = parse_force_csv(text)
    except (UnicodeDecodeError, ValueError) as exc:
        raise InputError("file", file.filename, f"CSV time_s,force_N ({exc})") from exc
    return ForceHistoryOut(
        force_csv=text,
        samples=len(rows),
        duration_s=rows[-1][0] - rows[0][0],
        peak_force_n=max(abs(f) for _t, f in rows),
    )


@router.get("/health", response_model=HealthOut)
def health(sessions: SessionsDep, settings: SettingsDep):
    """Liveness, the schema revision and how many workers heartbeat within the stale window."""
    engine = sessions.kw["bind"]
    revision = migrate.current_revision(engine)
    expected = migrate.head_revision()
    with transaction(sessions) as session:
        workers = queue.live_workers(session, settings.stale_after_s)
    return HealthOut(
        status="ok",
        database=engine.dialect.name,
        schema_revision=revision,
        schema_expected=expected,
        schema_current=revision == expected,
        live_workers=workers,
        code_version=code_version(settings),
    )
