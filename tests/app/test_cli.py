"""The service CLI against a live server (uvicorn on 127.0.0.1) with an in-process fake worker."""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx2
import pytest
import typer
import uvicorn
from sqlalchemy import text
from typer.testing import CliRunner

from app.api.main import create_app
from app.settings import Settings
from app.store import migrate
from app.store.db import make_engine
from cli import service
from cli.service import register
from tests.app.conftest import Store
from tests.app.fake_jobs import run_fake_job
from workers.loop import Worker, WorkerConfig

runner = CliRunner()


def cli() -> typer.Typer:
    app = typer.Typer()
    register(app)
    return app


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def live_server(store: Store, tmp_path: Path, with_worker: bool) -> Iterator[str]:
    """The API on uvicorn in a thread, with an in-process fake worker or none (jobs stay queued)."""
    port = free_port()
    app = create_app(Settings(database_url=store.url, frontend_dir=tmp_path / "none"))
    uv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    serving = threading.Thread(target=uv.run, daemon=True)
    serving.start()
    worker = Worker(store.sessions, WorkerConfig(poll_interval_s=0.05), runner=run_fake_job)
    working = threading.Thread(target=worker.run, daemon=True)
    if with_worker:
        working.start()
    deadline = time.monotonic() + 10
    while not uv.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    worker.stop.set()
    uv.should_exit = True
    if with_worker:
        working.join(5)
    serving.join(5)


@pytest.fixture
def server(store: Store, tmp_path: Path) -> Iterator[str]:
    with live_server(store, tmp_path, with_worker=True) as url:
        yield url


@pytest.fixture
def idle_server(store: Store, tmp_path: Path) -> Iterator[str]:
    with live_server(store, tmp_path, with_worker=False) as url:
        yield url


def test_submit_wait_status_and_results(server: str, tmp_path: Path):
    body = tmp_path / "sweep.json"
    body.write_text(json.dumps({"scenario": "tilt", "stiffness_ratios": [0.5, 1, 2]}))
    submitted = runner.invoke(cli(), ["sweep", "submit", str(body), "--server", server, "--wait"])
    assert submitted.exit_code == 0, submitted.output
    assert "sweep 1: queued, 3 point(s)" in submitted.output
    status = runner.invoke(cli(), ["sweep", "status", "1", "--server", server])
    assert status.exit_code == 0 and "done; 3/3 done" in status.output
    table = runner.invoke(cli(), ["sweep", "results", "1", "--server", server])
    assert table.exit_code == 0 and "10.5" in table.output
    exported = runner.invoke(cli(), ["sweep", "results", "1", "--server", server, "--csv"])
    assert exported.output.splitlines()[0].startswith("stiffness_ratio,threshold,unit")
    assert len(exported.output.splitlines()) == 4


@pytest.fixture
def wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    """Tables at 250 columns, whatever the terminal (or COLUMNS) the tests run under."""
    monkeypatch.setattr(service.console, "width", 250)


def test_a_response_sweeps_results_are_its_metrics(server: str, tmp_path: Path, wide_console: None):
    """Until session 22 a response sweep's table showed its threshold columns: all None."""
    body = tmp_path / "response.json"
    body.write_text(json.dumps({"kind": "response", "test": "curb", "stiffness_ratios": [0.5]}))
    assert runner.invoke(cli(), ["sweep", "submit", str(body), "--server", server, "--wait"])
    table = runner.invoke(cli(), ["sweep", "results", "1", "--server", server])
    assert table.exit_code == 0, table.output
    head, row = table.output.splitlines()[2], table.output.splitlines()[4]
    assert "pitch_frequency_hz" in head and "threshold" not in head
    assert row.split("│")[1:3] == [" 0.5             ", " 1.5                "], row


def test_chapter4_queues_the_seven_readings_and_tables_them_beside_the_thesis(
    server: str, wide_console: None
):
    args = ["sweep", "chapter4", "--server", server, "--resolution", "coarse", "--wait"]
    done = runner.invoke(cli(), args)
    assert done.exit_code == 0, done.output
    assert "batch 1: sweeps 1, 2, 3, 4, 5, 6, 7 queued" in done.output
    rows = {line.split("│")[1].strip(): line for line in done.output.splitlines() if "│" in line}
    assert set(rows) >= {"tilt table", "lateral force, held step", "fall arrest, 3.35 m drop"}
    # fake thresholds are 10 + SR: 11 at SR 1 against the thesis's 7.21 deg
    assert "11 (7.21, +52.6 %)" in rows["tilt table"]
    shown = runner.invoke(cli(), ["sweep", "chapter4", "--server", server, "--show"])
    assert shown.exit_code == 0 and "queued" not in shown.output
    assert "11 (7.21, +52.6 %)" in shown.output  # what is stored, with nothing more queued
    assert len(httpx2.get(f"{server}/api/sweeps").json()) == 7
    refused = runner.invoke(cli(), ["sweep", "chapter4", "--server", server, "--resolution", "x"])
    assert refused.exit_code == 2 and "resolution" in refused.output


def test_submit_batch_and_bad_input(server: str, tmp_path: Path):
    batch = tmp_path / "batch.json"
    sweep = {"scenario": "lateral", "stiffness_ratios": [1.0]}
    batch.write_text(json.dumps({"sweeps": [sweep, {**sweep, "stiffness_ratios": [3.0]}]}))
    submitted = runner.invoke(cli(), ["sweep", "submit", str(batch), "--server", server])
    assert submitted.exit_code == 0 and submitted.output.count("point(s)") == 2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"scenario": "tilt", "stiffness_ratios": [99]}))
    refused = runner.invoke(cli(), ["sweep", "submit", str(bad), "--server", server])
    assert refused.exit_code == 2 and "0.05..20" in refused.output
    missing = runner.invoke(cli(), ["sweep", "status", "999999", "--server", server])
    assert missing.exit_code == 2 and "404" in missing.output
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    unreadable = runner.invoke(cli(), ["sweep", "submit", str(broken), "--server", server])
    assert unreadable.exit_code == 2 and "not valid JSON" in unreadable.output


def test_db_upgrade_and_refusal_of_old_schema(empty_database_url: str):
    upgraded = runner.invoke(cli(), ["db", "upgrade", "--db", empty_database_url])
    assert upgraded.exit_code == 0 and migrate.head_revision() in upgraded.output
    engine = make_engine(empty_database_url)
    with engine.begin() as conn:
        conn.execute(text("UPDATE alembic_version SET version_num = '0000'"))
    engine.dispose()
    refused = runner.invoke(cli(), ["worker", "--db", empty_database_url])
    assert refused.exit_code == 1 and "scissorlift db upgrade" in refused.output


def test_serve_refuses_public_binding_without_token(tmp_path: Path, monkeypatch):
    monkeypatch.delenv("SCISSORLIFT_API_TOKEN", raising=False)
    url = f"sqlite:///{tmp_path / 'x.db'}"
    refused = runner.invoke(cli(), ["serve", "--host", "0.0.0.0", "--db", url, "--workers", "0"])
    assert refused.exit_code == 2 and "SCISSORLIFT_API_TOKEN" in refused.output


def test_an_unreachable_service_is_an_error_not_a_traceback(tmp_path: Path):
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps({"scenario": "tilt", "stiffness_ratios": [1.0]}))
    url = f"http://127.0.0.1:{free_port()}"  # nothing listens there
    for args in (["sweep", "submit", str(sweep)], ["sweep", "status", "1"]):
        result = runner.invoke(cli(), [*args, "--server", url])
        assert result.exit_code == 1, result.output
        assert f"cannot reach the service at {url}" in result.output
        assert "Traceback" not in result.output and result.exception is not None
        assert isinstance(result.exception, SystemExit)


def test_list_cancel_and_delete(idle_server: str, tmp_path: Path):
    """No worker runs, so the points stay queued for `cancel` to act on."""

    def sweep(*args: str, **kwargs: Any) -> Any:
        return runner.invoke(cli(), ["sweep", *args, "--server", idle_server], **kwargs)

    body = tmp_path / "sweep.json"
    body.write_text(json.dumps({"scenario": "curb", "stiffness_ratios": [0.5, 1, 2],
                                "options": {"resolution": "coarse"}}))  # fmt: skip
    assert sweep("submit", str(body)).exit_code == 0
    listed = sweep("list")
    assert listed.exit_code == 0, listed.output
    row = next(ln for ln in listed.output.splitlines() if "curb" in ln)
    assert "0.5, 1, 2" in row and "resolution coarse" in row and "0/3" in row
    cancelled = sweep("cancel", "1")
    assert cancelled.exit_code == 0 and "3 cancelled, 0 still running" in cancelled.output
    again = sweep("cancel", "1")
    assert again.exit_code == 0  # cancelling a cancelled sweep is not an error
    kept = sweep("delete", "1", input="n\n")
    assert kept.exit_code == 1 and "Aborted" in kept.output  # asked, and refused
    assert "cancelled" in sweep("status", "1").output
    deleted = sweep("delete", "1", "--yes")
    assert deleted.exit_code == 0 and "sweep 1 deleted" in deleted.output
    gone = sweep("status", "1")
    assert gone.exit_code == 2 and "404" in gone.output
