"""GET /api/chapter4 and /api/figures/chapter4: the five scenarios from stored sweeps, each
reading's sweep chosen by its options, beside the thesis's values (fake jobs: threshold 10 + SR)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.api import chapter4
from tests.app.conftest import Store
from tests.app.test_api import make_client, run_queued_jobs


@pytest.fixture
def client(store: Store, tmp_path: Path) -> Iterator[TestClient]:
    with make_client(store.url, tmp_path) as c:
        yield c


def _readings(client: TestClient) -> dict[str, dict]:
    return {r["key"]: r for r in client.get("/api/chapter4").json()["readings"]}


def _sweep(client: TestClient, scenario: str, ratios: list[float], **options) -> int:
    body = {"scenario": scenario, "stiffness_ratios": ratios, "options": options}
    response = client.post("/api/sweeps", json=body)
    assert response.status_code == 201, response.text
    return int(response.json()["id"])


def test_the_preset_queues_the_seven_readings_and_each_finds_its_own_sweep(
    client: TestClient, store: Store
):
    empty = client.get("/api/chapter4").json()
    assert [r["sweep_id"] for r in empty["readings"]] == [None] * 7
    assert empty["stiffness_ratios"] == [0.2, 0.5, 1.0, 2.0, 5.0, 10.0]
    preset = client.get("/api/chapter4", params={"resolution": "coarse"}).json()["batch"]
    assert all(s["options"]["resolution"] == "coarse" for s in preset["sweeps"])
    batch = client.post("/api/batches", json=preset)
    assert batch.status_code == 201, batch.text
    ids = [s["id"] for s in batch.json()["sweeps"]]
    assert run_queued_jobs(store) == 42
    readings = _readings(client)
    # the batch's order is READINGS' order, and each reading picked the sweep made for it
    assert [readings[r.key]["sweep_id"] for r in chapter4.READINGS] == ids
    assert readings["lateral-step"]["options"] == {"push": "step"}
    assert readings["fall-arrest-3.35"]["options"] == {"drop_height_m": 3.35}
    assert all(r["status"] == "done" and r["resolution"] == "coarse" for r in readings.values())
    tilt = {p["stiffness_ratio"]: p for p in readings["tilt"]["points"]}
    assert tilt[1.0]["threshold"] == 11.0 and tilt[1.0]["thesis"] == 7.21
    assert tilt[1.0]["vs_thesis_pct"] == pytest.approx(100 * (11.0 - 7.21) / 7.21)
    assert tilt[0.5]["thesis"] is None and tilt[0.5]["vs_thesis_pct"] is None
    # what wear (SR 0.2) and stiffening (SR 10) do, against SR 1, ours and the thesis's
    assert readings["tilt"]["sr_0_2_vs_sr_1_pct"] == pytest.approx(100 * (10.2 - 11) / 11)
    assert readings["tilt"]["thesis_sr_0_2_vs_sr_1_pct"] == pytest.approx(100 * (6.55 / 7.21 - 1))
    assert readings["tilt"]["sr_10_vs_sr_1_pct"] == pytest.approx(100 * (20 - 11) / 11)
    assert readings["tilt"]["thesis_sr_10_vs_sr_1_pct"] == pytest.approx(100 * (7.39 / 7.21 - 1))
    assert readings["fall-arrest-1.83"]["thesis_sr_0_2_vs_sr_1_pct"] is None  # a trend only
    assert all(p["thesis"] is None for p in readings["fall-arrest-1.83"]["points"])
    assert client.get("/api/chapter4", params={"resolution": "rough"}).status_code == 422
    # the same points as a spreadsheet, each with the result id that holds its provenance
    table = client.get("/api/chapter4", params={"format": "csv"})
    assert table.headers["content-type"].startswith("text/csv")
    lines = [line.split(",") for line in table.text.splitlines()]
    assert lines[0] == chapter4.CSV_COLUMNS and len(lines) == 1 + 42
    tilt_one = next(r for r in lines[1:] if r[0] == "tilt" and r[4] == "1.0")
    assert tilt_one[5:8] == ["11.0", "deg", "7.21"] and tilt_one[3] == "coarse"
    assert client.get(f"/api/results/{tilt_one[10]}").json()["stiffness_ratio"] == 1.0


def test_a_reading_takes_the_newest_sweep_at_the_thesiss_conditions_only(
    client: TestClient, store: Store
):
    ramp = _sweep(client, "lateral", [1.0])  # no push: the slow ramp
    _sweep(client, "lateral", [1.0], platform_height_m=3.0)  # not the thesis's condition
    _sweep(client, "fall-arrest", [1.0], absorber_force_n=6000.0)  # not the shipped history
    _sweep(client, "fall-arrest", [1.0], drop_height_m=1.83)
    _sweep(client, "tilt", [1.0], loads=False)  # unloaded: not the thesis's tilt
    stated = _sweep(client, "tilt", [1.0], platform_height_m=5.8, time_step_s=0.001, loads=True)
    _sweep(client, "tilt", [1.0], time_step_s=0.0005)  # a finer step: not the chapter's run
    run_queued_jobs(store)
    readings = _readings(client)
    assert readings["lateral-ramp"]["sweep_id"] == ramp
    assert readings["lateral-ramp"]["sr_0_2_vs_sr_1_pct"] is None  # SR 1 only
    assert readings["lateral-step"]["sweep_id"] is None
    assert readings["fall-arrest-1.83"]["sweep_id"] == 4  # drop given, as the default
    assert readings["fall-arrest-3.35"]["sweep_id"] is None
    assert readings["tilt"]["sweep_id"] == stated  # the thesis's conditions, stated explicitly
    # a newer matching sweep still queued does not hide the one with results: it is pending
    explicit = _sweep(client, "lateral", [0.5, 2.0], push="ramp", resolution="fine")
    readings = _readings(client)
    assert readings["lateral-ramp"]["sweep_id"] == ramp
    assert readings["lateral-ramp"]["pending_sweep_id"] == explicit
    run_queued_jobs(store)
    readings = _readings(client)
    assert readings["lateral-ramp"]["sweep_id"] == explicit
    assert readings["lateral-ramp"]["pending_sweep_id"] is None
    assert readings["lateral-ramp"]["resolution"] == "fine"


def test_the_figure_has_a_panel_a_scenario_with_the_thesis_and_the_rigid_value(
    client: TestClient, store: Store
):
    empty = client.get("/api/figures/chapter4").json()
    notes = [a["text"] for a in empty["layout"]["annotations"]]
    assert notes.count("no result stored yet") == 5
    assert not [t for t in empty["data"] if t["meta"]["role"] == "sweep"]
    _sweep(client, "lateral", [0.2, 1.0, 10.0])
    _sweep(client, "lateral", [0.2, 1.0, 10.0], push="step")
    _sweep(client, "tilt", [1.0])
    run_queued_jobs(store)
    figure = client.get("/api/figures/chapter4").json()
    titles = [a["text"] for a in figure["layout"]["annotations"] if "(Fig." in a["text"]]
    specs = [chapter4.figures.SCENARIOS[s] for s in chapter4.PANELS]
    assert titles == [f"{spec.label} (Fig. {spec.thesis_figure})" for spec in specs]
    assert [a["text"] for a in figure["layout"]["annotations"]].count("no result stored yet") == 3
    lines = {t["meta"]["reading"]: t for t in figure["data"] if t["meta"]["role"] == "sweep"}
    assert set(lines) == {"lateral-ramp", "lateral-step", "tilt"}
    assert lines["lateral-step"]["y"] == [10.2, 11.0, 20.0]
    assert lines["lateral-ramp"]["xaxis"] == lines["lateral-step"]["xaxis"] == "x2"
    assert lines["lateral-ramp"]["line"]["color"] != lines["lateral-step"]["line"]["color"]
    thesis = {t["meta"]["scenario"]: t for t in figure["data"] if t["meta"]["role"] == "thesis"}
    # the fall arrest's are a trend; the fake lateral results are in deg, which no thesis value
    # in N converts into, so that panel draws none rather than wrong ones
    assert set(thesis) == {"tilt", "curb", "pothole"}
    assert thesis["tilt"]["y"] == [6.55, 7.21, 7.39]
    assert thesis["curb"]["y"] == [1.6, 1.72]
    rigid = [t for t in figure["data"] if t["meta"]["role"] == "iso16368"]
    assert {t["meta"]["reading"] for t in rigid} == set(lines)
    assert all(t["y"] == [12.5, 12.5] for t in rigid)
    assert sum(bool(t.get("showlegend", True)) for t in rigid) == 1


def test_the_figure_stacks_its_panels_on_a_narrow_screen(client: TestClient):
    """columns=1 (the page asks for it below 640 px): five panels one under the other, the
    legend below them; 2: three rows with the legend in the sixth cell; 4: refused."""
    one = client.get("/api/figures/chapter4", params={"columns": 1}).json()["layout"]
    tops = [one[f"yaxis{i or ''}"]["domain"][1] for i in (0, 2, 3, 4, 5)]
    assert tops == sorted(tops, reverse=True) and len(set(tops)) == 5
    assert all(one[f"xaxis{i or ''}"]["domain"] == one["xaxis"]["domain"] for i in (2, 3, 4, 5))
    assert one["legend"]["orientation"] == "h"
    two = client.get("/api/figures/chapter4", params={"columns": 2}).json()["layout"]
    assert two["xaxis"]["domain"] == two["xaxis3"]["domain"] == two["xaxis5"]["domain"]
    assert two["legend"]["x"] > two["xaxis5"]["domain"][1]  # beside the fifth panel
    assert two["height"] < one["height"]
    refused = client.get("/api/figures/chapter4", params={"columns": 4})
    assert refused.status_code == 422 and "columns" in refused.text
