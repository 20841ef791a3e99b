"""Worker processes: `--concurrency N` processes, signals, schema check before work starts.

SIGTERM (or SIGINT) once: finish the current job, then exit. A second signal, or `grace_s`
elapsed after the first: give the current job back to the queue and exit. Signals after that are
ignored, so they cannot interrupt the release (the job would then wait for the stale-job requeue
with one attempt more).
"""

from __future__ import annotations

import logging
import multiprocessing
import signal
import time
from multiprocessing.process import BaseProcess
from typing import Any

from app.settings import Settings
from app.store.db import make_engine, make_sessionmaker
from app.store.migrate import ensure_schema
from workers.loop import Runner, Shutdown, Worker, WorkerConfig, default_runner

log = logging.getLogger("scissorlift.worker")
DEFAULT_GRACE_S = 600.0


def run_worker(
    database_url: str,
    config: WorkerConfig,
    runner: Runner = default_runner,
    grace_s: float = DEFAULT_GRACE_S,
    max_jobs: int | None = None,
    child: bool = False,
) -> int:
    """Run one worker in this process until a signal (or `max_jobs`); returns jobs handled."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    if runner is default_runner:
        import sim.jobs  # noqa: F401 - import the physics before the first claim, not during it
    engine = make_engine(database_url)
    worker = Worker(make_sessionmaker(engine), config, runner)
    signals = {"count": 0, "shutting_down": False}

    def on_signal(signum: int, _frame: Any) -> None:
        if signals["shutting_down"]:  # a third Ctrl-C must not interrupt the job's release
            return
        signals["count"] += 1
        if signals["count"] == 1 and worker.current_job is not None:
            log.info(
                "signal %d: finishing job %d (at most %g s)", signum, worker.current_job.id, grace_s
            )
            signal.setitimer(signal.ITIMER_REAL, max(grace_s, 0.001))
        worker.stop.set()
        if signals["count"] > 1 or signum == signal.SIGALRM:
            signals["shutting_down"] = True
            raise Shutdown

    for signum in (signal.SIGTERM, signal.SIGINT, signal.SIGALRM):
        signal.signal(signum, on_signal)
    if child:  # Ctrl-C reaches the whole process group; the parent decides for its children
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return worker.run(max_jobs=max_jobs)
    finally:
        engine.dispose()


def start_workers(
    database_url: str, concurrency: int, config: WorkerConfig, runner: Runner = default_runner
) -> list[BaseProcess]:
    """Start `concurrency` worker processes (spawned: no state shared with the parent)."""
    context = multiprocessing.get_context("spawn")
    processes: list[BaseProcess] = []
    for i in range(concurrency):
        process = context.Process(
            target=run_worker,
            args=(database_url, config, runner),
            kwargs={"child": True},
            name=f"worker-{i}",
        )
        process.start()
        processes.append(process)
    return processes


def stop_workers(processes: list[BaseProcess], timeout_s: float = DEFAULT_GRACE_S + 5) -> None:
    """SIGTERM every worker (each finishes or releases its job), then wait; kill stragglers."""
    for process in processes:
        if process.is_alive() and process.pid is not None:
            process.terminate()
    deadline = time.monotonic() + timeout_s
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()
            process.join()


def run_pool(settings: Settings, concurrency: int, runner: Runner = default_runner) -> None:
    """`scissorlift worker`: check the schema, then run N workers until SIGTERM/SIGINT."""
    engine = make_engine(settings.database_url)
    try:
        ensure_schema(engine, settings.database_url)
    finally:
        engine.dispose()
    config = WorkerConfig.from_settings(settings)
    if concurrency == 1:
        run_worker(settings.database_url, config, runner)
        return
    processes = start_workers(settings.database_url, concurrency, config, runner)
    stopping = {"flag": False}

    def on_signal(_signum: int, _frame: Any) -> None:
        if stopping["flag"]:  # second signal: pass it on, so workers release their jobs
            for process in processes:
                if process.is_alive():
                    process.terminate()
        stopping["flag"] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    while not stopping["flag"]:
        for i, process in enumerate(processes):
            if not process.is_alive() and not stopping["flag"]:
                log.warning("%s exited with %s; restarting", process.name, process.exitcode)
                processes[i] = start_workers(settings.database_url, 1, config, runner)[0]
        time.sleep(0.5)
    stop_workers(processes)
