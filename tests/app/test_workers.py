"""Worker processes against a real database: races, SIGKILL, SIGTERM, connection loss."""

from __future__ import annotations

import os
import signal
import time
from collections import Counter
from pathlib import Path

import psycopg
from sqlalchemy import func, select

from app.store import sweeps
from app.store.db import make_engine, make_sessionmaker, transaction
from app.store.models import Job, Result, Worker
from tests.app.conftest import Store
from tests.app.fake_jobs import run_fake_job
from workers.loop import WorkerConfig
from workers.pool import start_workers, stop_workers

FAST = WorkerConfig(heartbeat_interval_s=0.2, stale_after_s=1.5, poll_interval_s=0.05)
# the race test's workers are never declared lost: with FAST's 1.5 s lease, a heartbeat held up on
# a loaded machine (the suite's other pytest worker simulating on the second core, four workers
# writing to one SQLite file) let a live worker's job be requeued and run again, which is the
# lease doing its job (tested below with SIGKILL), not the claim race this test is after
DRAIN = WorkerConfig(heartbeat_interval_s=0.2, stale_after_s=30.0, poll_interval_s=0.05)


def submit(store: Store, ratios, options) -> int:
    request = sweeps.SweepRequest("threshold", "tilt", ratios, options)
    with transaction(store.sessions, write=True) as s:
        return sweeps.create_sweep(s, request, code_version="test", max_attempts=3).id


def wait_for(store: Store, sweep_id: int, timeout_s: float) -> sweeps.Progress:
    deadline = time.monotonic() + timeout_s
    while True:
        with transaction(store.sessions) as s:
            p = sweeps.progress(s, [sweep_id])[sweep_id]
        if p.done + p.failed == p.total or time.monotonic() > deadline:
            return p
        time.sleep(0.1)


def runs(log: Path) -> Counter[str]:
    lines = log.read_text().splitlines() if log.exists() else []
    return Counter(line.split()[0] for line in lines if not line.startswith("done"))


def assert_each_point_done_once(store: Store, sweep_id: int, n: int) -> list[Job]:
    with transaction(store.sessions) as s:
        jobs = list(s.scalars(select(Job).where(Job.sweep_id == sweep_id)))
        results = list(s.scalars(select(Result)))
    assert len(jobs) == n and all(j.status == "done" for j in jobs)
    assert len(results) == n and len({j.result_id for j in jobs}) == n
    return jobs


def test_four_workers_drain_queue_without_running_a_job_twice(store: Store, tmp_path: Path):
    n_jobs = 200
    log = tmp_path / "runs.log"
    ratios = [round(0.05 + 0.01 * i, 4) for i in range(n_jobs)]
    sweep_id = submit(store, ratios, {"log": str(log)})
    processes = start_workers(store.url, 4, DRAIN, runner=run_fake_job)
    try:
        p = wait_for(store, sweep_id, timeout_s=90)
    finally:
        stop_workers(processes, timeout_s=20)
    assert (p.done, p.failed) == (n_jobs, 0)
    counted = runs(log)
    assert len(counted) == n_jobs and max(counted.values()) == 1  # none lost, none twice
    jobs = assert_each_point_done_once(store, sweep_id, n_jobs)
    assert {j.attempts for j in jobs} == {1}
    assert len({j.worker_id for j in jobs}) > 1  # the work was actually shared


def test_sigkilled_worker_job_is_requeued_and_completed_once(store: Store, tmp_path: Path):
    marker, log = tmp_path / "hang", tmp_path / "runs.log"
    sweep_id = submit(store, [1.0], {"hang_once": str(marker), "log": str(log)})
    (victim,) = start_workers(store.url, 1, FAST, runner=run_fake_job)
    deadline = time.monotonic() + 30
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert marker.exists(), "the worker never started the job"
    os.kill(victim.pid or 0, signal.SIGKILL)
    victim.join()
    (rescuer,) = start_workers(store.url, 1, FAST, runner=run_fake_job)
    try:
        p = wait_for(store, sweep_id, timeout_s=30)
    finally:
        stop_workers([rescuer], timeout_s=10)
    assert (p.done, p.failed) == (1, 0)
    (job,) = assert_each_point_done_once(store, sweep_id, 1)
    assert job.attempts == 2 and "no heartbeat" in (job.last_error or "")
    assert runs(log)["1.0"] == 2 and log.read_text().count("done") == 1


def test_sigterm_lets_the_current_job_finish(store: Store, tmp_path: Path):
    log = tmp_path / "runs.log"
    sweep_id = submit(store, [1.0, 2.0], {"sleep_s": 1.5, "log": str(log)})
    (process,) = start_workers(store.url, 1, FAST, runner=run_fake_job)
    deadline = time.monotonic() + 30
    while not runs(log) and time.monotonic() < deadline:
        time.sleep(0.05)
    process.terminate()
    process.join(20)
    assert process.exitcode == 0
    p = wait_for(store, sweep_id, timeout_s=0)
    assert (p.done, p.queued, p.running) == (1, 1, 0)


def test_second_sigterm_releases_the_current_job(store: Store, tmp_path: Path):
    """Two signals release the job; a stream of them (an impatient Ctrl-C, or two sent so close
    that they merge into one) releases it too, and none interrupts the release."""
    log = tmp_path / "runs.log"
    sweep_id = submit(store, [1.0], {"sleep_s": 60, "log": str(log)})
    (process,) = start_workers(store.url, 1, FAST, runner=run_fake_job)
    deadline = time.monotonic() + 30
    while not runs(log) and time.monotonic() < deadline:
        time.sleep(0.05)
    process.terminate()
    time.sleep(0.3)
    deadline = time.monotonic() + 20
    while process.is_alive() and time.monotonic() < deadline:
        process.terminate()  # the second and every later one
        time.sleep(0.005)
    process.join(20)
    # 0, or SIGTERM's own exit if one lands after the worker's Python has finished (the
    # interpreter's exit restores the default action); what counts is the store, below
    assert process.exitcode in (0, -signal.SIGTERM), process.exitcode
    with transaction(store.sessions) as s:
        assert s.scalar(select(func.count()).select_from(Worker)) == 0  # finished: unregistered
    with transaction(store.sessions) as s:
        job = s.scalars(select(Job).where(Job.sweep_id == sweep_id)).one()
        assert (job.status, job.attempts, job.worker_id) == ("queued", 0, None)


def test_workers_reconnect_after_postgres_drops_their_connections(pg_url: str, tmp_path: Path):
    engine = make_engine(pg_url)
    store = Store(pg_url, engine, make_sessionmaker(engine))
    log = tmp_path / "runs.log"
    n_jobs = 40
    ratios = [round(0.05 + 0.01 * i, 4) for i in range(n_jobs)]
    sweep_id = submit(store, ratios, {"sleep_s": 0.1, "log": str(log)})
    processes = start_workers(pg_url, 2, FAST, runner=run_fake_job)
    terminated = 0
    try:
        for _ in range(3):  # a "restart": every server process of this database is killed
            deadline = time.monotonic() + 30
            while len(runs(log)) < 8 * (terminated + 1) and time.monotonic() < deadline:
                time.sleep(0.05)
            with psycopg.connect(pg_url.replace("+psycopg", ""), autocommit=True) as conn:
                rows = conn.execute(
                    "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                    "WHERE datname = current_database() AND pid <> pg_backend_pid()"
                ).fetchall()
                terminated += 1
                assert rows, "no worker connection to terminate"
        p = wait_for(store, sweep_id, timeout_s=60)
    finally:
        stop_workers(processes, timeout_s=20)
    assert (p.done, p.failed) == (n_jobs, 0)
    assert_each_point_done_once(store, sweep_id, n_jobs)
    engine.dispose()
