"""Process-level behaviour: `scissorlift worker --concurrency N`; store import layering."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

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
