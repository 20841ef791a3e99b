"""End to end: `serve` on a temporary SQLite file runs real simulations for an HTTP sweep."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
import typer
from typer.testing import CliRunner

from cli.service import register

ROOT = Path(__file__).resolve().parents[2]


def physics_ready() -> str | None:
    """None if the threshold scenarios can be run, else why not."""
    try:
        from sim.scenarios import run_threshold  # noqa: F401
    except ImportError as exc:
        return f"sim.scenarios.run_threshold cannot be imported yet ({exc})"
    return None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.skipif(physics_ready() is not None, reason=str(physics_ready()))
def test_serve_runs_real_simulations_and_returns_them(tmp_path: Path):
    port, url = free_port(), f"sqlite:///{tmp_path / 'scissorlift.db'}"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("SCISSORLIFT_API_TOKEN", None)
    serve = subprocess.Popen(
        [sys.executable, "-m", "cli.service", "serve", "--port", str(port), "--workers", "2",
         "--db", url],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    base = f"http://127.0.0.1:{port}"
    try:
        assert serve.stdout is not None
        assert f"http://127.0.0.1:{port}/" in serve.stdout.readline()
        with httpx.Client(base_url=base, timeout=30) as client:
            for _ in range(100):
                try:
                    if client.get("/api/health").status_code == 200:
                        break
                except httpx.TransportError:
                    time.sleep(0.2)
            body = {"scenario": "tilt", "stiffness_ratios": [0.5, 2.0],
                    "options": {"resolution": "coarse"}}  # fmt: skip
            created = client.post("/api/sweeps", json=body)
            assert created.status_code == 201, created.text
            sweep_id = created.json()["id"]
            deadline = time.monotonic() + 800
            while (sweep := client.get(f"/api/sweeps/{sweep_id}").json())["status"] not in (
                "done", "failed", "cancelled",
            ) and time.monotonic() < deadline:  # fmt: skip
                time.sleep(1)
            assert sweep["status"] == "done", client.get(f"/api/sweeps/{sweep_id}/points").text
            results = client.get(f"/api/sweeps/{sweep_id}/results").json()
            assert client.get("/api/health").json()["live_workers"] == 2
        assert [r["stiffness_ratio"] for r in results] == [0.5, 2.0]
        for r in results:
            assert r["success"] and r["threshold"] is not None and r["threshold"] > 0
            assert r["unit"] and r["simulations"] >= 1 and r["provenance"]
        app = typer.Typer()
        register(app)
        shown = CliRunner().invoke(app, ["sweep", "results", str(sweep_id), "--server", base,
                                         "--csv"])  # fmt: skip
        assert shown.exit_code == 0 and len(shown.output.splitlines()) == 3
    finally:
        serve.terminate()
        serve.wait(60)
