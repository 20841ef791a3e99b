"""End to end: `serve` on a temporary SQLite file runs real simulations for an HTTP sweep."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import httpx2
import pytest
import typer
from typer.testing import CliRunner

from cli.service import register
from tests.app.serving import serving


def physics_ready() -> str | None:
    """None if the threshold scenarios can be run, else why not."""
    try:
        from sim.scenarios import run_threshold  # noqa: F401
    except ImportError as exc:
        return f"sim.scenarios.run_threshold cannot be imported yet ({exc})"
    return None


@pytest.fixture
def served(tmp_path: Path) -> Iterator[str]:
    """`serve` with 2 local workers on a temporary SQLite file; yields the base URL."""
    with serving(tmp_path) as base:
        yield base


def run_sweep(base: str, body: dict, timeout_s: float) -> tuple[int, list[dict]]:
    with httpx2.Client(base_url=base, timeout=30) as client:
        created = client.post("/api/sweeps", json=body)
        assert created.status_code == 201, created.text
        sweep_id = created.json()["id"]
        deadline = time.monotonic() + timeout_s
        while (sweep := client.get(f"/api/sweeps/{sweep_id}").json())["status"] not in (
            "done", "failed", "cancelled",
        ) and time.monotonic() < deadline:  # fmt: skip
            time.sleep(0.5)
        assert sweep["status"] == "done", client.get(f"/api/sweeps/{sweep_id}/points").text
        return sweep_id, client.get(f"/api/sweeps/{sweep_id}/results").json()


def cli_results(base: str, sweep_id: int) -> list[str]:
    app = typer.Typer()
    register(app)
    shown = CliRunner().invoke(app, ["sweep", "results", str(sweep_id), "--server", base, "--csv"])
    assert shown.exit_code == 0, shown.output
    return shown.output.splitlines()


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.skipif(physics_ready() is not None, reason=str(physics_ready()))
def test_serve_runs_real_threshold_simulations(served: str):
    body = {"scenario": "tilt", "stiffness_ratios": [0.5, 2.0], "options": {"resolution": "coarse"}}
    sweep_id, results = run_sweep(served, body, timeout_s=800)
    assert [r["stiffness_ratio"] for r in results] == [0.5, 2.0]
    for r in results:
        assert r["success"] and r["threshold"] is not None and r["threshold"] > 0
        assert r["unit"] and r["simulations"] >= 1 and r["provenance"]
        assert r["iso16368_rigid"] is not None
        assert "lift-off" in r["criterion"] and r["details"]["simulated_s"] > 0
    assert results[0]["threshold"] < results[1]["threshold"]  # softer tips at a smaller angle
    assert len(cli_results(served, sweep_id)) == 3


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_serve_runs_real_response_simulations_with_time_series(served: str):
    body = {"kind": "response", "test": "curb", "stiffness_ratios": [0.5, 2.0],
            "options": {"duration_s": 2.0}}  # fmt: skip
    sweep_id, results = run_sweep(served, body, timeout_s=240)
    assert [r["stiffness_ratio"] for r in results] == [0.5, 2.0]
    frequencies = [r["metrics"]["pitch_frequency_hz"] for r in results]
    assert all(r["success"] and r["has_timeseries"] for r in results)
    assert frequencies[1] > frequencies[0]  # stiffer bushings: higher pitch frequency
    assert results[0]["provenance"]["params"]
    with httpx2.Client(base_url=served) as client:
        series = client.get(f"/api/results/{results[0]['result_id']}/timeseries").json()
    assert series["columns"][0] == "t_s" and len(series["data"]) > 100
    assert len(cli_results(served, sweep_id)) == 3
