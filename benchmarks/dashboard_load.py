"""How long the sweep page takes to draw a finished sweep, in headless Chromium.

Starts `scissorlift serve` on a temporary SQLite file with 2 local workers, runs a real sweep
(default: the tilt-table threshold at six ratios, SR 0.2..10, coarse search), then loads
/sweep.html?ids=N and prints the time from navigation start to the figure drawn, for a first
visit (empty browser profile) and for returning visits (plotly.js in the browser's code cache),
with where the time goes.

    .venv/bin/python benchmarks/dashboard_load.py
    .venv/bin/python benchmarks/dashboard_load.py --server http://127.0.0.1:8000 --sweep 3
    .venv/bin/python benchmarks/dashboard_load.py --screenshot docs/img/sweep-page.png
    .venv/bin/python benchmarks/dashboard_load.py --body '{"kind": "response", "test": "curb",
        "stiffness_ratios": [0.2, 0.5, 1, 2, 5, 10], "options": {}}'
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx2 as httpx

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the end-to-end tests' server helper, shared rather than copied
from tests.app.serving import serving  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
DEFAULT_BODY = {
    "scenario": "tilt",
    "stiffness_ratios": [0.2, 0.437, 0.956, 2.09, 4.57, 10],
    "options": {"resolution": "coarse"},
}
TIMINGS_JS = """() => {
  const nav = performance.getEntriesByType('navigation')[0];
  const figure = performance.getEntriesByType('resource').find(r => r.name.includes('/figure'));
  return {drawn_ms: window.scissorlift.timings.first_drawn_ms,
          plotly_ready_ms: nav.domContentLoadedEventEnd,
          figure_fetched_ms: figure ? figure.responseEnd : null};
}"""


def run_sweep(base: str, body: dict[str, Any], timeout_s: float) -> int:
    with httpx.Client(base_url=base, timeout=30) as client:
        created = client.post("/api/sweeps", json=body)
        created.raise_for_status()
        sweep_id = int(created.json()["id"])
        started = time.monotonic()
        while time.monotonic() - started < timeout_s:
            sweep = client.get(f"/api/sweeps/{sweep_id}").json()
            if sweep["status"] in ("done", "failed", "cancelled"):
                print(f"sweep {sweep_id}: {sweep['status']} in {time.monotonic() - started:.0f} s")
                return sweep_id
            time.sleep(1.0)
    raise SystemExit(f"sweep {sweep_id} did not finish in {timeout_s} s")


def measure(url: str, visits: int, screenshot: Path | None) -> list[dict[str, float]]:
    from playwright.sync_api import sync_playwright

    out = []
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True,
            viewport={"width": 1280, "height": 800},
        )  # fmt: skip
        try:
            for visit in range(visits):
                page = context.new_page()
                page.goto(url)
                page.wait_for_selector("#plot[data-state=drawn]")
                out.append(page.evaluate(TIMINGS_JS))
                if screenshot is not None and visit == visits - 1:
                    page.wait_for_timeout(300)
                    screenshot.parent.mkdir(parents=True, exist_ok=True)
                    page.screenshot(path=str(screenshot), full_page=True)
                page.close()
        finally:
            context.close()
    return out


def report(url: str, timings: list[dict[str, float]]) -> None:
    print(f"{url}: navigation start to figure drawn, 1280x800, headless Chromium")
    for visit, t in enumerate(timings, start=1):
        print(
            f"  visit {visit}: drawn {t['drawn_ms']:.0f} ms "
            f"(plotly.js evaluated {t['plotly_ready_ms']:.0f} ms, "
            f"figure JSON fetched {t['figure_fetched_ms']:.0f} ms)"
        )
    returning = [t["drawn_ms"] for t in timings[2:]] or [timings[-1]["drawn_ms"]]
    print(f"first visit: {timings[0]['drawn_ms']:.0f} ms")
    print(f"returning visits (code cache warm), median: {statistics.median(returning):.0f} ms"
          " (goal: under 1000 ms; tests/app/test_dashboard_browser.py checks only that it is"
          " well under the first visit)")  # fmt: skip
    after = [t["drawn_ms"] - t["plotly_ready_ms"] for t in timings]
    print(f"after plotly.js is ready, median: {statistics.median(after):.0f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", help="measure a running service instead of starting one")
    parser.add_argument("--sweep", type=int, help="sweep id on --server")
    parser.add_argument("--body", type=json.loads, default=DEFAULT_BODY, help="sweep to run")
    parser.add_argument("--visits", type=int, default=6)
    parser.add_argument("--timeout", type=float, default=900, help="seconds for the sweep to run")
    parser.add_argument(
        "--screenshot", type=Path, help="save the whole sweep page (1280 wide) here"
    )
    args = parser.parse_args()
    if args.server:
        if args.sweep is None:
            parser.error("--server needs --sweep")
        url = f"{args.server.rstrip('/')}/sweep.html?ids={args.sweep}"
        report(url, measure(url, args.visits, args.screenshot))
        return
    with (
        tempfile.TemporaryDirectory(prefix="scissorlift-bench-") as folder,
        serving(Path(folder), workers=2) as base,
    ):
        sweep_id = run_sweep(base, args.body, args.timeout)
        url = f"{base}/sweep.html?ids={sweep_id}"
        report(url, measure(url, args.visits, args.screenshot))


if __name__ == "__main__":
    main()
