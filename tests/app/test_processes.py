"""Process-level behaviour: `scissorlift worker --concurrency N`; store import layering."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx2
from sqlalchemy import func, select

from app.store import queue
from app.store.db import transaction
from app.store.models import Worker
from tests.app.conftest import Store

ROOT = Path(__file__).resolve().parents[2]


def test_store_imports_neither_fastapi_nor_pybullet():
    code = (
        "import sys, app.store.queue, app.store.sweeps, app.store.migrate, app.store.db; "
        "bad = {'fastapi', 'pybullet', 'starlette'} & set(sys.modules); "
        "sys.exit(f'app.store imported {bad}' if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr + done.stdout


def test_worker_command_runs_n_processes_and_stops_on_sigterm(store: Store):
    command = [sys.executable, "-m", "cli.service", "worker", "--db", store.url,
               "--concurrency", "2"]  # fmt: skip
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 30
        live = 0
        while live < 2 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.2)
            with transaction(store.sessions) as s:
                live = queue.live_workers(s, 30)
        assert live == 2, process.stdout.read() if process.stdout and process.poll() else live
        process.send_signal(signal.SIGTERM)
        assert process.wait(30) == 0
    finally:
        if process.poll() is None:
            process.kill()
    with transaction(store.sessions) as s:
        assert s.scalar(select(func.count()).select_from(Worker)) == 0  # each one unregistered


def test_serve_takes_its_port_from_the_environment_and_names_a_bad_one(tmp_path: Path):
    """SCISSORLIFT_PORT / SCISSORLIFT_HOST are settings (app.settings): `serve` honours them
    (until session 18 it listened on 8000 whatever the environment said); a flag still wins."""
    from tests.app.serving import free_port

    port = free_port()
    env = {**os.environ, "SCISSORLIFT_PORT": str(port), "PYTHONUNBUFFERED": "1"}
    env.pop("SCISSORLIFT_API_TOKEN", None)
    command = [sys.executable, "-m", "cli.service", "serve", "--workers", "0", "--db",
               f"sqlite:///{tmp_path / 'scissorlift.db'}"]  # fmt: skip
    process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        assert process.stdout is not None
        assert f"http://127.0.0.1:{port}/" in process.stdout.readline()
        deadline, status = time.monotonic() + 30, None
        while status is None and time.monotonic() < deadline:
            try:
                status = httpx2.get(f"http://127.0.0.1:{port}/api/limits", timeout=5).status_code
            except httpx2.TransportError:
                time.sleep(0.2)
        assert status == 200
    finally:
        process.terminate()
        process.wait(30)
    wide = {**env, "SCISSORLIFT_PORT": "70000", "COLUMNS": "200"}  # the message on one line
    bad = subprocess.run(command, cwd=ROOT, env=wide, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert "'--port' (env var: 'SCISSORLIFT_PORT')" in bad.stderr, bad.stderr
    assert "less than or equal to 65535" in bad.stderr, bad.stderr
