"""Routes under /api for measured data (issue 6): check a dataset, queue a diagnosis, read it.

Uploads are multipart: the dataset's metadata JSON and its CSV channels, checked by
sim.loop.dataset (errors name the field, file, row and column) before anything is stored.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Annotated, Any, Literal

from fastapi import APIRouter, File, Path, Query, Response, UploadFile, status
from pydantic import BaseModel, Field

from app.api.deps import SessionsDep, SettingsDep, TokenDep
from app.api.routes import ERROR_RESPONSES, code_version
from app.api.schemas import UtcDateTime
from app.store import diagnoses
from app.store.db import transaction
from app.store.errors import NotFound
from sim.limits import InputError
from sim.loop.dataset import MAX_CSV_BYTES, MAX_META_BYTES, Dataset, parse_dataset

router = APIRouter(prefix="/api", responses=ERROR_RESPONSES, tags=["measured data"])
RowId = Annotated[int, Path(ge=1, le=2**31 - 1, description="diagnosis id")]


class DatasetOut(BaseModel):
    kind: str
    title: str
    rows: int
    columns: list[str]


class DiagnosisOut(BaseModel):
    id: int
    job_id: int
    status: str
    attempts: int
    last_error: str | None
    reused: bool
    dataset: DatasetOut
    verdict: str | None = None
    report: dict[str, Any] | None = None
    figures: list[dict[str, Any]] | None = None
    success: bool | None = None
    message: str | None = None


class ExampleOut(BaseModel):
    """A dataset shipped with scissorlift (sim/data/measured): the thesis's own measurements."""

    name: str
    kind: str
    title: str
    source: str
    diagnosable: bool
    metadata_url: str
    channels_url: str


EXAMPLES_DIR = ("data", "measured")  # inside the sim package
DIAGNOSABLE = ("accelerometer", "cg_table")
ExampleName = Annotated[str, Path(pattern=r"^[a-z0-9_]{1,64}$", description="example name")]


def _example_files() -> dict[str, Any]:
    folder = resources.files("sim").joinpath(*EXAMPLES_DIR)
    return {f.name.removesuffix(".json"): f for f in folder.iterdir() if f.name.endswith(".json")}


def _example_meta(name: str, files: dict[str, Any] | None = None) -> tuple[dict[str, Any], str]:
    files = _example_files() if files is None else files
    if name not in files:
        raise NotFound("example dataset", name)  # GET /api/datasets/examples lists them
    meta = json.loads(files[name].read_text())
    return meta, str(meta.get("channels", {}).get("file", f"{name}.csv"))


@router.get("/datasets/examples", response_model=list[ExampleOut])
def list_examples() -> list[ExampleOut]:
    """The datasets shipped with scissorlift, in format scissorlift.measured v1: download them to
    see the format, or diagnose the ones a diagnosis takes (accelerometer records, CG tables)."""
    out, files = [], _example_files()
    for name in sorted(files):
        meta, _csv = _example_meta(name, files)
        out.append(
            ExampleOut(
                name=name,
                kind=meta["kind"],
                title=meta.get("title", name),
                source=meta.get("source", ""),
                diagnosable=meta["kind"] in DIAGNOSABLE,
                metadata_url=f"/api/datasets/examples/{name}/metadata",
                channels_url=f"/api/datasets/examples/{name}/channels",
            )
        )
    return out


@router.get(
    "/datasets/examples/{name}/{part}",
    response_class=Response,
    responses={200: {"content": {"application/json": {}, "text/csv": {}}}},
)
def read_example(name: ExampleName, part: Literal["metadata", "channels"]) -> Response:
    """One file of a shipped dataset: its metadata JSON or its CSV channels."""
    _meta, csv_name = _example_meta(name)
    folder = resources.files("sim").joinpath(*EXAMPLES_DIR)
    if part == "metadata":
        filename, media = f"{name}.json", "application/json"
    else:
        filename, media = csv_name, "text/csv"
    body = folder.joinpath(filename).read_bytes()  # as shipped (the CSVs end lines in CRLF)
    disposition = {"Content-Disposition": f'attachment; filename="{filename}"'}
    return Response(body, media_type=media, headers=disposition)


async def _read(upload: UploadFile, limit: int, name: str) -> str:
    raw = await upload.read(limit + 1)
    if len(raw) > limit:
        raise InputError(name, f"more than {limit} bytes", f"at most {limit} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(name, upload.filename, "UTF-8 text") from exc


async def _dataset(metadata: UploadFile, channels: UploadFile) -> tuple[Dataset, str, str]:
    meta_text = await _read(metadata, MAX_META_BYTES, "metadata")
    csv_text = await _read(channels, MAX_CSV_BYTES, "channels")
    return parse_dataset(meta_text, csv_text), meta_text, csv_text


def _summary(ds: Dataset) -> DatasetOut:
    rows = len(next(iter(ds.columns.values()))) if ds.columns else 0
    return DatasetOut(
        kind=ds.kind, title=ds.name, rows=rows, columns=[*ds.columns, *ds.text_columns]
    )


Metadata = Annotated[UploadFile, File(description="the dataset's metadata JSON")]
Channels = Annotated[UploadFile, File(description="the dataset's CSV channels")]


@router.post("/datasets/check", response_model=DatasetOut)
async def check_dataset(metadata: Metadata, channels: Channels) -> DatasetOut:
    """Validate a dataset (format scissorlift.measured v1) without storing it."""
    ds, _m, _c = await _dataset(metadata, channels)
    return _summary(ds)


@router.post("/diagnoses", status_code=status.HTTP_201_CREATED, response_model=DiagnosisOut)
async def submit_diagnosis(
    metadata: Metadata,
    channels: Channels,
    sessions: SessionsDep,
    settings: SettingsDep,
    _: TokenDep,
) -> DiagnosisOut:
    """Queue a diagnosis of an uploaded dataset; a dataset seen before is answered at once."""
    ds, meta_text, csv_text = await _dataset(metadata, channels)
    if ds.kind not in ("accelerometer", "cg_table"):
        raise InputError("kind", ds.kind, "accelerometer or cg_table for a diagnosis")
    with transaction(sessions, write=True) as session:
        sweep, job = diagnoses.create_diagnosis(
            session,
            json.loads(meta_text),
            csv_text,
            code_version=code_version(settings),
            max_attempts=settings.max_attempts,
        )
        return _out(sweep.id, job, None, ds)


class DiagnosisListItem(BaseModel):
    """One diagnosis in the list: what was diagnosed, its status and, once done, its verdict."""

    id: int
    status: str
    kind: str = Field(description="the dataset's kind (accelerometer, cg_table)")
    title: str
    verdict: str | None
    reused: bool
    created_at: UtcDateTime


@router.get("/diagnoses", response_model=list[DiagnosisListItem])
def list_diagnoses(
    sessions: SessionsDep, limit: Annotated[int, Query(ge=1, le=500)] = 50
) -> list[DiagnosisListItem]:
    """The stored diagnoses, newest first (GET /api/diagnoses/{id} has each report)."""
    with transaction(sessions) as session:
        return [
            DiagnosisListItem(
                id=sweep.id,
                status=job.status,
                kind=sweep.scenario,
                title=str(sweep.options.get("title", "")),
                verdict=result.payload.get("verdict") if result is not None else None,
                reused=job.reused,
                created_at=sweep.created_at,
            )
            for sweep, job, result in diagnoses.list_diagnoses(session, limit)
        ]


@router.get("/diagnoses/{diagnosis_id}", response_model=DiagnosisOut)
def read_diagnosis(diagnosis_id: RowId, sessions: SessionsDep) -> DiagnosisOut:
    """Status, and once done the report and its figures (Plotly figure JSON)."""
    with transaction(sessions) as session:
        _sweep, job, result = diagnoses.get_diagnosis(session, diagnosis_id)
        data = job.spec["dataset"]
        ds = parse_dataset(json.dumps(data["metadata"]), data["csv"])
        return _out(diagnosis_id, job, result.payload if result else None, ds)


@router.delete("/diagnoses/{diagnosis_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_diagnosis(diagnosis_id: RowId, sessions: SessionsDep, _: TokenDep) -> Response:
    """Delete a diagnosis with its job and its report (kept while another diagnosis of the
    same dataset reuses it)."""
    with transaction(sessions, write=True) as session:
        diagnoses.delete_diagnosis(session, diagnosis_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


def _out(sweep_id: int, job: Any, payload: dict[str, Any] | None, ds: Dataset) -> DiagnosisOut:
    out = DiagnosisOut(
        id=sweep_id,
        job_id=job.id,
        status=job.status,
        attempts=job.attempts,
        last_error=job.last_error,
        reused=job.reused,
        dataset=_summary(ds),
    )
    if payload is not None:
        out.verdict = payload.get("verdict")
        out.report = payload.get("report")
        out.figures = payload.get("figures")
        out.success = payload.get("success")
        out.message = payload.get("message")
    return out
