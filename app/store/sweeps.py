"""Sweeps and batches: create (one job per point, reusing computed points), read, cancel, delete."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import delete, func, select, update
from sqlalchemy.orm import Session

from app.store.clock import db_now
from app.store.errors import Conflict, NotFound
from app.store.models import Batch, Job, Result, Sweep, Timeseries
from app.store.versions import input_hash


@dataclass(frozen=True)
class Progress:
    total: int = 0
    queued: int = 0
    running: int = 0
    done: int = 0
    failed: int = 0
    cancelled: int = 0


@dataclass(frozen=True)
class SweepRequest:
    """What a user asks for: the store builds one job per stiffness ratio from it."""

    kind: str
    scenario: str
    stiffness_ratios: Sequence[float]
    options: dict[str, Any]


def job_spec(
    kind: str, scenario: str, stiffness_ratio: float, options: dict[str, Any]
) -> dict[str, Any]:
    """The spec `sim.jobs.run_job(kind, spec)` expects for one point."""
    key = "test" if kind == "response" else "scenario"
    return {key: scenario, "stiffness_ratio": float(stiffness_ratio), "options": dict(options)}


def create_sweep(
    session: Session,
    request: SweepRequest,
    *,
    code_version: str,
    max_attempts: int,
    batch_id: int | None = None,
) -> Sweep:
    sweep = Sweep(
        kind=request.kind,
        scenario=request.scenario,
        options=dict(request.options),
        batch_id=batch_id,
    )
    session.add(sweep)
    session.flush()
    for ratio in request.stiffness_ratios:
        spec = job_spec(request.kind, request.scenario, ratio, request.options)
        digest = input_hash(request.kind, spec, code_version)
        existing = session.scalar(select(Result.id).where(Result.input_hash == digest))
        session.add(
            Job(
                sweep_id=sweep.id,
                kind=request.kind,
                stiffness_ratio=float(ratio),
                spec=spec,
                input_hash=digest,
                max_attempts=max_attempts,
                status="queued" if existing is None else "done",
                reused=existing is not None,
                result_id=existing,
                finished_at=None if existing is None else db_now(),
            )
        )
    session.flush()
    return sweep


def create_batch(
    session: Session, requests: Sequence[SweepRequest], *, code_version: str, max_attempts: int
) -> tuple[Batch, list[Sweep]]:
    batch = Batch()
    session.add(batch)
    session.flush()
    sweeps = [
        create_sweep(
            session, r, code_version=code_version, max_attempts=max_attempts, batch_id=batch.id
        )
        for r in requests
    ]
    return batch, sweeps


# A diagnosis is stored as a sweep of one "diagnose" job (app.store.diagnoses), but it is not a
# sweep to the API: /api/diagnoses lists and reads it, and the sweep routes do not see it.
DIAGNOSIS_KIND = "diagnose"


def get_sweep(session: Session, sweep_id: int) -> Sweep:
    sweep = session.get(Sweep, sweep_id)
    if sweep is None or sweep.kind == DIAGNOSIS_KIND:
        raise NotFound("sweep", sweep_id)
    return sweep


def get_batch(session: Session, batch_id: int) -> tuple[Batch, list[Sweep]]:
    batch = session.get(Batch, batch_id)
    if batch is None:
        raise NotFound("batch", batch_id)
    sweeps = session.scalars(select(Sweep).where(Sweep.batch_id == batch_id).order_by(Sweep.id))
    return batch, list(sweeps)


def list_sweeps(session: Session, *, limit: int = 100, offset: int = 0) -> list[Sweep]:
    stmt = (
        select(Sweep)
        .where(Sweep.kind != DIAGNOSIS_KIND)
        .order_by(Sweep.id.desc())
        .limit(limit)
        .offset(offset)
    )
    return list(session.scalars(stmt))


def progress(session: Session, sweep_ids: Sequence[int]) -> dict[int, Progress]:
    """Job counts by status for each sweep, in one grouped query."""
    counts: dict[int, dict[str, int]] = {i: {} for i in sweep_ids}
    if not sweep_ids:
        return {}
    stmt = (
        select(Job.sweep_id, Job.status, func.count())
        .where(Job.sweep_id.in_(sweep_ids))
        .group_by(Job.sweep_id, Job.status)
    )
    for sweep_id, status, n in session.execute(stmt):
        counts[sweep_id][status] = int(n)
    return {i: Progress(total=sum(c.values()), **c) for i, c in counts.items()}


def stiffness_ratios(session: Session, sweep_ids: Sequence[int]) -> dict[int, list[float]]:
    """Each sweep's stiffness ratios in ascending order, in one query."""
    out: dict[int, list[float]] = {i: [] for i in sweep_ids}
    if not sweep_ids:
        return out
    stmt = (
        select(Job.sweep_id, Job.stiffness_ratio)
        .where(Job.sweep_id.in_(sweep_ids))
        .order_by(Job.sweep_id, Job.stiffness_ratio, Job.id)
    )
    for sweep_id, ratio in session.execute(stmt):
        out[sweep_id].append(float(ratio))
    return out


def sweep_status(sweep: Sweep, p: Progress) -> str:
    """queued | running | done | failed | cancelled, derived from the jobs."""
    if sweep.cancelled_at is not None:
        return "cancelled"
    if p.queued or p.running:
        return "running" if (p.running or p.done or p.failed) else "queued"
    return "failed" if p.failed else "done"


def cancel_sweep(session: Session, sweep_id: int) -> Sweep:
    """Cancel the queued points; running points finish (their results stay reusable)."""
    sweep = get_sweep(session, sweep_id)
    p = progress(session, [sweep_id])[sweep_id]
    if sweep.cancelled_at is None and not (p.queued or p.running):
        raise Conflict(f"sweep {sweep_id} has already finished")
    session.execute(
        update(Job)
        .where(Job.sweep_id == sweep_id, Job.status == "queued")
        .values(status="cancelled", finished_at=db_now())
    )
    if sweep.cancelled_at is None:
        sweep.cancelled_at = session.scalar(select(db_now()))
    session.flush()
    return sweep


def delete_sweep(session: Session, sweep_id: int) -> None:
    """Delete a sweep, its jobs and every result no other sweep still uses."""
    get_sweep(session, sweep_id)
    delete_with_orphans(session, sweep_id)


def delete_with_orphans(session: Session, sweep_id: int) -> None:
    """Delete the sweep row (a sweep's or a diagnosis's), its jobs and its orphaned results."""
    result_ids = set(
        session.scalars(
            select(Job.result_id).where(Job.sweep_id == sweep_id, Job.result_id.is_not(None))
        )
    )
    session.execute(delete(Job).where(Job.sweep_id == sweep_id))
    session.execute(delete(Sweep).where(Sweep.id == sweep_id))
    if result_ids:
        still_used = select(Job.result_id).where(Job.result_id.in_(result_ids))
        orphans = Result.id.in_(result_ids) & Result.id.not_in(still_used)
        orphan_ids = list(session.scalars(select(Result.id).where(orphans)))
        session.execute(delete(Timeseries).where(Timeseries.result_id.in_(orphan_ids)))
        session.execute(delete(Result).where(Result.id.in_(orphan_ids)))


def sweep_points(session: Session, sweep_id: int) -> list[tuple[Job, Result | None, bool]]:
    """Every point of a sweep in ratio order with its result (if any) and time-series flag."""
    get_sweep(session, sweep_id)
    stmt = (
        select(Job, Result, Timeseries.id)
        .outerjoin(Result, Result.id == Job.result_id)
        .outerjoin(Timeseries, Timeseries.result_id == Result.id)
        .where(Job.sweep_id == sweep_id)
        .order_by(Job.stiffness_ratio, Job.id)
    )
    return [(job, result, series is not None) for job, result, series in session.execute(stmt)]


def get_timeseries(session: Session, result_id: int) -> Timeseries:
    series = session.scalar(select(Timeseries).where(Timeseries.result_id == result_id))
    if series is None:
        if session.get(Result, result_id) is None:
            raise NotFound("result", result_id)
        raise NotFound("time series of result", result_id)
    return series


def jobs_of_result(session: Session, result_id: int) -> list[Job]:
    """The jobs (points of sweeps) whose result this is, oldest first."""
    return list(session.scalars(select(Job).where(Job.result_id == result_id).order_by(Job.id)))


def has_timeseries(session: Session, result_id: int) -> bool:
    found = session.scalar(select(Timeseries.id).where(Timeseries.result_id == result_id))
    return found is not None


def get_result(session: Session, result_id: int) -> Result:
    result = session.get(Result, result_id)
    if result is None:
        raise NotFound("result", result_id)
    return result
