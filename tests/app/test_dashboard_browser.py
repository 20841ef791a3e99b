"""The dashboard in headless Chromium against `serve` on a temporary SQLite file with 2 workers.

Submits a real threshold sweep through the form, watches it finish, checks the plotted points
against the API, uploads a batch, overlays two sweeps, opens run pages, and saves a screenshot of
each page under the test's tmp dir and test-artifacts/ (git-ignored).
"""

from __future__ import annotations

import json
import math
import re
import shutil
import statistics
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx2
import pytest

from sim import limits
from tests.app.serving import serving, workers_held

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = ROOT / "test-artifacts"

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason=f"no Chromium at {CHROMIUM} (./run setup)"),
]


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """`scissorlift serve` with its 2 local workers on a fresh SQLite file; yields the base URL."""
    with serving(tmp_path_factory.mktemp("dashboard")) as base:
        yield base


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        launched = p.chromium.launch(executable_path=str(CHROMIUM), headless=True)
        yield p, launched
        launched.close()


class Console:
    """Every console error and uncaught exception of the pages it watches."""

    def __init__(self) -> None:
        self.errors: list[str] = []

    def watch(self, page: Any) -> Any:
        page.on(
            "console", lambda m: m.type == "error" and self.errors.append(f"{page.url}: {m.text}")
        )
        page.on("pageerror", lambda e: self.errors.append(f"{page.url}: {e}"))
        return page


def screenshot(page: Any, tmp_path: Path, name: str) -> Path:
    """Full-page PNG in the test's tmp dir, copied to test-artifacts/ (git-ignored)."""
    path = tmp_path / name
    page.screenshot(path=str(path), full_page=True)
    ARTIFACTS.mkdir(exist_ok=True)
    shutil.copy(path, ARTIFACTS / name)
    return path


def plotted(page: Any, role: str = "sweep") -> list[dict[str, Any]]:
    """The traces plotly.js holds in the page's #plot, with their meta."""
    return page.evaluate(
        """role => document.getElementById('plot').data
             .filter(t => t.meta && t.meta.role === role)
             .map(t => ({x: Array.from(t.x), y: Array.from(t.y), meta: t.meta, name: t.name}))""",
        role,
    )


def table_columns(page: Any, sweep_id: int) -> dict[str, list[str]]:
    """The points table of a sweep page, column header -> the cells' texts."""
    table = page.locator(f'table[data-sweep-id="{sweep_id}"]')
    heads = table.locator("thead th").all_inner_texts()
    rows = [r.locator("td").all_inner_texts() for r in table.locator("tbody tr").all()]
    return {h: [row[i] for row in rows] for i, h in enumerate(heads)}


def percent_cell(text: str) -> float | None:
    """'+4.2' / '−4.2' / '±0.0' (per cent) -> a number; '–' (nothing to compare) -> None."""
    return None if text == "–" else float(text.replace("−", "-").replace("±", ""))


def submit_through_the_form(page: Any, fill: dict[str, str]) -> int:
    """Fill the new-sweep form (by element id), submit it, return the new sweep's id."""
    page.select_option("#kind", fill.pop("kind"))
    if "scenario" in fill:
        page.select_option("#scenario", fill.pop("scenario"))
    if "test" in fill:
        page.select_option("#test", fill.pop("test"))
    if fill.pop("mode", "list") == "range":
        page.check('input[name="ratio-mode"][value="range"]')
    for element, value in fill.items():
        if element.startswith("#opt-resolution"):
            page.select_option(element, value)
        else:
            page.fill(element, value)
    page.click("button[type=submit].primary")
    status = page.locator("#form-status")
    status.filter(has_text="Sweep").wait_for(timeout=10_000)
    return int(status.inner_text().split()[1])


def watch_until_done(page: Any, sweep_id: int, timeout_s: float) -> list[str]:
    """Progress texts seen in the list (no reload) until the sweep is done."""
    # Text and status are read in one evaluation: read one after the other, a redraw between the
    # two reads pairs the new status with the old text (seen in CI: "done" beside "5/6 done").
    read = f"""() => {{
        const row = document.querySelector('tr[data-sweep-id="{sweep_id}"]');
        return row && [row.querySelector('.progress-text').innerText, row.dataset.status];
    }}"""
    seen: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        pair = page.evaluate(read)
        if pair is None:  # the list has not drawn the row yet
            time.sleep(0.2)
            continue
        text, status = pair
        if not seen or seen[-1] != text:
            seen.append(text)
        if status in ("done", "failed", "cancelled"):
            assert status == "done", seen
            return seen
        time.sleep(0.2)
    raise AssertionError(f"sweep {sweep_id} not done in {timeout_s} s: {seen}")


BAD_SWEEPS = [
    {"scenario": "tilt", "stiffness_ratios": [0.5, 25], "options": {}},
    {"scenario": "tilt", "stiffness_ratios": ["stiff"], "options": {}},
    {"scenario": "tilt", "stiffness_ratios": [], "options": {}},
    {"scenario": "tilt", "stiffness_ratios": [1.0] * 61, "options": {}},
    {"scenario": "tilt", "stiffness_ratios": [1e-5, 0.0001, 1e30, 0.03], "options": {}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"platform_height_m": 9}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"time_step_s": 0.1}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"speed_m_per_s": -1.5}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"resolution": "ultra", "loads": 3}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"gravity": 1}},
    {"scenario": "tilt", "stiffness_ratios": [1], "ratio": 1},
    {"scenario": "fall-arrest", "stiffness_ratios": [1], "options": {"drop_height_m": 5}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"drop_height_m": 2.0}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"duration_s": 2.0}},
    {"scenario": "curb", "stiffness_ratios": [1], "options": {"speed_m_per_s": 1.0}},
    {"scenario": "flip", "stiffness_ratios": [1], "options": {}},
    {"kind": "response", "stiffness_ratios": [1], "options": {}},
    {"kind": "response", "test": "curb", "scenario": "tilt", "stiffness_ratios": [1]},
    {"kind": "response", "test": "kerb", "stiffness_ratios": [1], "options": {"duration_s": 99}},
    {"scenario": "fall-arrest", "stiffness_ratios": [1], "options": {"absorber_force_n": 50000}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"absorber_force_n": 4000}},
    {"scenario": "tilt", "stiffness_ratios": [1], "options": {"push": "step"}},
    {"scenario": "lateral", "stiffness_ratios": [1], "options": {"push": "shove"}},
    {
        "scenario": "fall-arrest",
        "stiffness_ratios": [1],
        "options": {"absorber_force_n": 4000, "force_csv": "time_s,force_N\n0,0\n0.1,5000\n"},
    },
]
BAD_BATCHES = [
    {"sweeps": []},
    {"sweeps": [{"scenario": "tilt", "stiffness_ratios": [1]}], "priority": 1},
    {"sweeps": [{"scenario": "tilt", "stiffness_ratios": [1], "ratio": 2, "options": {"dt": 1}}]},
    {"sweeps": [BAD_SWEEPS[0], {"scenario": "tilt", "stiffness_ratios": [1]}, BAD_SWEEPS[5]]},
]


@pytest.mark.timeout(120)
def test_the_form_checks_inputs_as_the_api_does_and_works_from_the_keyboard(
    served: str, browser: Any, tmp_path: Path
):
    _p, chromium = browser
    console = Console()
    page = console.watch(chromium.new_page(viewport={"width": 1280, "height": 800}))
    page.goto(f"{served}/")
    page.wait_for_selector("body[data-ready]")
    assert page.inner_text("#resolution-help") == limits.RESOLUTION_HELP
    assert page.inner_text("#push-help") == limits.PUSH_HELP
    with httpx2.Client(base_url=served, timeout=30) as api:
        before = len(api.get("/api/sweeps").json())
        for path, bodies, check in [
            ("/api/sweeps", BAD_SWEEPS, "validateSweep"),
            ("/api/batches", BAD_BATCHES, "validateBatch"),
        ]:
            for body in bodies:
                answer = api.post(path, json=body)
                assert answer.status_code == 422, body
                expected = sorted(e["msg"] for e in answer.json()["detail"])
                shown = page.evaluate(f"b => window.scissorlift.{check}(b).map(e => e.msg)", body)
                assert sorted(shown) == expected, body
        good = {"kind": "response", "test": "curb", "stiffness_ratios": [0.5, 2],
                "options": {"duration_s": 2, "speed_m_per_s": 0.29}}  # fmt: skip
        assert page.evaluate("b => window.scissorlift.validateSweep(b)", good) == []

        # The form offers an option only where a simulation reads it.
        common = ["time_step_s", "resolution", "platform_height_m", "loads"]
        shown = [
            ("threshold", "#scenario", "tilt", common),
            ("threshold", "#scenario", "pothole", [*common, "speed_m_per_s"]),
            ("threshold", "#scenario", "lateral", [*common, "push"]),
            (
                "threshold",
                "#scenario",
                "fall-arrest",
                [*common, "drop_height_m", "force_csv", "absorber_force_n"],
            ),
            ("response", "#test", "curb", ["time_step_s", "speed_m_per_s", "duration_s"]),
        ]
        for kind, select, target, names in shown:
            page.select_option("#kind", kind)
            page.select_option(select, target)
            visible = page.eval_on_selector_all(
                "[data-option]", "nodes => nodes.filter(n => !n.hidden).map(n => n.dataset.option)"
            )
            assert sorted(visible) == sorted(names), target
        page.select_option("#kind", "threshold")
        page.select_option("#scenario", "fall-arrest")
        force = tmp_path / "lanyard.csv"
        force.write_text("time_s,force_N\n0,0\n0.1,6000\n0.3,0\n")
        page.set_input_files("#opt-force_csv", str(force))  # checked by POST /api/force-histories
        page.locator("#force-help", has_text="samples").wait_for()
        assert page.inner_text("#force-help") == "3 samples over 0.300 s, peak 6000 N"
        page.select_option("#scenario", "tilt")

        # Keyboard only: Tab from the top reaches the skip link first, then the form's fields.
        page.keyboard.press("Tab")
        assert page.evaluate("document.activeElement.textContent") == "Skip to content"
        for _ in range(40):
            page.keyboard.press("Tab")
            if page.evaluate("document.activeElement.id") == "ratios":
                break
        else:
            raise AssertionError("the stiffness-ratio field is not reachable with Tab")
        page.keyboard.press("Control+A")
        page.keyboard.type("0.5, 25")
        page.keyboard.press("Enter")  # submits the form
        errors = page.locator("#form-errors li")
        errors.first.wait_for()
        assert errors.all_inner_texts() == [
            "stiffness_ratios[1]=25 is outside the allowed range 0.05..20"
        ]
        assert page.evaluate("document.activeElement.id") == "ratios"  # focus goes to the field
        assert page.get_attribute("#ratios", "aria-invalid") == "true"
        assert len(api.get("/api/sweeps").json()) == before  # nothing was sent
    screenshot(page, tmp_path, "dashboard-form-error.png")

    # The nav's "API docs" draws its operations from scripts this server holds (no CDN: the
    # machine the tests run on has no internet, as many a plant network has none).
    page.click("nav >> text=API docs")
    page.locator(".opblock-summary-path", has_text="/api/sweeps").first.wait_for(timeout=20_000)
    assert console.errors == []


@pytest.mark.timeout(300)
def test_a_sweep_submitted_in_the_page_is_followed_plotted_and_its_runs_opened(
    served: str, browser: Any, tmp_path: Path
):
    p, chromium = browser
    console = Console()
    page = console.watch(chromium.new_page(viewport={"width": 1280, "height": 800}))
    page.goto(f"{served}/")
    page.wait_for_selector("body[data-ready]")
    # A real tilt-table threshold sweep (thesis Fig. 14): six log-spaced ratios 0.2..10, coarse
    # search (~0.5-1 s of CPU a point: the whole sweep can finish before a page has loaded, as it
    # did in CI). The workers are held until both pages show it queued, so the redraws checked
    # below are of progress made after the pages loaded.
    with workers_held(served):
        sweep_id = submit_through_the_form(
            page,
            {"kind": "threshold", "scenario": "tilt", "mode": "range", "#ratio-from": "0.2",
             "#ratio-to": "10", "#ratio-count": "6", "#opt-resolution": "coarse"},
        )  # fmt: skip
        live = console.watch(chromium.new_page(viewport={"width": 1280, "height": 800}))
        live.goto(f"{served}/sweep.html?ids={sweep_id}")
        live.locator("#summary", has_text=f"Sweep {sweep_id} queued: 0/6 done").wait_for()
        page.locator(f'tr[data-sweep-id="{sweep_id}"][data-status="queued"]').wait_for()
    seen = watch_until_done(page, sweep_id, timeout_s=240)
    assert seen[0] == "0/6 done" and seen[-1] == "6/6 done", seen  # progress moved live
    live.locator("#summary", has_text="6/6 done").wait_for(timeout=10_000)  # redrawn, no reload
    live.wait_for_function(
        "document.getElementById('plot').data"
        ".filter(t => t.meta.role === 'sweep')[0].x.length === 6"
    )
    live.close()
    screenshot(page, tmp_path, "dashboard-list.png")

    with httpx2.Client(base_url=served, timeout=30) as api:
        results = api.get(f"/api/sweeps/{sweep_id}/results").json()
    assert [r["stiffness_ratio"] for r in results] == [0.2, 0.437, 0.956, 2.09, 4.57, 10]
    assert all(r["success"] and r["unit"] == "deg" for r in results), results

    page.click(f'a[href="/sweep.html?ids={sweep_id}"]')
    page.wait_for_selector("#plot[data-state=drawn]")
    (points,) = plotted(page)
    assert points["x"] == [r["stiffness_ratio"] for r in results]
    assert points["y"] == [r["threshold"] for r in results]  # one point per ratio, as stored
    (thesis,) = plotted(page, "thesis")
    assert dict(zip(thesis["x"], thesis["y"], strict=True)) == {0.2: 6.55, 1: 7.21, 10: 7.39}
    (iso,) = plotted(page, "iso16368")
    assert iso["y"] == [results[0]["iso16368_rigid"]] * 2
    layout = page.evaluate("document.getElementById('plot').layout")
    assert layout["xaxis"]["type"] == "log"
    assert "stiffness ratio" in layout["xaxis"]["title"]["text"].lower()
    assert layout["yaxis"]["title"]["text"] == "Tilt-table rollover angle (deg)"
    assert page.locator(f'table[data-sweep-id="{sweep_id}"] tbody tr').count() == 6
    # Beside each point: the change from SR 1 (the sweep has 0.956 and 2.09, so SR 1 is read
    # between them on the log axis), the thesis's value where it has one, the rigid value.
    columns = table_columns(page, sweep_id)
    ys = [r["threshold"] for r in results]
    t = math.log(1 / 0.956) / math.log(2.09 / 0.956)
    at_one = ys[2] + t * (ys[3] - ys[2])
    thesis_at = {0.2: 6.55, 10: 7.39}
    for i, r in enumerate(results):
        y, rigid, theirs = r["threshold"], r["iso16368_rigid"], thesis_at.get(r["stiffness_ratio"])
        shown = {c: percent_cell(columns[c][i]) for c in ("vs SR 1 (%)", "vs rigid (%)")}
        assert shown["vs SR 1 (%)"] == pytest.approx(100 * (y / at_one - 1), abs=0.051)
        assert shown["vs rigid (%)"] == pytest.approx(100 * (y / rigid - 1), abs=0.051)
        assert columns["Thesis model (deg)"][i] == (str(theirs) if theirs else "–")
        vs_thesis = percent_cell(columns["vs thesis (%)"][i])
        assert vs_thesis == (pytest.approx(100 * (y / theirs - 1), abs=0.051) if theirs else None)
    assert (percent_cell(columns["vs SR 1 (%)"][0]) or 0) < -5  # softer base, earlier tip (4.2)
    # Hovering a point shows what produced it.
    point = page.locator("#plot .scatterlayer .trace").first.locator(".point").nth(2)
    box = point.bounding_box()
    assert box is not None
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.wait_for_selector(".hoverlayer .hovertext")
    hover = page.evaluate("document.querySelector('.hoverlayer').textContent")
    produced = results[2]
    assert f"result {produced['result_id']}" in hover and "SR 0.956" in hover
    assert produced["provenance"]["code_version"] in hover and "deg" in hover
    screenshot(page, tmp_path, "dashboard-sweep-hover.png")
    page.mouse.move(5, 5)
    screenshot(page, tmp_path, "dashboard-sweep.png")
    with page.expect_download() as download:
        page.click(f'#downloads a[download="sweep-{sweep_id}.csv"]')
    csv_rows = Path(download.value.path()).read_text().splitlines()
    assert csv_rows[0].startswith("stiffness_ratio,") and len(csv_rows) == 7

    timings = load_times(p, f"{served}/sweep.html?ids={sweep_id}", tmp_path)
    (ARTIFACTS / "dashboard-load.json").write_text(json.dumps(timings, indent=2))
    print(f"six-ratio sweep page, navigation to drawn: {timings}")
    # The 1 s goal is benchmarks/dashboard_load.py's to measure, on a quiet machine: asserted
    # here beside the suite's diagnoses it failed at 1017 ms on a slow VM (session 17). What the
    # test holds is the behaviour behind the goal: plotly.js is served cacheably, so a returning
    # visit skips most of the first visit's 1-1.7 s of script evaluation.
    assert timings["returning_visit_ms"] < 0.6 * timings["first_visit_ms"], timings

    page.set_viewport_size({"width": 390, "height": 844})  # a phone
    page.reload()
    page.wait_for_selector("#plot[data-state=drawn]")
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    screenshot(page, tmp_path, "dashboard-sweep-narrow.png")
    page.set_viewport_size({"width": 1280, "height": 800})

    # A batch file: a bad one is refused in the page; a good one queues a tilt sweep whose points
    # are reused at once, short curb response runs and a fall arrest (both keep time series).
    page.goto(f"{served}/")
    page.wait_for_selector("body[data-ready]")
    bad, good = tmp_path / "bad-batch.json", tmp_path / "batch.json"
    bad.write_text(json.dumps({"sweeps": [{"kind": "response", "test": "curb",
                                           "stiffness_ratios": [0.01]}]}))  # fmt: skip
    page.set_input_files("#batch-file", str(bad))
    page.click("#batch-form button[type=submit]")
    page.locator("#batch-errors li").first.wait_for()
    assert page.locator("#batch-errors li").all_inner_texts() == [
        "sweeps[0].stiffness_ratios[0]=0.01 is outside the allowed range 0.05..20"
    ]
    batch = [
        {"scenario": "tilt", "stiffness_ratios": [0.2, 10], "options": {"resolution": "coarse"}},
        {"kind": "response", "test": "curb", "stiffness_ratios": [1, 4],
         "options": {"duration_s": 3}},
        {"scenario": "fall-arrest", "stiffness_ratios": [1], "options": {"resolution": "coarse"}},
    ]  # fmt: skip
    good.write_text(json.dumps({"sweeps": batch}))
    page.set_input_files("#batch-file", str(good))
    page.click("#batch-form button[type=submit]")
    page.locator("#batch-status", has_text="Batch").wait_for()
    text = page.locator("#batch-status").inner_text()
    tilt_again, curb, fall = (int(word) for word in re.findall(r"(\d+) \(", text))
    assert f"{tilt_again} (done)" in text  # every point reused
    for batch_sweep in (curb, fall):
        watch_until_done(page, batch_sweep, timeout_s=120)
    # The list tells sweeps of one scenario apart by their options.
    options = {i: page.inner_text(f'tr[data-sweep-id="{i}"] td.options-cell') for i in (curb, fall)}
    assert options == {curb: "duration_s 3", fall: "resolution coarse"}, options

    # Overlay the two tilt sweeps from the list: tick both, press the button.
    for overlaid in (sweep_id, tilt_again):
        page.check(f'tr[data-sweep-id="{overlaid}"] input[type=checkbox]')
    page.click("#compare")
    page.wait_for_selector("#plot[data-state=drawn]")
    first, second = plotted(page)
    assert [first["meta"]["sweep_id"], second["meta"]["sweep_id"]] == [sweep_id, tilt_again]
    assert second["x"] == [0.2, 10] and second["y"] == [first["y"][0], first["y"][-1]]
    screenshot(page, tmp_path, "dashboard-overlay.png")

    # A run page: the curb run's three accelerations with frequency and log decrement marked.
    with httpx2.Client(base_url=served, timeout=30) as api:
        runs = api.get(f"/api/sweeps/{curb}/results").json()
        (fall_run,) = api.get(f"/api/sweeps/{fall}/results").json()
    marked = next(r for r in runs if r["metrics"]["log_decrement"] is not None)
    # A sweep or run page with nothing to draw says why and shows no empty figure.
    seen = len(console.errors)
    for query, said, parts in [
        ("sweep.html", "No sweep given", ("#figure", "#tools", "#points")),
        ("sweep.html?ids=999999", "Could not draw", ("#figure", "#tools", "#points")),
        ("run.html", "No run given", ("#figure", "#download")),
        ("run.html?result=999999", "Could not draw the run", ("#figure", "#download")),
    ]:
        page.goto(f"{served}/{query}")
        page.locator("#summary", has_text=said).wait_for()
        assert not any(page.locator(part).is_visible() for part in parts), query
    missing = console.errors[seen:]
    assert all("404" in e for e in missing), missing  # the sweep asked for on purpose
    del console.errors[seen:]
    page.goto(f"{served}/sweep.html?id={curb}")  # ?id= as well as ?ids=
    page.click(f'#points a[href="/run.html?result={marked["result_id"]}&sweep={curb}"]')
    page.wait_for_selector("#plot[data-state=drawn]")
    signals = plotted(page, "signal")
    assert [t["meta"]["column"] for t in signals] == [
        "accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2",
    ]  # fmt: skip
    assert all(len(t["y"]) == len(signals[0]["x"]) > 500 for t in signals)  # 3 s at 200 Hz
    assert plotted(page, "envelope"), "the log decrement is not marked"
    assert f"pitch {marked['metrics']['pitch_frequency_hz']:.2f} Hz" in page.inner_text("#plot")
    # The metrics beside the thesis's section 4.1 values (curb: model 1.1 Hz, measured 1.08-1.25).
    pitch = page.locator('#metrics tr[data-metric="pitch frequency"] td').all_inner_texts()
    ours = marked["metrics"]["pitch_frequency_hz"]
    assert pitch[1:] == ["1.1", "1.08–1.25", "Hz"] and float(pitch[0]) == pytest.approx(ours, 1e-3)
    decrement = page.locator('#metrics tr[data-metric="log decrement"] td').all_inner_texts()
    assert decrement[1:3] == ["0.36", "0.24"]
    page.goto(f"{served}/run.html?result={marked['result_id']}")  # no ?sweep: found from the run
    page.wait_for_selector("#plot[data-state=drawn]")
    assert page.get_attribute("#back", "href") == f"/sweep.html?ids={curb}"
    assert page.locator('#metrics tr[data-metric="pitch frequency"]').count() == 1
    screenshot(page, tmp_path, "dashboard-run.png")

    # The fall arrest's run page adds the input force under the accelerations (thesis Fig. 12).
    assert fall_run["success"] and fall_run["has_timeseries"], fall_run
    page.goto(f"{served}/run.html?result={fall_run['result_id']}&sweep={fall}")
    page.wait_for_selector("#plot[data-state=drawn]")
    columns = [t["meta"]["column"] for t in plotted(page, "signal")]
    assert columns == ["accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2", "input_force_N"]
    model_step = fall_run["provenance"]["conditions"]["model_time_step_s"]  # finer than asked
    assert f"(model stepped at {model_step} s)" in page.inner_text("#summary")
    screenshot(page, tmp_path, "dashboard-run-fall-arrest.png")
    assert console.errors == []


def load_times(p: Any, url: str, tmp_path: Path) -> dict[str, float]:
    """Navigation start to the figure drawn: the first visit, and the median of returning visits
    (the browser has plotly.js compiled in its code cache, as a user's does after two visits)."""
    profile = tmp_path / "chromium-profile"
    context = p.chromium.launch_persistent_context(
        str(profile), executable_path=str(CHROMIUM), headless=True,
        viewport={"width": 1280, "height": 800},
    )  # fmt: skip
    drawn = []
    try:
        for _ in range(5):
            page = context.new_page()
            page.goto(url)
            page.wait_for_selector("#plot[data-state=drawn]")
            drawn.append(page.evaluate("window.scissorlift.timings.first_drawn_ms"))
            page.close()
    finally:
        context.close()
    # Chromium keeps compiled code from the third load of a script on (the second produces it).
    return {
        "first_visit_ms": round(drawn[0]),
        "returning_visit_ms": round(statistics.median(drawn[2:])),
    }


def test_the_diagnosis_page_diagnoses_a_shipped_example_with_the_tabs_token(
    served: str, browser: Any, tmp_path: Path
):
    """The Diagnosis page lists the datasets shipped with scissorlift and diagnoses Table 6's
    measured CG in one click (a real diagnosis on the served workers, ~1 min of CPU). The upload
    carries the tab's API token as the other pages' writes do (until session 21 it sent none,
    so on a server with a token the page could not diagnose at all)."""
    _p, chromium = browser
    console = Console()
    page = console.watch(chromium.new_page(viewport={"width": 1280, "height": 900}))
    sent: list[str | None] = []
    page.on(
        "request",
        lambda r: (
            r.method == "POST"
            and r.url.endswith("/api/diagnoses")
            and sent.append(r.headers.get("authorization"))
        ),
    )
    page.goto(f"{served}/diagnosis.html")
    page.evaluate("sessionStorage.setItem('scissorlift-token', 'tab-token')")
    page.locator('li[data-example="thesis_modal"]').wait_for()
    assert page.locator('li[data-example="thesis_modal"] button').count() == 0  # a summary only
    page.click('li[data-example="table6_cg"] button')
    page.wait_for_selector("#summary:not([hidden])", timeout=300_000)
    assert sent == ["Bearer tab-token"]
    diagnosis_id = int(page.url.rsplit("?id=", 1)[1])
    with httpx2.Client(base_url=served, timeout=30) as api:
        stored = api.get(f"/api/diagnoses/{diagnosis_id}").json()
    assert stored["dataset"]["kind"] == "cg_table" and stored["dataset"]["rows"] == 4
    report = stored["report"]
    assert page.inner_text("#verdict") == report["verdict"] == "effect_found"
    before, after = report["baseline"]["error"], report["after"]["error"]
    assert after["rms_error_z_mm"] < before["rms_error_z_mm"]  # the refit explains some of it
    cells = page.locator("#errors tbody tr").first.locator("td").all_inner_texts()
    assert cells[0] == next(k for k, v in before.items() if isinstance(v, float))
    assert page.locator("#figures .figure .main-svg").count() >= 1  # drawn by plotly.js
    # Listed among the earlier diagnoses; its link (this page with ?id=N) shows the report again.
    earlier = page.locator(f'#history-list li[data-diagnosis-id="{diagnosis_id}"]')
    earlier.filter(has_text="effect_found").wait_for()
    screenshot(page, tmp_path, "dashboard-diagnosis.png")
    earlier.locator("a").click()
    page.wait_for_selector("#summary:not([hidden])")
    assert page.inner_text("#verdict") == "effect_found"
    # Its Delete button asks first: dismissed, the diagnosis stays; confirmed, it is gone from
    # the list and from the API.
    earlier = page.locator(f'#history-list li[data-diagnosis-id="{diagnosis_id}"]')
    page.once("dialog", lambda dialog: dialog.dismiss())
    earlier.locator("button", has_text="Delete").click()
    page.wait_for_timeout(300)
    assert earlier.count() == 1
    page.once("dialog", lambda dialog: dialog.accept())
    earlier.locator("button", has_text="Delete").click()
    earlier.wait_for(state="detached")
    with httpx2.Client(base_url=served, timeout=30) as api:
        assert api.get(f"/api/diagnoses/{diagnosis_id}").status_code == 404
    assert console.errors == []


@pytest.mark.timeout(240)
def test_the_chapter4_page_queues_the_chapter_and_draws_each_reading_beside_the_thesis(
    served: str, browser: Any, tmp_path: Path
):
    """The Chapter 4 page: its button queues the seven readings' batch (seen queued with the
    workers held, then cancelled: 42 real thresholds are a benchmark's work, not a test's), and
    a real tilt sweep at the thesis's conditions is drawn in the tilt panel and tabled beside the
    thesis's value, as the API stores it."""
    _p, chromium = browser
    console = Console()
    page = console.watch(chromium.new_page(viewport={"width": 1280, "height": 900}))
    with workers_held(served):
        page.goto(f"{served}/chapter4.html")
        page.wait_for_selector("#plot[data-state=drawn]")
        # all five panels drawn, also one with nothing to plot yet (plotly.js skips a subplot
        # without a trace: the fall arrest's, which has no thesis markers either)
        assert page.locator("#plot g.cartesianlayer > g.subplot").count() == 5
        page.select_option("#resolution", "coarse")
        page.click("#queue")
        status = page.locator("#queue-status", has_text="Queued batch")
        status.wait_for(timeout=10_000)
        batch_id = int(status.inner_text().split()[2].rstrip(":"))
        with httpx2.Client(base_url=served, timeout=30) as api:
            batch = api.get(f"/api/batches/{batch_id}").json()
            assert [(s["scenario"], s["options"]) for s in batch["sweeps"]] == [
                ("tilt", {"resolution": "coarse"}),
                ("lateral", {"resolution": "coarse"}),
                ("lateral", {"push": "step", "resolution": "coarse"}),
                ("curb", {"resolution": "coarse"}),
                ("pothole", {"resolution": "coarse"}),
                ("fall-arrest", {"resolution": "coarse"}),
                ("fall-arrest", {"drop_height_m": 3.35, "resolution": "coarse"}),
            ]
            assert all(s["stiffness_ratios"] == [0.2, 0.5, 1, 2, 5, 10] for s in batch["sweeps"])
            for sweep in batch["sweeps"]:
                assert api.post(f"/api/sweeps/{sweep['id']}/cancel").status_code == 200
            tilt = api.post(
                "/api/sweeps",
                json={"scenario": "tilt", "stiffness_ratios": [0.2, 0.437],
                      "options": {"resolution": "coarse"}},
            ).json()  # fmt: skip
    # the page refreshes itself while a reading's sweep runs (the new sweep is pending until it
    # has a result, then drawn)
    page.reload()
    page.wait_for_function(
        """id => (document.getElementById('plot').data || [])
             .some(t => t.meta && t.meta.role === 'sweep' && t.meta.sweep_id === id
                        && t.x.length === 2)""",
        arg=tilt["id"],
        timeout=180_000,
    )
    with httpx2.Client(base_url=served, timeout=30) as api:
        rows = api.get(f"/api/sweeps/{tilt['id']}/results").json()
        chapter = {r["key"]: r for r in api.get("/api/chapter4").json()["readings"]}
    (line,) = [t for t in plotted(page) if t["meta"]["reading"] == "tilt"]
    assert line["y"] == [r["threshold"] for r in rows]
    assert chapter["tilt"]["sweep_id"] == tilt["id"]
    page.locator("#summary", has_text="readings finished").wait_for()
    # a cell is our value over "(thesis, deviation)" on a second line
    cells = [
        " ".join(c.split()) for c in page.locator('tr[data-reading="tilt"] td').all_inner_texts()
    ]
    ours, thesis = rows[0]["threshold"], 6.55
    assert cells[0].startswith(f"{ours:.4g} (6.55, ")  # SR 0.2, with the thesis's value
    shown = float(cells[0].split(", ")[1].rstrip(" %)").replace("−", "-").replace("±", ""))
    assert shown == pytest.approx(100 * (ours - thesis) / thesis, abs=0.051)
    assert cells[1] == "–"  # SR 0.5: not in this sweep
    worn = page.inner_text('tr[data-reading="tilt"] td[data-column="worn"]').split()
    assert worn == ["–", "(thesis", "−9.2", "%)"]  # no SR 1 of ours; the thesis's 6.55 / 7.21
    assert cells[-1].startswith(f"{tilt['id']} (done, coarse)")
    (thesis_marks,) = [t for t in plotted(page, "thesis") if t["meta"]["scenario"] == "tilt"]
    assert dict(zip(thesis_marks["x"], thesis_marks["y"], strict=True)) == {
        0.2: 6.55, 1: 7.21, 10: 7.39
    }  # fmt: skip
    assert page.get_attribute("#csv", "href") == "/api/chapter4?format=csv"
    screenshot(page, tmp_path, "dashboard-chapter4.png")
    # on a phone's width the page redraws the panels one under another (columns=1)
    page.set_viewport_size({"width": 420, "height": 900})
    page.wait_for_function("document.getElementById('plot').layout.legend.orientation === 'h'")
    layout = page.evaluate("document.getElementById('plot').layout")
    assert layout["xaxis5"]["domain"] == layout["xaxis"]["domain"]
    screenshot(page, tmp_path, "dashboard-chapter4-narrow.png")
    assert console.errors == []
