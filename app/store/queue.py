"""The durable job queue in the results database (claim, heartbeat, finish, retry, requeue).

Claim follows procrastinate: one short transaction, `FOR UPDATE SKIP LOCKED` then
`UPDATE ... RETURNING` on Postgres; on SQLite the caller's `transaction(write=True)` holds the one
writer lock (BEGIN IMMEDIATE). Staleness is judged by the database clock only (`db_now`).
Every finishing write is fenced by (worker_id, attempt), so a requeued job's old worker can
never write a second result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

from sqlalchemy import CursorResult, delete, func, select, update
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from app.store.clock import db_now
from app.store.errors import LostClaim
from app.store.models import Job, Result, Timeseries, Worker


@dataclass(frozen=True)
class RetryPolicy:
    """How often a job is tried before it is marked failed."""

    max_attempts: int = 3

    def retry(self, attempts: int, *, permanent: bool) -> bool:
        return not permanent and attempts < self.max_attempts


@dataclass(frozen=True)
class ClaimedJob:
    """A job held by one worker for one attempt."""

    id: int
    sweep_id: int
    kind: str
    spec: dict[str, Any]
    input_hash: str
    attempt: int
    worker_id: str
    max_attempts: int = RetryPolicy.max_attempts


def register_worker(session: Session, worker_id: str, hostname: str, pid: int) -> None:
    session.add(Worker(id=worker_id, hostname=hostname, pid=pid))


def unregister_worker(session: Session, worker_id: str) -> None:
    session.execute(delete(Worker).where(Worker.id == worker_id))


def heartbeat(session: Session, worker_id: str, job_id: int | None) -> None:
    """Mark the worker (and the job it holds) alive, by the database clock."""
    session.execute(update(Worker).where(Worker.id == worker_id).values(heartbeat_at=db_now()))
    if job_id is not None:
        session.execute(
            update(Job)
            .where(Job.id == job_id, Job.worker_id == worker_id, Job.status == "running")
            .values(heartbeat_at=db_now())
        )


def live_workers(session: Session, stale_after_s: float) -> int:
    stmt = select(func.count()).where(Worker.heartbeat_at >= db_now(-stale_after_s))
    return int(session.scalar(stmt) or 0)


def requeue_stale(session: Session, stale_after_s: float) -> int:
    """Requeue (or fail, when out of attempts) running jobs whose heartbeat is too old."""
    stale = (Job.status == "running") & (Job.heartbeat_at < db_now(-stale_after_s))
    error = f"worker lost: no heartbeat for {stale_after_s:g} s"
    requeued = _execute(
        session,
        update(Job)
        .where(stale, Job.attempts < Job.max_attempts)
        .values(status="queued", worker_id=None, heartbeat_at=None, last_error=error),
    ).rowcount
    failed = _execute(
        session,
        update(Job)
        .where(stale, Job.attempts >= Job.max_attempts)
        .values(status="failed", heartbeat_at=None, finished_at=db_now(), last_error=error),
    ).rowcount
    session.execute(delete(Worker).where(Worker.heartbeat_at < db_now(-stale_after_s)))
    return int(requeued or 0) + int(failed or 0)


def claim(session: Session, worker_id: str) -> ClaimedJob | None:
    """Take the oldest queued job, or None. A point already computed is linked, not run."""
    while True:
        next_id = (
            select(Job.id)
            .where(Job.status == "queued")
            .order_by(Job.id)
            .limit(1)
            .with_for_update(skip_locked=True)
            .scalar_subquery()
        )
        row = session.execute(
            update(Job)
            .where(Job.id == next_id, Job.status == "queued")
            .values(
                status="running",
                worker_id=worker_id,
                attempts=Job.attempts + 1,
                claimed_at=db_now(),
                heartbeat_at=db_now(),
            )
            .returning(
                Job.id,
                Job.sweep_id,
                Job.kind,
                Job.spec,
                Job.input_hash,
                Job.attempts,
                Job.max_attempts,
            )  # fmt: skip
        ).first()
        if row is None:
            return None
        job_id, sweep_id, kind, spec, digest, attempt, max_attempts = row
        job = ClaimedJob(job_id, sweep_id, kind, spec, digest, attempt, worker_id, max_attempts)
        existing = session.scalar(select(Result.id).where(Result.input_hash == job.input_hash))
        if existing is None:
            return job
        _mark_done(session, job, existing, reused=True)


def finish(session: Session, job: ClaimedJob, outcome: dict[str, Any]) -> int:
    """Store the job's result and mark it done, in the caller's one transaction.

    The result row is unique per input hash, so it is written exactly once even if two jobs
    with the same inputs finish together. Returns the result id.
    """
    _fence(session, job)
    outcome = json_safe(outcome)
    timeseries = outcome.pop("timeseries", None)
    outcome["job"] = {"input_hash": job.input_hash, "worker_id": job.worker_id,
                      "attempt": job.attempt}  # fmt: skip
    values = {
        "input_hash": job.input_hash,
        "kind": job.kind,
        "stiffness_ratio": float(job.spec.get("stiffness_ratio", math.nan)),
        "threshold": _number(outcome.get("threshold")),
        "unit": outcome.get("unit"),
        "simulations": _integer(outcome.get("simulations")),
        "wall_s": _number(outcome.get("wall_s")),
        "iso16368_rigid": _number(outcome.get("iso16368_rigid")),
        "success": bool(outcome.get("success", True)),
        "message": str(outcome.get("message") or ""),
        "payload": outcome,
    }
    dialect = session.get_bind().dialect.name
    insert = postgresql.insert if dialect == "postgresql" else sqlite.insert
    result_id = session.scalar(
        insert(Result).values(**values).on_conflict_do_nothing().returning(Result.id)
    )
    if result_id is None:  # the same inputs were finished by another job first
        result_id = session.scalar(select(Result.id).where(Result.input_hash == job.input_hash))
    elif isinstance(timeseries, dict):
        session.add(
            Timeseries(
                result_id=result_id,
                columns=list(timeseries.get("columns") or []),
                data=list(timeseries.get("data") or []),
            )
        )
    assert result_id is not None
    _mark_done(session, job, result_id, reused=False)
    return result_id


def fail(session: Session, job: ClaimedJob, error: str, *, permanent: bool) -> str:
    """Record an error: back to the queue while the job's attempts remain, else failed.

    Returns the new status. Bad input (`permanent`) is never retried.
    """
    _fence(session, job)
    policy = RetryPolicy(job.max_attempts)
    status = "queued" if policy.retry(job.attempt, permanent=permanent) else "failed"
    session.execute(
        update(Job)
        .where(Job.id == job.id)
        .values(
            status=status,
            last_error=error[:4000],
            worker_id=None,
            heartbeat_at=None,
            finished_at=db_now() if status == "failed" else None,
        )
    )
    return status


def release(session: Session, job: ClaimedJob) -> None:
    """Give a job back untried (worker shutting down); the attempt does not count."""
    session.execute(
        update(Job)
        .where(Job.id == job.id, Job.worker_id == job.worker_id, Job.status == "running")
        .values(status="queued", worker_id=None, heartbeat_at=None, attempts=Job.attempts - 1)
    )


def _fence(session: Session, job: ClaimedJob) -> None:
    """Lock the job row if this worker still holds this attempt of it, else raise LostClaim."""
    held = session.scalar(
        select(Job.id)
        .where(
            Job.id == job.id,
            Job.status == "running",
            Job.worker_id == job.worker_id,
            Job.attempts == job.attempt,
        )
        .with_for_update()
    )
    if held is None:
        raise LostClaim(f"job {job.id} attempt {job.attempt} is no longer held by {job.worker_id}")


def _mark_done(session: Session, job: ClaimedJob, result_id: int, *, reused: bool) -> None:
    session.execute(
        update(Job)
        .where(Job.id == job.id)
        .values(
            status="done",
            result_id=result_id,
            reused=reused,
            heartbeat_at=None,
            finished_at=db_now(),
        )
    )


def _execute(session: Session, statement: Any) -> CursorResult[Any]:
    return cast(CursorResult[Any], session.execute(statement))


def json_safe(value: Any) -> Any:
    """A copy with NaN and infinities replaced by None (Postgres JSON rejects them)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return json_safe(value.tolist())
    return value


def _number(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def _integer(value: Any) -> int | None:
    number = _number(value)
    return None if number is None else int(number)
