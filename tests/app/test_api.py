"""The HTTP API: interface, validation messages, exports, security, restarts."""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.api.main import UnsafeBinding, create_app
from app.settings import Settings
from app.store import queue
from app.store.db import transaction
from tests.app.conftest import Store
from tests.app.fake_jobs import run_fake_job

TILT = {"scenario": "tilt", "stiffness_ratios": [0.5, 1, 2], "options": {}}


def make_client(url: str, tmp_path: Path, **settings) -> TestClient:
    settings.setdefault("frontend_dir", tmp_path / "no-frontend")
    return TestClient(create_app(Settings(database_url=url, **settings)))


@pytest.fixture
def client(store: Store, tmp_path: Path) -> Iterator[TestClient]:
    with make_client(store.url, tmp_path) as c:
        yield c


def run_queued_jobs(store: Store) -> int:
    """Play the worker in-process with the fake runner."""
    n = 0
    while True:
        with transaction(store.sessions, write=True) as s:
            job = queue.claim(s, "test-worker")
        if job is None:
            return n
        with transaction(store.sessions, write=True) as s:
            queue.finish(s, job, run_fake_job(job.kind, job.spec))
        n += 1


def test_submit_read_and_export_a_sweep(client: TestClient, store: Store):
    created = client.post("/api/sweeps", json=TILT)
    assert created.status_code == 201
    sweep = created.json()
    assert sweep["status"] == "queued"
    assert sweep["progress"] == {
        "done": 0,
        "total": 3,
        "failed": 0,
        "queued": 3,
        "running": 0,
        "cancelled": 0,
    }
    assert run_queued_jobs(store) == 3
    read = client.get(f"/api/sweeps/{sweep['id']}").json()
    assert read["status"] == "done" and read["progress"]["done"] == 3
    results = client.get(f"/api/sweeps/{sweep['id']}/results").json()
    assert [r["stiffness_ratio"] for r in results] == [0.5, 1.0, 2.0]
    assert {"threshold", "unit", "simulations", "iso16368_rigid", "provenance"} <= set(results[0])
    assert results[0]["threshold"] == 10.5 and results[0]["unit"] == "deg"
    exported = client.get(f"/api/sweeps/{sweep['id']}/results", params={"format": "csv"})
    assert exported.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(exported.text)))
    assert [float(r["threshold"]) for r in rows] == [10.5, 11.0, 12.0]
    assert [s["id"] for s in client.get("/api/sweeps").json()] == [sweep["id"]]
    again = client.post("/api/sweeps", json=TILT).json()  # same inputs: reused at once
    assert again["status"] == "done" and again["progress"]["done"] == 3


def test_batch_and_response_time_series(client: TestClient, store: Store):
    body = {
        "sweeps": [
            TILT,
            {
                "kind": "response",
                "test": "curb",
                "stiffness_ratios": [1.5],
                "options": {"speed_m_per_s": 0.5},
            },
        ]
    }
    batch = client.post("/api/batches", json=body)
    assert batch.status_code == 201 and len(batch.json()["sweeps"]) == 2
    run_queued_jobs(store)
    response_sweep = batch.json()["sweeps"][1]
    assert response_sweep["kind"] == "response" and response_sweep["scenario"] == "curb"
    (result,) = client.get(f"/api/sweeps/{response_sweep['id']}/results").json()
    assert result["has_timeseries"] and result["metrics"] == {
        "peak_roll_deg": 1.5,
        "pitch_frequency_hz": 2.5,
    }
    series = client.get(f"/api/results/{result['result_id']}/timeseries").json()
    assert series["columns"] == ["time_s", "roll_deg"] and series["data"][1] == [0.1, 1.5]
    assert client.get(f"/api/batches/{batch.json()['id']}").json()["sweeps"][0]["status"] == "done"


def test_cancel_and_delete(client: TestClient):
    sweep_id = client.post("/api/sweeps", json=TILT).json()["id"]
    cancelled = client.post(f"/api/sweeps/{sweep_id}/cancel").json()
    assert cancelled["status"] == "cancelled" and cancelled["progress"]["cancelled"] == 3
    assert client.delete(f"/api/sweeps/{sweep_id}").status_code == 204
    assert client.get(f"/api/sweeps/{sweep_id}").status_code == 404
    assert client.delete(f"/api/sweeps/{sweep_id}").status_code == 404


@pytest.mark.parametrize(
    ("body", "field", "allowed"),
    [
        ({**TILT, "stiffness_ratios": [0.5, 25]}, "stiffness_ratios[1]", "0.05..20"),
        ({**TILT, "stiffness_ratios": ["stiff"]}, "stiffness_ratios[0]", "0.05..20"),
        ({**TILT, "stiffness_ratios": []}, "stiffness_ratios", "1..60"),
        ({**TILT, "stiffness_ratios": [1.0] * 61}, "stiffness_ratios", "1..60"),
        ({**TILT, "options": {"platform_height_m": 9}}, "options.platform_height_m", "0.99..5.8 m"),
        ({**TILT, "options": {"time_step_s": 0.1}}, "options.time_step_s", "0.00025..0.002 s"),
        ({**TILT, "options": {"speed_m_per_s": -1}}, "options.speed_m_per_s", "0..2.5 m/s"),
        (
            {"scenario": "fall-arrest", "stiffness_ratios": [1], "options": {"drop_height_m": 5}},
            "options.drop_height_m",
            "1.83..3.35 m",
        ),
        (
            {
                "scenario": "fall-arrest",
                "stiffness_ratios": [1],
                "options": {"absorber_force_n": 1},
            },
            "options.absorber_force_n",
            "1000..20000 N",
        ),
        ({**TILT, "scenario": "flip"}, "scenario", "'tilt'"),
        ({"sweeps": []}, "sweeps", "1..50"),
    ],
)
def test_bad_input_gets_422_naming_field_and_range(client: TestClient, body, field, allowed):
    path = "/api/batches" if "sweeps" in body else "/api/sweeps"
    response = client.post(path, json=body)
    assert response.status_code == 422
    errors = response.json()["detail"]
    assert any(e["field"] == field and field in e["msg"] and allowed in e["msg"] for e in errors), (
        errors
    )


def test_force_history_and_options_belong_to_their_scenario(client: TestClient):
    fall = {
        "scenario": "fall-arrest",
        "stiffness_ratios": [1],
        "options": {"drop_height_m": 1.83, "force_csv": "time_s,force_N\n0,0\n0.1,5000\n"},
    }
    assert client.post("/api/sweeps", json=fall).status_code == 201
    bad = {**fall, "options": {"force_csv": "time_s,force_N\n0.1,1\n0.0,2\n"}}
    detail = client.post("/api/sweeps", json=bad).json()["detail"]
    assert detail[0]["field"] == "options.force_csv" and "time_s must increase" in detail[0]["msg"]
    wrong = client.post("/api/sweeps", json={**TILT, "options": {"drop_height_m": 2.0}})
    assert wrong.status_code == 422 and "fall-arrest" in wrong.json()["detail"][0]["msg"]
    absorber = {**fall, "options": {"drop_height_m": 3.35, "absorber_force_n": 4000}}
    assert client.post("/api/sweeps", json=absorber).status_code == 201
    both = {**fall, "options": {**fall["options"], "absorber_force_n": 4000}}
    detail = client.post("/api/sweeps", json=both).json()["detail"]
    assert "absorber_force_n" in detail[0]["msg"] and "force_csv" in detail[0]["msg"]
    on_tilt = client.post("/api/sweeps", json={**TILT, "options": {"absorber_force_n": 4000}})
    assert on_tilt.status_code == 422 and "fall-arrest" in on_tilt.json()["detail"][0]["msg"]
    curb = {"scenario": "curb", "stiffness_ratios": [1], "options": {"speed_m_per_s": 1.0}}
    speed = client.post("/api/sweeps", json=curb)
    assert speed.status_code == 422 and "pothole" in speed.json()["detail"][0]["msg"]
    pothole = {**curb, "scenario": "pothole"}
    assert client.post("/api/sweeps", json=pothole).status_code == 201
    unknown = client.post("/api/sweeps", json={**TILT, "options": {"gravity": 1}})
    assert unknown.status_code == 422 and unknown.json()["detail"][0]["field"] == "options.gravity"
    # a key the body may not hold is answered with the keys it may, at each level
    assert (
        "the fields here are platform_height_m, loads, time_step_s, resolution, speed_m_per_s"
        in (unknown.json()["detail"][0]["msg"])
    )
    sweep = client.post("/api/sweeps", json={**TILT, "ratio": 1}).json()["detail"][0]
    assert sweep["field"] == "ratio"
    assert sweep["msg"].endswith(
        "(the fields here are kind, scenario, test, stiffness_ratios, options)"
    )
    batch = client.post("/api/batches", json={"sweeps": [{**TILT, "ratio": 1}], "name": "x"})
    messages = {d["field"]: d["msg"] for d in batch.json()["detail"]}
    assert messages["name"].endswith("(the fields here are sweeps)"), messages
    assert messages["sweeps[0].ratio"].endswith("stiffness_ratios, options)"), messages


def test_body_size_limit(store: Store, tmp_path: Path):
    with make_client(store.url, tmp_path, max_body_bytes=2048) as c:
        big = {**TILT, "options": {"force_csv": "0,0\n" * 1000}}
        assert c.post("/api/sweeps", json=big).status_code == 413
        assert c.post("/api/sweeps", json=TILT).status_code == 201


def test_beyond_loopback_needs_a_token_for_writes(store: Store, tmp_path: Path):
    with pytest.raises(UnsafeBinding, match="SCISSORLIFT_API_TOKEN"):
        create_app(Settings(database_url=store.url, host="0.0.0.0"))
    with make_client(store.url, tmp_path, host="0.0.0.0", api_token="s3cret") as c:
        assert c.post("/api/sweeps", json=TILT).status_code == 401
        wrong = {"Authorization": "Bearer nope"}
        assert c.post("/api/sweeps", json=TILT, headers=wrong).status_code == 401
        ok = c.post("/api/sweeps", json=TILT, headers={"Authorization": "Bearer s3cret"})
        assert ok.status_code == 201
        assert c.get(f"/api/sweeps/{ok.json()['id']}").status_code == 200  # reads stay open
        assert c.delete(f"/api/sweeps/{ok.json()['id']}").status_code == 401


def test_health_docs_and_dashboard(store: Store, tmp_path: Path):
    frontend = tmp_path / "frontend"
    frontend.mkdir()
    (frontend / "index.html").write_text("<h1>scissorlift</h1>")
    with transaction(store.sessions, write=True) as s:
        queue.register_worker(s, "w1", "host", 1)
    with make_client(store.url, tmp_path, frontend_dir=frontend) as c:
        health = c.get("/api/health").json()
        assert (
            health["schema_revision"] == health["schema_expected"] and health["live_workers"] == 1
        )
        assert "scissorlift" in c.get("/").text
        # the docs pages load their scripts from this server, so they work without internet
        for page in ("/docs", "/redoc"):
            html = c.get(page).text
            assert "cdn." not in html and "https://" not in html, page
            assets = re.findall(r'(?:src|href)="(/static-offline-docs/[^"]+)"', html)
            assert assets and all(c.get(a).status_code == 200 for a in assets), (page, assets)
        assert c.get("/api/sweeps/999").status_code == 404


def test_queued_work_survives_an_api_restart(store: Store, tmp_path: Path):
    with make_client(store.url, tmp_path) as first:
        sweep_id = first.post("/api/sweeps", json=TILT).json()["id"]
    with make_client(store.url, tmp_path) as second:
        sweep = second.get(f"/api/sweeps/{sweep_id}").json()
    assert sweep["status"] == "queued" and sweep["progress"]["queued"] == 3
    assert run_queued_jobs(store) == 3


def test_force_history_upload_is_checked_and_size_limited(client: TestClient):
    upload = ("f.csv", b"time_s,force_N\n0,0\n0.2,-6000\n", "text/csv")
    good = client.post("/api/force-histories", files={"file": upload})
    assert good.status_code == 200
    assert good.json()["samples"] == 2 and good.json()["peak_force_n"] == 6000
    bad = client.post("/api/force-histories", files={"file": ("f.csv", b"0,a\n", "text/csv")})
    assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "file"
    big = client.post("/api/force-histories", files={"file": ("f.csv", b"0,0\n" * 70_000)})
    assert big.status_code == 422 and "at most 256000 bytes" in big.json()["detail"][0]["msg"]
    huge = client.post("/api/force-histories", files={"file": ("f.csv", b"0,0\n" * 300_000)})
    assert huge.status_code == 413  # beyond the request body limit: cut off before parsing


def test_the_lateral_push_option_is_taken_for_lateral_only(client: TestClient, store: Store):
    body = {"scenario": "lateral", "stiffness_ratios": [1], "options": {"push": "step"}}
    created = client.post("/api/sweeps", json=body)
    assert created.status_code == 201 and created.json()["options"] == {"push": "step"}
    with transaction(store.sessions, write=True) as s:
        job = queue.claim(s, "test-worker")
    assert job is not None and job.spec["options"] == {"push": "step"}  # reaches the scenario
    on_tilt = client.post("/api/sweeps", json={**body, "scenario": "tilt"})
    assert on_tilt.status_code == 422
    assert "options.push applies only to scenario lateral" in on_tilt.json()["detail"][0]["msg"]
    shove = client.post("/api/sweeps", json={**body, "options": {"push": "shove"}})
    assert shove.status_code == 422
    assert shove.json()["detail"][0]["msg"] == "options.push: Input should be 'ramp' or 'step'"
