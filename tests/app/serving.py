"""`scissorlift serve` in a subprocess for end-to-end and browser tests."""

from __future__ import annotations

import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import closing, contextmanager
from pathlib import Path

import httpx2

ROOT = Path(__file__).resolve().parents[2]
# base URL -> pid of its `serve` process, its database, how many workers it was started with
SERVED: dict[str, tuple[int, Path, int]] = {}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def serving(db_dir: Path, workers: int = 2, wait_s: float = 30.0) -> Iterator[str]:
    """`serve` with `workers` local workers on a fresh SQLite file in db_dir; yields the base URL
    once the workers have registered."""
    port, url = free_port(), f"sqlite:///{db_dir / 'scissorlift.db'}"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("SCISSORLIFT_API_TOKEN", None)
    serve = subprocess.Popen(
        [sys.executable, "-m", "cli.service", "serve", "--port", str(port),
         "--workers", str(workers), "--db", url],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    base = f"http://127.0.0.1:{port}"
    try:
        assert serve.stdout is not None
        assert f"{base}/" in serve.stdout.readline()
        with httpx2.Client(base_url=base, timeout=30) as client:
            deadline = time.monotonic() + wait_s
            while time.monotonic() < deadline:
                try:
                    if client.get("/api/health").json()["live_workers"] == workers:
                        break
                except httpx2.TransportError:
                    pass
                time.sleep(0.2)
        SERVED[base] = (serve.pid, db_dir / "scissorlift.db", workers)
        yield base
    finally:
        SERVED.pop(base, None)
        serve.terminate()
        serve.wait(60)


def worker_pids(base: str) -> list[int]:
    """The pids of the worker processes `serve` at `base` spawned (its children running
    multiprocessing's spawn_main; not its resource tracker)."""
    (parent, _, _), pids = SERVED[base], []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            command = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue  # gone meanwhile
        if ppid == parent and b"spawn_main" in command:
            pids.append(int(stat.parent.name))
    return pids


@contextmanager
def workers_held(base: str, wait_s: float = 10.0) -> Iterator[None]:
    """Freeze `serve`'s workers (SIGSTOP) for the block, so a test can see work queued and not yet
    started whatever the machine's speed; SIGCONT after it, also on failure.

    A worker frozen inside a write transaction would hold SQLite's write lock and block the API:
    the workers are frozen only at a moment the test itself can take that lock (and let it go)."""
    _, database, workers = SERVED[base]
    pids = worker_pids(base)
    assert len(pids) == workers, pids
    deadline = time.monotonic() + wait_s
    while True:
        for pid in pids:
            os.kill(pid, signal.SIGSTOP)
        try:
            with closing(sqlite3.connect(database, timeout=0, isolation_level=None)) as db:
                db.execute("BEGIN IMMEDIATE")
                db.execute("ROLLBACK")
            break
        except sqlite3.OperationalError:  # "database is locked": one was mid-write; retry
            for pid in pids:
                os.kill(pid, signal.SIGCONT)
            assert time.monotonic() < deadline, "the workers never left the write lock"
            time.sleep(0.05)
    try:
        yield
    finally:
        for pid in pids:
            os.kill(pid, signal.SIGCONT)
