"""Measured-data routes: dataset check, diagnosis submit/read, stored with inputs and report."""

from __future__ import annotations

from collections.abc import Iterator
from importlib import resources
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from app.api.main import create_app
from app.settings import Settings
from app.store import queue
from app.store.db import transaction
from app.store.models import Result
from tests.app.conftest import Store

MEASURED = Path(str(resources.files("sim").joinpath("data", "measured")))


def files(stem: str, csv_text: str | None = None) -> dict:
    meta = (MEASURED / f"{stem}.json").read_bytes()
    csv_bytes = (
        csv_text.encode() if csv_text is not None else (MEASURED / f"{stem}.csv").read_bytes()
    )
    return {
        "metadata": (f"{stem}.json", meta, "application/json"),
        "channels": (f"{stem}.csv", csv_bytes, "text/csv"),
    }


@pytest.fixture
def client(store: Store, tmp_path: Path) -> Iterator[TestClient]:
    settings = Settings(database_url=store.url, frontend_dir=tmp_path / "none")
    with TestClient(create_app(settings)) as c:
        yield c


def test_check_accepts_table6_and_names_the_bad_cell(client: TestClient):
    ok = client.post("/api/datasets/check", files=files("table6_cg"))
    assert ok.status_code == 200
    assert ok.json()["kind"] == "cg_table" and ok.json()["rows"] == 4
    text = (MEASURED / "table6_cg.csv").read_text().replace("0.623", "abc")
    bad = client.post("/api/datasets/check", files=files("table6_cg", text))
    assert bad.status_code == 422
    detail = bad.json()["detail"][0]
    assert detail["field"] == "table6_cg.csv:row 3:z_m" and "not a number" in detail["msg"]


def test_a_diagnosis_is_a_stored_job_whose_result_is_the_report(client: TestClient, store: Store):
    created = client.post("/api/diagnoses", files=files("table6_cg"))
    assert created.status_code == 201
    out = created.json()
    assert out["status"] == "queued" and out["dataset"]["kind"] == "cg_table"
    with transaction(store.sessions, write=True) as s:
        job = queue.claim(s, "test-worker")
    assert job is not None and job.kind == "diagnose"
    assert job.spec["dataset"]["metadata"]["kind"] == "cg_table"  # stored with its inputs
    assert "0.468" in job.spec["dataset"]["csv"]
    report = {"verdict": "no_missing_effect", "baseline": {}, "candidates": [], "selected": []}
    with transaction(store.sessions, write=True) as s:
        queue.finish(
            s, job, {"success": True, "message": "ok", "verdict": "no_missing_effect",
                     "report": report, "figures": [{"data": [], "layout": {}}]},
        )  # fmt: skip
    done = client.get(f"/api/diagnoses/{out['id']}").json()
    assert done["status"] == "done" and done["verdict"] == "no_missing_effect"
    assert done["report"]["selected"] == [] and done["figures"] == [{"data": [], "layout": {}}]
    again = client.post("/api/diagnoses", files=files("table6_cg")).json()
    assert again["status"] == "done" and again["reused"] is True  # same data, same code
    listed = client.get("/api/diagnoses").json()
    assert [(d["id"], d["status"], d["verdict"], d["reused"]) for d in listed] == [
        (again["id"], "done", "no_missing_effect", True),
        (out["id"], "done", "no_missing_effect", False),
    ]  # newest first
    assert listed[0]["kind"] == "cg_table" and listed[0]["title"].startswith("Table 6")
    # stored as a sweep of one job, but not a sweep to the API (its page could not draw it)
    assert all(s["kind"] != "diagnose" for s in client.get("/api/sweeps").json())
    assert client.get(f"/api/sweeps/{out['id']}").status_code == 404
    assert client.get("/api/diagnoses", params={"limit": 0}).status_code == 422
    # deleting the first keeps the report the second reuses; deleting the second removes it
    assert client.delete(f"/api/sweeps/{out['id']}").status_code == 404  # not a sweep
    assert client.delete(f"/api/diagnoses/{out['id']}").status_code == 204
    assert client.get(f"/api/diagnoses/{out['id']}").status_code == 404
    kept = client.get(f"/api/diagnoses/{again['id']}").json()
    assert kept["verdict"] == "no_missing_effect" and kept["report"] == report
    assert client.delete(f"/api/diagnoses/{again['id']}").status_code == 204
    assert client.get("/api/diagnoses").json() == []
    with transaction(store.sessions) as s:
        assert s.scalar(select(func.count()).select_from(Result)) == 0
    assert client.delete(f"/api/diagnoses/{again['id']}").status_code == 404


def test_modal_summaries_are_checked_but_not_diagnosed(client: TestClient):
    assert client.post("/api/datasets/check", files=files("thesis_modal")).status_code == 200
    refused = client.post("/api/diagnoses", files=files("thesis_modal"))
    assert refused.status_code == 422 and refused.json()["detail"][0]["field"] == "kind"


def test_unknown_diagnosis_is_404(client: TestClient):
    assert client.get("/api/diagnoses/999").status_code == 404


def test_the_diagnosis_page_is_served_with_the_local_plotly(store: Store, tmp_path: Path):
    frontend = Path(__file__).resolve().parents[2] / "frontend"
    settings = Settings(database_url=store.url, frontend_dir=frontend)
    with TestClient(create_app(settings)) as c:
        page = c.get("/diagnosis.html")
        assert page.status_code == 200
        assert '<script src="/vendor/plotly.min.js"' in page.text and "cdn" not in page.text.lower()
        script = c.get("/diagnosis.js").text
        assert "/api/diagnoses" in script and "Plotly.newPlot" in script


def test_the_shipped_examples_are_listed_served_and_round_trip(client: TestClient):
    """GET /api/datasets/examples and its files: what the Diagnosis page offers, byte for byte
    the package's files, which the dataset check accepts as they come."""
    listed = {e["name"]: e for e in client.get("/api/datasets/examples").json()}
    assert set(listed) == {p.stem for p in MEASURED.glob("*.json")} >= {"table6_cg"}
    assert listed["table6_cg"]["diagnosable"] and not listed["thesis_modal"]["diagnosable"]
    for name, example in listed.items():
        meta = client.get(example["metadata_url"])
        channels = client.get(example["channels_url"])
        assert meta.headers["content-type"].startswith("application/json")
        assert channels.headers["content-type"].startswith("text/csv")
        assert meta.content == (MEASURED / f"{name}.json").read_bytes()
        assert channels.content == (MEASURED / f"{name}.csv").read_bytes()
        upload = {
            "metadata": (f"{name}.json", meta.content, "application/json"),
            "channels": (f"{name}.csv", channels.content, "text/csv"),
        }
        checked = client.post("/api/datasets/check", files=upload)
        assert checked.status_code == 200 and checked.json()["kind"] == example["kind"]
    missing = client.get("/api/datasets/examples/nope/metadata")
    assert missing.status_code == 404 and "nope" in missing.json()["detail"]
    bad_part = client.get("/api/datasets/examples/table6_cg/readme")
    assert bad_part.status_code == 422 and bad_part.json()["detail"][0]["field"] == "part"
