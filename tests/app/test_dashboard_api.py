"""The routes the dashboard uses: limits, figures, the bundled plotly.js, the static pages."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.api import dashboard
from app.api.schemas import SweepOptions
from app.settings import REPO_ROOT
from sim import limits
from tests.app.conftest import Store
from tests.app.test_api import TILT, make_client, run_queued_jobs


@pytest.fixture
def client(store: Store, tmp_path: Path) -> Iterator[TestClient]:
    with make_client(store.url, tmp_path) as c:
        yield c


def test_limits_are_sim_limits_with_the_api_wording(client: TestClient):
    body = client.get("/api/limits").json()
    ratio = body["ranges"]["stiffness_ratios"]
    assert (ratio["low"], ratio["high"]) == (
        limits.STIFFNESS_RATIO.low,
        limits.STIFFNESS_RATIO.high,
    )
    assert ratio["text"] == "0.05..20"
    assert body["ranges"]["platform_height_m"]["text"] == "0.99..5.8 m"
    assert body["ranges"]["drop_height_m"]["text"] == "1.83..3.35 m"
    assert body["counts"]["stiffness_ratios"]["text"] == "1..60"
    assert body["scenarios"] == list(limits.SCENARIOS)
    assert body["response_tests"] == list(limits.RESPONSE_TESTS)
    assert body["options"]["drop_height_m"] == {"threshold": ["fall-arrest"], "response": []}
    speed = body["options"]["speed_m_per_s"]
    assert speed == {"threshold": ["pothole"], "response": ["curb", "pothole"]}
    # the keys each body may hold, which the page's own check names on a key it may not
    assert body["fields"]["options"] == list(SweepOptions.model_fields)
    assert body["fields"]["batch"] == ["sweeps"]
    assert body["resolution_help"] == limits.RESOLUTION_HELP


def test_every_sweep_option_has_a_scope_and_the_resolutions_match_the_schema():
    assert set(dashboard.OPTION_SCOPES) == set(SweepOptions.model_fields)
    for scope in dashboard.OPTION_SCOPES.values():
        assert set(scope["threshold"]) <= set(limits.SCENARIOS)
        assert set(scope["response"]) <= set(limits.RESPONSE_TESTS)
    annotation = str(SweepOptions.model_fields["resolution"].annotation)
    assert all(f"'{r}'" in annotation for r in dashboard.RESOLUTIONS)


def test_sweep_list_carries_the_ratios(client: TestClient):
    created = client.post("/api/sweeps", json={**TILT, "stiffness_ratios": [2, 0.5, 1]}).json()
    assert created["stiffness_ratios"] == [0.5, 1.0, 2.0]
    assert client.get("/api/sweeps").json()[0]["stiffness_ratios"] == [0.5, 1.0, 2.0]


def test_sweep_figure_holds_the_stored_points(client: TestClient, store: Store):
    sweep_id = client.post("/api/sweeps", json=TILT).json()["id"]
    run_queued_jobs(store)
    results = client.get(f"/api/sweeps/{sweep_id}/results").json()
    figure = client.get(f"/api/sweeps/{sweep_id}/figure").json()
    (points,) = [t for t in figure["data"] if t["meta"]["role"] == "sweep"]
    assert points["x"] == [r["stiffness_ratio"] for r in results]
    assert points["y"] == [r["threshold"] for r in results]  # fake runner: 10 + ratio
    assert figure["layout"]["xaxis"]["type"] == "log"
    assert figure["layout"]["yaxis"]["title"]["text"].endswith("(deg)")


def test_overlay_figure_and_its_errors(client: TestClient, store: Store):
    a = client.post("/api/sweeps", json=TILT).json()["id"]
    b = client.post("/api/sweeps", json={**TILT, "stiffness_ratios": [3, 4]}).json()["id"]
    c = client.post("/api/sweeps", json={**TILT, "scenario": "lateral"}).json()["id"]
    run_queued_jobs(store)
    both = client.get("/api/figures/sweeps", params={"ids": [a, b]}).json()
    drawn = [t["meta"]["sweep_id"] for t in both["data"] if t["meta"]["role"] == "sweep"]
    assert drawn == [a, b]
    mixed = client.get("/api/figures/sweeps", params={"ids": [a, c]})
    assert mixed.status_code == 422 and mixed.json()["detail"][0]["field"] == "ids"
    assert "one scenario" in mixed.json()["detail"][0]["msg"]
    assert client.get("/api/figures/sweeps", params={"ids": [a, 999]}).status_code == 404
    too_many = client.get("/api/figures/sweeps", params={"ids": list(range(1, 10))})
    assert too_many.status_code == 422
    assert client.get("/api/sweeps/999/figure").status_code == 404


def test_result_figure_draws_the_time_series(client: TestClient, store: Store):
    body = {"kind": "response", "test": "curb", "stiffness_ratios": [1.5], "options": {}}
    sweep_id = client.post("/api/sweeps", json=body).json()["id"]
    threshold_id = client.post("/api/sweeps", json={**TILT, "stiffness_ratios": [7]}).json()["id"]
    run_queued_jobs(store)
    (result,) = client.get(f"/api/sweeps/{sweep_id}/results").json()
    figure = client.get(f"/api/results/{result['result_id']}/figure").json()
    (signal,) = [t for t in figure["data"] if t["meta"]["role"] == "signal"]
    assert signal["meta"]["column"] == "roll_deg" and signal["y"] == [0.0, 1.5]
    (no_series,) = client.get(f"/api/sweeps/{threshold_id}/results").json()
    missing = client.get(f"/api/results/{no_series['result_id']}/figure")
    assert missing.status_code == 404 and "time series" in missing.json()["detail"]
    assert client.get("/api/results/999/figure").status_code == 404


def test_a_stored_result_is_read_with_the_thesis_beside_it(client: TestClient, store: Store):
    """GET /api/results/{id}: one stored result, the sweeps that share it, and the thesis's
    value at its ratio (a threshold) or section 4.1's values per metric (a response run)."""
    first = client.post("/api/sweeps", json=TILT).json()["id"]  # SR 0.5, 1, 2
    run_queued_jobs(store)
    again = client.post("/api/sweeps", json={**TILT, "stiffness_ratios": [1]}).json()["id"]
    rows = {r["stiffness_ratio"]: r for r in client.get(f"/api/sweeps/{first}/results").json()}
    at_one = client.get(f"/api/results/{rows[1.0]['result_id']}").json()
    assert at_one["sweep_ids"] == [first, again]  # the second sweep reused the point
    assert at_one["scenario"] == "tilt" and at_one["kind"] == "threshold"
    assert at_one["threshold"] == rows[1.0]["threshold"] and at_one["unit"] == "deg"
    assert at_one["thesis_threshold"] == 7.21  # thesis section 4.2, SR 1
    assert at_one["provenance"] == rows[1.0]["provenance"] and at_one["has_timeseries"] is False
    assert client.get(f"/api/results/{rows[0.5]['result_id']}").json()["thesis_threshold"] is None
    body = {"kind": "response", "test": "pothole", "stiffness_ratios": [1], "options": {}}
    response_sweep = client.post("/api/sweeps", json=body).json()["id"]
    run_queued_jobs(store)
    (run,) = client.get(f"/api/sweeps/{response_sweep}/results").json()
    stored = client.get(f"/api/results/{run['result_id']}").json()
    assert stored["scenario"] == "pothole" and stored["has_timeseries"] is True
    assert stored["thesis_validation"]["lateral_frequency_hz"] == {
        "thesis_model": 0.58, "measured_low": 0.56, "measured_high": 0.56,
    }  # fmt: skip
    assert stored["thesis_validation"]["log_decrement"]["thesis_model"] == 0.26
    missing = client.get("/api/results/999")
    assert missing.status_code == 404 and "result 999" in missing.json()["detail"]


def test_the_curb_validation_targets_are_section_4_1s():
    from app.api.figures import validation_targets

    curb = validation_targets("curb")
    assert curb["pitch_frequency_hz"] == {
        "thesis_model": 1.1, "measured_low": 1.08, "measured_high": 1.25,
    }  # fmt: skip
    assert curb["log_decrement"] == {
        "thesis_model": 0.36, "measured_low": 0.24, "measured_high": 0.24,
    }  # fmt: skip
    assert curb["vertical_frequency_hz"] == {
        "thesis_model": None, "measured_low": 4.08, "measured_high": 6.75,
    }  # fmt: skip
    assert "lateral_frequency_hz" not in curb  # the thesis reports no lateral response there


def test_plotly_js_is_served_from_the_installed_package(client: TestClient):
    served = client.get("/vendor/plotly.min.js")
    assert served.status_code == 200
    assert served.headers["content-type"].startswith("text/javascript")
    assert served.content == dashboard.PLOTLY_JS.read_bytes()
    assert b"plotly.js v" in served.content[:200]


def test_the_dashboard_pages_are_served_at_the_root(store: Store, tmp_path: Path):
    with make_client(store.url, tmp_path, frontend_dir=REPO_ROOT / "frontend") as c:
        index = c.get("/")
        assert index.status_code == 200 and "New sweep" in index.text
        for page in ("sweep.html", "run.html"):
            html = c.get(f"/{page}").text
            assert '<script src="/vendor/plotly.min.js"' in html
            assert "cdn" not in html.lower()
        common = c.get("/common.js").text
        assert '"/diagnosis.html"' in common and '"Diagnosis"' in common  # the shared nav bar
        assert c.get("/api/health").status_code == 200  # the mount does not shadow /api


def test_the_form_offers_a_threshold_option_exactly_where_its_scenario_reads_it():
    from sim.scenarios.common import SCENARIO_OPTIONS

    common = {"time_step_s", "resolution", "platform_height_m", "loads"}  # Options.from_spec
    for scenario in limits.SCENARIOS:
        offered = {n for n, s in dashboard.OPTION_SCOPES.items() if scenario in s["threshold"]}
        read = common | (set(SCENARIO_OPTIONS[scenario]) & set(SweepOptions.model_fields))
        assert offered == read, scenario
