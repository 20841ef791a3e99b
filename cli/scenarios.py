"""`scissorlift threshold` and `scissorlift reproduce`: the thesis's Chapter 4, from the shell."""

from __future__ import annotations

import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from sim.limits import (
    DROP_HEIGHT_M,
    PUSH_HELP,
    RESOLUTION_HELP,
    SCENARIOS,
    STIFFNESS_RATIO,
    InputError,
)

console = Console()
err_console = Console(stderr=True)
THESIS_KEYS = {
    "tilt": "tilt_table_rollover_deg",
    "lateral": "lateral_force_rollover_N",
    "curb": "curb_impact_tipover_speed_m_per_s",
    "pothole": "pothole_device_height_rollover_mm",
    "fall-arrest": "fall_arrest_rear_wheel_lift",
}
DEFAULT_RATIOS = "0.2,0.5,1,2,5,10"


def thesis_value(scenario: str, ratio: float) -> float | None:
    """The thesis's stated value (Chapter 4) at this stiffness ratio, if it states one."""
    from importlib import resources

    data = json.loads(resources.files("sim").joinpath("data/thesis_results.json").read_text())
    entry = data["thresholds"][THESIS_KEYS[scenario]]
    for key, value in entry.items():
        try:
            if abs(float(key) - ratio) < 1e-9 and isinstance(value, int | float):
                return float(value)
        except ValueError:
            continue
    return None


def _job(scenario: str, ratio: float, options: dict[str, Any]) -> dict[str, Any]:
    from sim.scenarios import run_threshold

    return run_threshold({"scenario": scenario, "stiffness_ratio": ratio, "options": options})


def _fail(err: Exception) -> None:
    err_console.print(f"[red]error:[/red] {err}")
    raise typer.Exit(2)


Resolution = Annotated[str, typer.Option(help=RESOLUTION_HELP)]


def register(app: typer.Typer) -> None:
    @app.command()
    def threshold(
        scenario: Annotated[str, typer.Argument(help="one of " + ", ".join(SCENARIOS))],
        ratio: Annotated[float, typer.Option(help="stiffness ratio (thesis eq. 27)")] = 1.0,
        resolution: Resolution = "normal",
        time_step: Annotated[float, typer.Option(help="time step, s")] = 1e-3,
        drop_height: Annotated[
            float | None, typer.Option(help="fall arrest: 1.83 or 3.35 m drop history")
        ] = None,
        force_csv: Annotated[
            Path | None, typer.Option(help="fall arrest: your force history, CSV time_s,force_N")
        ] = None,
        absorber_force: Annotated[
            float | None,
            typer.Option(
                help="fall arrest: the drop arrested through an energy absorber deploying at "
                "this force, N (1000..20000)"
            ),
        ] = None,
        push: Annotated[
            str | None, typer.Option(help="lateral: ramp (default) or step. " + PUSH_HELP)
        ] = None,
        as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
    ) -> None:
        """One scenario's tip-over threshold at one stiffness ratio, beside the ISO 16368 value."""
        options: dict[str, Any] = {"resolution": resolution, "time_step_s": time_step}
        try:
            if scenario not in SCENARIOS:
                raise InputError("scenario", scenario, "one of " + ", ".join(SCENARIOS))
            STIFFNESS_RATIO.check("ratio", ratio)
            if drop_height is not None:
                if drop_height not in DROP_HEIGHT_M:
                    raise InputError("drop-height", drop_height, "1.83 or 3.35")
                options["drop_height_m"] = drop_height
            if force_csv is not None:
                options["force_csv"] = force_csv.read_text()
            if absorber_force is not None:
                options["absorber_force_n"] = absorber_force
            if push is not None:
                if scenario != "lateral":
                    raise InputError("push", push, "only with scenario lateral")
                options["push"] = push
            result = _job(scenario, ratio, options)
        except (InputError, OSError) as err:
            _fail(err)
        if as_json:
            print(json.dumps(result))
            return
        table = Table(title=f"{scenario} at stiffness ratio {ratio:g}")
        for col in ("threshold", "thesis", "ISO 16368 rigid", "simulations", "wall s"):
            table.add_column(col, justify="right")
        unit = result["unit"]
        thesis = thesis_value(scenario, ratio)
        table.add_row(
            _fmt(result["threshold"], unit),
            _fmt(thesis, unit),
            _fmt(result["iso16368_rigid"], unit),
            str(result["simulations"]),
            f"{result['wall_s']:.1f}",
        )
        console.print(table)
        console.print(f"criterion: {result['criterion']}")
        if not result["success"]:
            console.print(f"[red]{result['message']}[/red]")

    @app.command()
    def lanyard(
        drop_height: Annotated[
            float, typer.Option(help="free fall before the lanyard bites, m (0.1..6)")
        ] = 1.83,
        absorber_force: Annotated[
            float | None,
            typer.Option(
                help="tear-web absorber's deployment force, N (1000..20000; ANSI Z359.13 "
                "averages at most 4000); omit for the elastic lanyard of the shipped histories"
            ),
        ] = None,
        mass: Annotated[float, typer.Option(help="falling mass, kg (40..150)")] = 77.0,
        out: Annotated[Path | None, typer.Option(help="write the CSV here, not stdout")] = None,
    ) -> None:
        """Write a fall-arrest force history (CSV time_s,force_N) for `threshold fall-arrest
        --force-csv`: a manikin's fall arrested by the calibrated webbing, with or without an
        energy absorber."""
        from sim.scenarios import lanyard as model

        try:
            deploy = math.inf if absorber_force is None else absorber_force
            text = model.arrest_csv(model.arrest(drop_height, deploy, mass))
            if out is None:
                sys.stdout.write(text)
            else:
                out.write_text(text)
        except InputError as err:
            option = {
                "drop_height_m": "drop-height",
                "mass_kg": "mass",
                "absorber_force_n": "absorber-force",
            }.get(err.field, err.field)
            _fail(InputError(option, err.value, err.allowed))
        except OSError as err:
            _fail(err)

    @app.command()
    def reproduce(
        ratios: Annotated[
            str, typer.Option(help="comma-separated stiffness ratios")
        ] = DEFAULT_RATIOS,
        jobs: Annotated[int, typer.Option(help="worker processes")] = 1,
        scenarios: Annotated[str, typer.Option(help="comma-separated")] = ",".join(SCENARIOS),
        resolution: Resolution = "normal",
        time_step: Annotated[float, typer.Option(help="time step, s")] = 1e-3,
        as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
    ) -> None:
        """Every scenario at every ratio (fall arrest at both drops), with the thesis's value and
        the ISO 16368 rigid value beside ours: thesis Figs. 14-22 as a table."""
        try:
            values = [STIFFNESS_RATIO.check("ratios", float(r)) for r in ratios.split(",") if r]
            names = [s.strip() for s in scenarios.split(",") if s.strip()]
            for name in names:
                if name not in SCENARIOS:
                    raise InputError("scenarios", name, "one of " + ", ".join(SCENARIOS))
            if not 1 <= jobs <= 64:
                raise InputError("jobs", jobs, "1..64")
        except (InputError, ValueError) as err:
            _fail(err)
        tasks: list[tuple[str, float, dict[str, Any]]] = []
        base = {"resolution": resolution, "time_step_s": time_step}
        for name in names:
            # the fall arrest at both drops; the lateral force as a slow ramp and, as the thesis's
            # numbers read, applied at once and held (sim.scenarios.lateral)
            variants: list[dict[str, Any]] = [{}]
            if name == "fall-arrest":
                variants = [{"drop_height_m": drop} for drop in DROP_HEIGHT_M]
            elif name == "lateral":
                variants = [{}, {"push": "step"}]
            for variant in variants:
                for ratio in values:
                    tasks.append((name, ratio, {**base, **variant}))
        start = time.perf_counter()
        rows = _run_all(tasks, jobs, show=sys.stderr.isatty() and not as_json)
        wall = time.perf_counter() - start
        rows.sort(
            key=lambda r: (
                names.index(r["scenario"]),
                r.get("drop_height_m") or 0,
                r.get("push") == "step",
                r["stiffness_ratio"],
            )
        )
        if as_json:
            print(json.dumps({"rows": rows, "wall_s": round(wall, 2), "jobs": jobs}))
            return
        processes = f"{jobs} process" + ("es" if jobs > 1 else "")
        counted = f"{len(rows)} threshold" + ("s" if len(rows) != 1 else "")
        table = Table(title=f"Chapter 4 reproduced ({counted}, {wall:.0f} s, {processes})")
        for col in ("scenario", "SR", "ours", "thesis", "vs thesis", "ISO rigid", "sims", "wall s"):
            table.add_column(col, justify="right")
        for r in rows:
            label = r["scenario"] + (f" {r['drop_height_m']} m" if r.get("drop_height_m") else "")
            label += " step" if r.get("push") == "step" else ""
            table.add_row(
                label,
                f"{r['stiffness_ratio']:g}",
                _fmt(r["threshold"], r["unit"]),
                _fmt(r["thesis"], r["unit"]),
                _percent_from(r["threshold"], r["thesis"]),
                _fmt(r["iso16368_rigid"], r["unit"]),
                str(r["simulations"]),
                f"{r['wall_s']:.1f}",
            )
        console.print(table)


def _run_all(
    tasks: list[tuple[str, float, dict[str, Any]]], jobs: int, show: bool
) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=err_console, disable=not show) as progress:
        bar = progress.add_task("thresholds", total=len(tasks))
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_job, *task): task for task in tasks}
            for future in as_completed(futures):
                scenario, ratio, opts = futures[future]
                result = future.result()
                prov = {k: v for k, v in result.get("provenance", {}).items() if k != "params"}
                rows.append(
                    {
                        "scenario": scenario,
                        "stiffness_ratio": ratio,
                        "drop_height_m": opts.get("drop_height_m"),
                        "push": opts.get("push", "ramp") if scenario == "lateral" else None,
                        "threshold": result["threshold"],
                        "unit": result["unit"],
                        "thesis": thesis_value(scenario, ratio),
                        "iso16368_rigid": result["iso16368_rigid"],
                        "simulations": result["simulations"],
                        "wall_s": result["wall_s"],
                        "success": result["success"],
                        "message": result["message"],
                        "details": result.get("details", {}),
                        "provenance": prov,
                    }
                )
                progress.advance(bar)
    return rows


def _percent_from(value: float | None, reference: float | None) -> str:
    """'+1.4 %': how far ours lies from the thesis's value; '-' where it gives none."""
    if value is None or not reference:
        return "-"
    return f"{100 * (value / reference - 1):+.1f} %"


def _fmt(value: float | None, unit: str) -> str:
    return "-" if value is None else f"{value:.4g} {unit}"
