"""The store and queue, on every backend: claim, finish, retry, requeue, reuse, cancel, delete."""

from __future__ import annotations

import time

import pytest
from sqlalchemy import func, select, text

from app.store import queue, sweeps
from app.store.db import transaction
from app.store.errors import Conflict, LostClaim, NotFound, StoreError
from app.store.models import Job, Result, Timeseries, Worker
from tests.app.conftest import Store


def submit(store: Store, ratios, kind="threshold", scenario="tilt", options=None, code="v1"):
    request = sweeps.SweepRequest(kind, scenario, ratios, options or {})
    with transaction(store.sessions, write=True) as s:
        return sweeps.create_sweep(s, request, code_version=code, max_attempts=2).id


def claim(store: Store, worker_id: str = "w1") -> queue.ClaimedJob | None:
    with transaction(store.sessions, write=True) as s:
        return queue.claim(s, worker_id)


def finish(store: Store, job: queue.ClaimedJob, outcome=None) -> int:
    outcome = outcome or {"threshold": 11.0, "unit": "deg", "success": True, "provenance": {}}
    with transaction(store.sessions, write=True) as s:
        return queue.finish(s, job, outcome)


def progress(store: Store, sweep_id: int) -> sweeps.Progress:
    with transaction(store.sessions) as s:
        return sweeps.progress(s, [sweep_id])[sweep_id]


def count(store: Store, model) -> int:
    with transaction(store.sessions) as s:
        return int(s.scalar(select(func.count()).select_from(model)) or 0)


def test_claim_takes_oldest_queued_job_once(store: Store):
    sweep_id = submit(store, [0.5, 1.0])
    first, second = claim(store, "w1"), claim(store, "w2")
    assert first and second and claim(store, "w3") is None
    assert (first.spec["stiffness_ratio"], second.spec["stiffness_ratio"]) == (0.5, 1.0)
    assert first.spec == {"scenario": "tilt", "stiffness_ratio": 0.5, "options": {}}
    assert first.attempt == 1 and first.worker_id == "w1"
    assert progress(store, sweep_id).running == 2


def test_finish_stores_result_and_marks_done(store: Store):
    sweep_id = submit(store, [2.0], kind="response", scenario="curb")
    job = claim(store)
    assert job is not None
    outcome = {
        "metrics": {"peak": float("nan")},
        "success": True,
        "provenance": {"dt": 1e-3},
        "timeseries": {"columns": ["time_s", "x_m"], "data": [[0, 1.5]]},
    }
    result_id = finish(store, job, outcome)
    assert progress(store, sweep_id).done == 1
    with transaction(store.sessions) as s:
        result = s.get(Result, result_id)
        assert result is not None and result.payload["metrics"] == {"peak": None}
        assert "timeseries" not in result.payload and result.stiffness_ratio == 2.0
        assert sweeps.get_timeseries(s, result_id).data == [[0, 1.5]]


def test_result_written_exactly_once(store: Store):
    submit(store, [1.0])
    job = claim(store)
    assert job is not None
    finish(store, job)
    with pytest.raises(LostClaim):
        finish(store, job)
    # Two jobs with the same inputs (two sweeps queued together) share one result row.
    submit(store, [3.0]), submit(store, [3.0])
    a, b = claim(store, "w1"), claim(store, "w2")
    assert a and b and a.input_hash == b.input_hash
    assert finish(store, a) == finish(store, b)
    assert count(store, Result) == 2


def test_stale_job_is_requeued_by_database_clock(store: Store):
    sweep_id = submit(store, [1.0])
    old = claim(store, "dead-worker")
    assert old is not None
    with transaction(store.sessions, write=True) as s:
        assert queue.requeue_stale(s, stale_after_s=30) == 0
    time.sleep(0.3)
    with transaction(store.sessions, write=True) as s:
        assert queue.requeue_stale(s, stale_after_s=0.2) == 1
    assert progress(store, sweep_id).queued == 1
    new = claim(store, "w2")
    assert new is not None and new.attempt == 2
    with pytest.raises(LostClaim):  # the lost worker comes back: its write is refused
        finish(store, old)
    finish(store, new)
    with transaction(store.sessions) as s:
        job = s.get_one(Job, new.id)
        assert job.status == "done" and "no heartbeat" in (job.last_error or "")


def test_heartbeat_keeps_a_job_and_counts_live_workers(store: Store):
    with transaction(store.sessions, write=True) as s:
        queue.register_worker(s, "w1", "host", 1)
    submit(store, [1.0])
    job = claim(store, "w1")
    assert job is not None
    # A 1 s window with 1.2 s waits: the check after the heartbeat is stale without it, and a
    # stall of up to 1 s on a loaded machine between the two transactions cannot fail it (a
    # 0.25 s window could).
    time.sleep(1.2)
    with transaction(store.sessions, write=True) as s:
        queue.heartbeat(s, "w1", job.id)
    with transaction(store.sessions, write=True) as s:
        assert queue.live_workers(s, 1.0) == 1
        assert queue.requeue_stale(s, 1.0) == 0
    time.sleep(1.2)
    with transaction(store.sessions, write=True) as s:
        assert queue.live_workers(s, 1.0) == 0
        assert queue.requeue_stale(s, 1.0) == 1
    assert count(store, Worker) == 0


def test_retry_until_max_attempts_keeps_error(store: Store):
    sweep_id = submit(store, [1.0])
    for expected in ("queued", "failed"):
        job = claim(store)
        assert job is not None
        with transaction(store.sessions, write=True) as s:
            assert queue.fail(s, job, f"boom {job.attempt}", permanent=False) == expected
    assert claim(store) is None
    p = progress(store, sweep_id)
    assert (p.failed, p.total) == (1, 1)
    with transaction(store.sessions) as s:
        job_row = s.scalars(select(Job)).one()
        assert job_row.attempts == 2 and job_row.last_error == "boom 2"
        assert sweeps.sweep_status(sweeps.get_sweep(s, sweep_id), p) == "failed"


def test_bad_input_fails_at_once(store: Store):
    submit(store, [1.0])
    job = claim(store)
    assert job is not None
    with transaction(store.sessions, write=True) as s:
        assert queue.fail(s, job, "InputError", permanent=True) == "failed"


def test_release_gives_job_back_without_counting_attempt(store: Store):
    submit(store, [1.0])
    job = claim(store)
    assert job is not None
    with transaction(store.sessions, write=True) as s:
        queue.release(s, job)
    again = claim(store)
    assert again is not None and again.attempt == 1


def test_point_computed_before_is_reused(store: Store):
    submit(store, [0.5, 1.0])
    while (job := claim(store)) is not None:
        finish(store, job)
    second = submit(store, [1.0, 2.0])
    p = progress(store, second)
    assert (p.done, p.queued) == (1, 1)
    with transaction(store.sessions) as s:
        points = sweeps.sweep_points(s, second)
        assert [(j.stiffness_ratio, j.reused) for j, _r, _t in points] == [
            (1.0, True),
            (2.0, False),
        ]
    other_code = submit(store, [1.0], code="v2")  # new code version: computed again
    assert progress(store, other_code).queued == 1
    while (job := claim(store)) is not None:
        finish(store, job)
    # Same inputs queued twice: the second is linked when claimed, not run again.
    third, fourth = submit(store, [7.0]), submit(store, [7.0])
    job = claim(store)
    assert job is not None and job.sweep_id == third
    finish(store, job)
    assert claim(store) is None
    assert progress(store, fourth).done == 1
    with transaction(store.sessions) as s:
        ((job_row, _r, _t),) = sweeps.sweep_points(s, fourth)
        assert job_row.reused and job_row.result_id is not None


def test_cancel_stops_queued_points(store: Store):
    sweep_id = submit(store, [0.5, 1.0, 2.0])
    running = claim(store)
    assert running is not None
    with transaction(store.sessions, write=True) as s:
        sweeps.cancel_sweep(s, sweep_id)
    assert claim(store) is None
    finish(store, running)  # a running point finishes and is kept
    p = progress(store, sweep_id)
    assert (p.done, p.cancelled) == (1, 2)
    with transaction(store.sessions) as s:
        assert sweeps.sweep_status(sweeps.get_sweep(s, sweep_id), p) == "cancelled"
    done_sweep = submit(store, [0.5])
    with pytest.raises(Conflict), transaction(store.sessions, write=True) as s:
        sweeps.cancel_sweep(s, done_sweep)


def test_delete_removes_sweep_and_its_own_results(store: Store):
    shared = submit(store, [1.0], kind="response", scenario="curb")
    while (job := claim(store)) is not None:
        finish(store, job, {"success": True, "timeseries": {"columns": ["t"], "data": [[0]]}})
    mine = submit(store, [1.0, 2.0], kind="response", scenario="curb")
    while (job := claim(store)) is not None:
        finish(store, job, {"success": True, "timeseries": {"columns": ["t"], "data": [[0]]}})
    assert count(store, Result) == 2
    with transaction(store.sessions, write=True) as s:
        sweeps.delete_sweep(s, mine)
    assert (count(store, Result), count(store, Timeseries)) == (1, 1)
    with pytest.raises(NotFound), transaction(store.sessions) as s:
        sweeps.get_sweep(s, mine)
    with transaction(store.sessions, write=True) as s:
        sweeps.delete_sweep(s, shared)
    assert (count(store, Result), count(store, Job)) == (0, 0)


def test_transaction_rolls_back_and_raises_store_error(store: Store):
    submit(store, [1.0])
    with pytest.raises(StoreError), transaction(store.sessions, write=True) as s:
        s.execute(text("UPDATE jobs SET status = 'running'"))
        s.execute(text("INSERT INTO workers (id) VALUES (NULL)"))  # violates NOT NULL
    with transaction(store.sessions) as s:
        assert s.scalar(select(Job.status)) == "queued"


def test_deleting_a_sweep_while_its_job_runs_discards_the_late_result(store: Store):
    sweep_id = submit(store, [1.0])
    job = claim(store)
    assert job is not None
    with transaction(store.sessions, write=True) as s:
        sweeps.delete_sweep(s, sweep_id)
    with pytest.raises(LostClaim):
        finish(store, job)
    assert (count(store, Job), count(store, Result)) == (0, 0)
