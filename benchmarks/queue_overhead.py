"""Queue overhead per job (claim + store, ms) on SQLite and Postgres, and the speed-up of two
worker processes over one on a sweep.

    .venv/bin/python benchmarks/queue_overhead.py                    # real threshold sims
    .venv/bin/python benchmarks/queue_overhead.py --kind response    # real curb responses
    .venv/bin/python benchmarks/queue_overhead.py --kind cpu         # CPU-bound stand-in job
    .venv/bin/python benchmarks/queue_overhead.py --postgres URL     # default: local server

The stand-in `cpu` job burns about `--job-s` seconds of CPU in the worker process, so the
speed-up measures the queue and the processes, not the physics.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import psycopg  # noqa: E402

from app.store import migrate, queue, sweeps  # noqa: E402
from app.store.db import make_engine, make_sessionmaker, transaction  # noqa: E402
from workers.loop import WorkerConfig, default_runner  # noqa: E402
from workers.pool import start_workers, stop_workers  # noqa: E402

OUTCOME = {"threshold": 12.0, "unit": "deg", "simulations": 5, "success": True,
           "provenance": {"time_step_s": 1e-3}}  # fmt: skip


def cpu_job(kind: str, spec: dict[str, Any]) -> dict[str, Any]:
    """A stand-in job: spin the CPU for options.job_s seconds (process time, not sleep)."""
    end = time.process_time() + float(spec["options"]["job_s"])
    x = 0
    while time.process_time() < end:
        x += 1
    return {**OUTCOME, "stiffness_ratio": spec["stiffness_ratio"], "spins": x}


def submit(sessions: Any, kind: str, scenario: str, ratios: list[float], options: dict) -> int:
    request = sweeps.SweepRequest(kind, scenario, ratios, options)
    with transaction(sessions, write=True) as s:
        code = f"bench-{uuid.uuid4().hex}"  # never reuse a previous run's points
        return sweeps.create_sweep(s, request, code_version=code, max_attempts=1).id


def overhead(url: str, n_jobs: int) -> tuple[float, float]:
    """Median claim and store time (ms) per job, one worker in-process, trivial job."""
    engine = make_engine(url)
    sessions = make_sessionmaker(engine)
    submit(sessions, "threshold", "tilt", [0.05 + i * 1e-3 for i in range(n_jobs)], {})
    claims, stores = [], []
    while True:
        t0 = time.perf_counter()
        with transaction(sessions, write=True) as s:
            job = queue.claim(s, "bench")
        t1 = time.perf_counter()
        if job is None:
            break
        with transaction(sessions, write=True) as s:
            queue.finish(s, job, dict(OUTCOME))
        claims.append(t1 - t0)
        stores.append(time.perf_counter() - t1)
    engine.dispose()
    return statistics.median(claims) * 1e3, statistics.median(stores) * 1e3


def drain_time(url: str, processes: int, kind: str, n_jobs: int, job_s: float) -> float:
    """Wall time for `processes` worker processes to drain one sweep of n_jobs points."""
    engine = make_engine(url)
    sessions = make_sessionmaker(engine)
    config = WorkerConfig(poll_interval_s=0.02, heartbeat_interval_s=1.0)
    runner = cpu_job if kind == "cpu" else default_runner
    workers = start_workers(url, processes, config, runner=runner)
    time.sleep(3.0)  # let the processes start and import their modules before the clock runs
    ratios = [round(0.5 + 0.25 * i, 3) for i in range(n_jobs)]
    if kind == "response":
        start = time.perf_counter()
        sweep_id = submit(sessions, "response", "curb", ratios, {"duration_s": 2.0})
    else:
        options = {"job_s": job_s} if kind == "cpu" else {"resolution": "coarse"}
        start = time.perf_counter()
        sweep_id = submit(sessions, "threshold", "tilt", ratios, options)
    try:
        while True:
            with transaction(sessions) as s:
                p = sweeps.progress(s, [sweep_id])[sweep_id]
            if p.done + p.failed == p.total:
                break
            if not any(w.is_alive() for w in workers):
                sys.exit("the worker processes died; see their output above")
            time.sleep(0.1)
        elapsed = time.perf_counter() - start
        with transaction(sessions) as s:
            unsuccessful = [r.message for _j, r, _t in sweeps.sweep_points(s, sweep_id)
                            if r is None or not r.success]  # fmt: skip
    finally:
        stop_workers(workers, timeout_s=30)
        engine.dispose()
    if p.failed or unsuccessful:
        sys.exit(
            f"{p.failed} of {p.total} jobs failed, {len(unsuccessful)} without a result "
            f"({unsuccessful[:1]}): is sim.jobs.run_job('{kind}') ready?"
        )
    return elapsed


def pg_database(admin_url: str) -> str | None:
    try:
        with psycopg.connect(admin_url, autocommit=True, connect_timeout=2) as conn:
            name = f"scissorlift_bench_{uuid.uuid4().hex[:8]}"
            conn.execute(f'CREATE DATABASE "{name}"')
    except psycopg.Error as exc:
        print(f"postgres: unreachable ({exc}); skipped")
        return None
    return admin_url.rsplit("/", 1)[0] + f"/{name}"


def drop_pg_database(admin_url: str, url: str) -> None:
    with psycopg.connect(admin_url, autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{url.rsplit("/", 1)[1]}" WITH (FORCE)')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kind", choices=["threshold", "response", "cpu"], default="threshold")
    parser.add_argument("--jobs", type=int, default=300, help="jobs for the overhead run")
    parser.add_argument("--sweep-points", type=int, default=16, help="points in the speed-up sweep")
    parser.add_argument("--job-s", type=float, default=1.0, help="CPU seconds per cpu job")
    parser.add_argument("--postgres", default="postgresql://postgres@127.0.0.1:5432/postgres")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        urls = {"sqlite": f"sqlite:///{Path(tmp) / 'bench.db'}"}
        pg = pg_database(args.postgres)
        if pg:
            urls["postgres"] = pg
        try:
            for name, url in urls.items():
                migrate.upgrade(url)
                claim_ms, store_ms = overhead(url, args.jobs)
                print(
                    f"{name:8s} queue overhead per job: claim {claim_ms:.2f} ms + store "
                    f"{store_ms:.2f} ms = {claim_ms + store_ms:.2f} ms (median of {args.jobs})"
                )
            sweep_url = urls["sqlite"]
            one = drain_time(sweep_url, 1, args.kind, args.sweep_points, args.job_s)
            two = drain_time(sweep_url, 2, args.kind, args.sweep_points, args.job_s)
            print(
                f"sweep of {args.sweep_points} {args.kind} jobs on sqlite: 1 worker {one:.2f} s, "
                f"2 workers {two:.2f} s, speed-up {one / two:.2f}"
            )
        finally:
            if pg:
                drop_pg_database(args.postgres, pg)


if __name__ == "__main__":
    main()
