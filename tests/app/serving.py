"""`scissorlift serve` in a subprocess for end-to-end and browser tests."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[2]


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
        with httpx.Client(base_url=base, timeout=30) as client:
            deadline = time.monotonic() + wait_s
            while time.monotonic() < deadline:
                try:
                    if client.get("/api/health").json()["live_workers"] == workers:
                        break
                except httpx.TransportError:
                    pass
                time.sleep(0.2)
        yield base
    finally:
        serve.terminate()
        serve.wait(60)
