"""Diagnoses (issue 6): one "diagnose" job in a sweep of its own, stored with its dataset.

The job's spec holds the dataset (metadata and CSV), so the stored row is the input; the result
row holds the report. A dataset diagnosed before with the same code is reused, like any point.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.store import sweeps
from app.store.clock import db_now
from app.store.errors import NotFound
from app.store.models import Job, Result, Sweep
from app.store.sweeps import DIAGNOSIS_KIND
from app.store.versions import input_hash

KIND = DIAGNOSIS_KIND


def create_diagnosis(
    session: Session,
    metadata: dict[str, Any],
    csv_text: str,
    *,
    code_version: str,
    max_attempts: int,
) -> tuple[Sweep, Job]:
    spec = {"dataset": {"metadata": metadata, "csv": csv_text}, "stiffness_ratio": 1.0}
    sweep = Sweep(
        kind=KIND,
        scenario=str(metadata.get("kind", ""))[:32],
        options={"title": str(metadata.get("title", ""))[:200]},
    )
    session.add(sweep)
    session.flush()
    digest = input_hash(KIND, spec, code_version)
    existing = session.scalar(select(Result.id).where(Result.input_hash == digest))
    job = Job(
        sweep_id=sweep.id,
        kind=KIND,
        stiffness_ratio=1.0,
        spec=spec,
        input_hash=digest,
        max_attempts=max_attempts,
        status="queued" if existing is None else "done",
        reused=existing is not None,
        result_id=existing,
        finished_at=None if existing is None else db_now(),
    )
    session.add(job)
    session.flush()
    return sweep, job


def get_diagnosis(session: Session, sweep_id: int) -> tuple[Sweep, Job, Result | None]:
    sweep = session.get(Sweep, sweep_id)
    if sweep is None or sweep.kind != KIND:
        raise NotFound("diagnosis", sweep_id)
    job = session.scalar(select(Job).where(Job.sweep_id == sweep_id))
    if job is None:
        raise NotFound("job of diagnosis", sweep_id)
    result = session.get(Result, job.result_id) if job.result_id is not None else None
    return sweep, job, result


def list_diagnoses(session: Session, limit: int) -> list[tuple[Sweep, Job, Result | None]]:
    """The newest diagnoses first, each with its job and (once done) its result."""
    rows = session.execute(
        select(Sweep, Job, Result)
        .join(Job, Job.sweep_id == Sweep.id)
        .outerjoin(Result, Result.id == Job.result_id)
        .where(Sweep.kind == KIND)
        .order_by(Sweep.id.desc())
        .limit(limit)
    ).all()
    return [(sweep, job, result) for sweep, job, result in rows]


def delete_diagnosis(session: Session, sweep_id: int) -> None:
    """Delete a diagnosis, its job and its report unless another diagnosis reuses it."""
    get_diagnosis(session, sweep_id)
    sweeps.delete_with_orphans(session, sweep_id)
