"""One worker: claim a job, run it here (in this process), store the result, heartbeat meanwhile.

Glue only: the queue semantics live in `app.store.queue`, the physics in `sim.jobs.run_job`.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
import traceback
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

from sqlalchemy.orm import Session, sessionmaker

from app.settings import Settings
from app.store import queue
from app.store.db import transaction
from app.store.errors import LostClaim, StoreError, TransientStoreError

log = logging.getLogger("scissorlift.worker")

Runner = Callable[[str, dict[str, Any]], dict[str, Any]]


class Shutdown(BaseException):
    """Raised in the main thread to abandon the current job (second signal or grace expired)."""


@dataclass(frozen=True)
class WorkerConfig:
    heartbeat_interval_s: float = 2.0
    stale_after_s: float = 30.0
    poll_interval_s: float = 0.5

    @classmethod
    def from_settings(cls, settings: Settings) -> WorkerConfig:
        return cls(
            heartbeat_interval_s=settings.heartbeat_interval_s,
            stale_after_s=settings.stale_after_s,
            poll_interval_s=settings.poll_interval_s,
        )


def default_runner(kind: str, spec: dict[str, Any]) -> dict[str, Any]:
    """The production runner: the physics' one entry point."""
    from sim.jobs import run_job

    return run_job(kind, spec)


def is_input_error(exc: BaseException) -> bool:
    """Bad input will fail the same way every time, so it is not retried."""
    try:
        from sim.limits import InputError
    except ImportError:  # pragma: no cover - sim is part of this repository
        return False
    return isinstance(exc, InputError)


class Worker:
    """Claims and runs jobs until `stop` is set; `current_job` is what it holds right now."""

    def __init__(
        self,
        sessions: sessionmaker[Session],
        config: WorkerConfig,
        runner: Runner = default_runner,
        worker_id: str | None = None,
    ):
        self.sessions = sessions
        self.config = config
        self.runner = runner
        self.worker_id = worker_id or f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"
        self.stop = threading.Event()
        self._closed = threading.Event()  # heartbeats go on while a stopping worker finishes
        self.current_job: queue.ClaimedJob | None = None
        self.jobs_done = 0

    def run(self, max_jobs: int | None = None) -> int:
        """Work until stopped (or `max_jobs` jobs); returns the number of jobs handled."""
        self._retry(
            lambda s: queue.register_worker(s, self.worker_id, socket.gethostname(), os.getpid())
        )
        beat = threading.Thread(target=self._heartbeat_loop, name="heartbeat", daemon=True)
        beat.start()
        next_requeue = 0.0
        try:
            while not self.stop.is_set() and (max_jobs is None or self.jobs_done < max_jobs):
                try:
                    if time.monotonic() >= next_requeue:
                        self._write(lambda s: queue.requeue_stale(s, self.config.stale_after_s))
                        next_requeue = time.monotonic() + self.config.heartbeat_interval_s
                    job = self._write(lambda s: queue.claim(s, self.worker_id))
                except TransientStoreError as exc:
                    log.warning("database unavailable (%s); retrying", exc)
                    self.stop.wait(self.config.poll_interval_s)
                    continue
                if job is None:
                    self.stop.wait(self.config.poll_interval_s)
                    continue
                if self.stop.is_set():  # the signal came while claiming: give the job back
                    self._quietly(partial(queue.release, job=job))
                    break
                self._handle(job)
        except Shutdown:
            log.info("worker %s shutting down", self.worker_id)
        finally:
            held = self.current_job
            self.stop.set()
            self._closed.set()
            if held is not None:
                self._quietly(lambda s: queue.release(s, held))
            self._quietly(lambda s: queue.unregister_worker(s, self.worker_id))
            beat.join(timeout=self.config.heartbeat_interval_s + 1)
        return self.jobs_done

    def _handle(self, job: queue.ClaimedJob) -> None:
        self.current_job = job
        try:
            outcome = self.runner(job.kind, job.spec)
        except Exception as exc:  # a job's bug must not kill the worker; it is recorded
            permanent = is_input_error(exc)
            error = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            if not permanent:
                error += "\n" + traceback.format_exc(limit=8)
            self._store(partial(queue.fail, job=job, error=error, permanent=permanent))
        else:
            self._store(partial(queue.finish, job=job, outcome=outcome))
        self.current_job = None
        self.jobs_done += 1

    def _store(self, write: Callable[[Session], Any]) -> None:
        """Write a job's outcome, retrying through connection loss; drop it if the claim is lost."""
        delay = 0.2
        while True:
            try:
                self._write(write)
                return
            except LostClaim as exc:
                log.warning("%s; outcome discarded", exc)
                return
            except TransientStoreError as exc:
                log.warning("storing outcome failed (%s); retrying", exc)
                time.sleep(delay)
                delay = min(delay * 2, 5.0)

    def _heartbeat_loop(self) -> None:
        while not self._closed.wait(self.config.heartbeat_interval_s):
            job = self.current_job
            self._quietly(
                partial(queue.heartbeat, worker_id=self.worker_id, job_id=job.id if job else None)
            )

    def _write(self, fn: Callable[[Session], Any]) -> Any:
        with transaction(self.sessions, write=True) as session:
            return fn(session)

    def _retry(self, fn: Callable[[Session], Any]) -> Any:
        while True:
            try:
                return self._write(fn)
            except TransientStoreError as exc:
                log.warning("database unavailable (%s); retrying", exc)
                time.sleep(self.config.poll_interval_s)

    def _quietly(self, fn: Callable[[Session], Any]) -> None:
        try:
            self._write(fn)
        except StoreError as exc:
            log.warning("worker %s: %s", self.worker_id, exc)
