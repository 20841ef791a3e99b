"""The `scissorlift` command line: model checks (cg, response, modes); cli.service adds the
service."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from cli.loop import register as register_loop
from sim.limits import PLATFORM_HEIGHT_M, RESPONSE_TESTS, InputError

app = typer.Typer(
    help="Dynamic scissor-lift tip-over model (after Hartsell, 2010).", no_args_is_help=True
)
console = Console()


def _fail(err: InputError) -> None:
    console.print(f"[red]error:[/red] {err}")
    raise typer.Exit(2)


def _thesis_cg_rows() -> dict[float, dict[str, float]]:
    from importlib import resources

    text = resources.files("sim").joinpath("data", "cg_measured.csv").read_text()
    rows = csv.DictReader(ln for ln in text.splitlines() if ln and not ln.startswith("#"))
    return {float(r["platform_height_m"]): {k: float(v) for k, v in r.items()} for r in rows}


@app.command()
def cg(
    height: Annotated[
        list[float] | None, typer.Option("--height", help="platform height, m")
    ] = None,
    unloaded: Annotated[bool, typer.Option(help="without the platform loads (Table 6)")] = False,
    ratio: Annotated[float, typer.Option(help="stiffness ratio (eq. 27)")] = 1.0,
    time_step: Annotated[float, typer.Option(help="time step, s")] = 1e-3,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """Centre of gravity after static equilibrium at each platform height.

    x is measured from the middle of the wheelbase (as Table 6's force plates measure it)."""
    from sim.assembly import settled_lift
    from sim.params import LiftParams
    from sim.provenance import provenance

    height = height or [5.8]
    try:
        for h in height:
            PLATFORM_HEIGHT_M.check("height", h)
        params = LiftParams.default().with_overrides(
            {"loads_on": not unloaded, "stiffness_ratio": ratio}
        )
    except InputError as err:
        _fail(err)
    x_ref = params.geometry["wheel_centre_x_m"]
    rows = []
    for h in height:
        model = settled_lift(params, h, time_step)
        x, y, z = model.centre_of_gravity()
        rows.append(
            {
                "platform_height_m": round(model.platform_height(), 5),
                "requested_height_m": h,
                "x_m": round(x - x_ref, 5),
                "y_m": round(y, 8),
                "z_m": round(z, 5),
            }
        )
        model.close()
    if as_json:
        prov = provenance(params, time_step, unloaded=unloaded)
        for r in rows:
            r["provenance"] = {
                k: prov[k] for k in ("params_hash", "time_step_s", "engine", "code_version")
            }
        typer.echo(json.dumps(rows, indent=2))
        return
    thesis = _thesis_cg_rows()
    table = Table(title=f"CG, {'unloaded' if unloaded else 'rated load'}, SR {ratio:g} (mm)")
    for col in ("height m", "x", "z", "thesis x", "thesis z", "measured x", "measured z"):
        table.add_column(col, justify="right")
    for r in rows:
        ref = thesis.get(round(r["requested_height_m"], 3)) if unloaded else None
        cells = [f"{r['requested_height_m']:.3f}", f"{r['x_m'] * 1e3:.1f}", f"{r['z_m'] * 1e3:.1f}"]
        if ref:
            cells += [
                f"{ref[k] * 1e3:.0f}"
                for k in ("thesis_model_x_m", "thesis_model_z_m", "measured_x_m", "measured_z_m")
            ]
        else:
            cells += ["-"] * 4
        table.add_row(*cells)
    console.print(table)


@app.command()
def response(
    test: Annotated[str, typer.Argument(help="curb or pothole")],
    speed: Annotated[float, typer.Option(help="travel speed, m/s")] = 0.29,
    ratio: Annotated[float, typer.Option(help="stiffness ratio (eq. 27)")] = 1.0,
    time_step: Annotated[float, typer.Option(help="time step, s")] = 1e-3,
    duration: Annotated[float, typer.Option(help="simulated time, s")] = 8.0,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
    csv_file: Annotated[
        Path | None, typer.Option("--csv", help="write the time series here")
    ] = None,
) -> None:
    """The thesis's dynamic validation tests at full height (section 4.1)."""
    from sim.params import LiftParams
    from sim.validation import run_response

    if test not in RESPONSE_TESTS:
        _fail(InputError("test", test, "curb or pothole"))
    try:
        params = LiftParams.default().with_overrides({"stiffness_ratio": ratio})
        result = run_response(test, params, speed, time_step, duration)
    except InputError as err:
        _fail(err)
    if csv_file is not None:
        cols = list(result.timeseries)
        with csv_file.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(cols)
            for row in zip(*(result.timeseries[c] for c in cols), strict=True):
                writer.writerow([f"{v:.6g}" for v in row])
    metrics = {
        k: (None if isinstance(v, float) and math.isnan(v) else v)
        for k, v in result.metrics.items()
    }
    if as_json:
        prov = {k: v for k, v in result.provenance.items() if k != "params"}
        typer.echo(
            json.dumps(
                {
                    "metrics": metrics,
                    "success": result.success,
                    "message": result.message,
                    "provenance": prov,
                },
                indent=2,
            )
        )
        return
    table = Table(title=f"{test} response, {speed} m/s, SR {ratio:g}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k, v in metrics.items():
        table.add_row(k, "-" if v is None else f"{v:.4g}")
    console.print(table)


@app.command()
def modes(
    ratio: Annotated[float, typer.Option(help="stiffness ratio (eq. 27)")] = 1.0,
    height: Annotated[float, typer.Option(help="platform height, m")] = 5.8,
    unloaded: Annotated[bool, typer.Option(help="without the platform loads")] = False,
    count: Annotated[int, typer.Option(help="how many modes, lowest first (1..12)")] = 6,
    time_step: Annotated[float, typer.Option(help="time step of the settling, s")] = 1e-3,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """The settled lift's lowest modes, tyres held (the tilt table's high friction).

    From a linearisation of the force elements on two rigid bodies, base and stack (sim.modes):
    roll = antisymmetric about the lift's XZ plane (roll, sway, yaw), pitch = symmetric (pitch,
    bounce, surge). The scissor's bounce on the actuator (~5.5 Hz at full height) is not among
    them, so the pitch is as good as it is far below that bounce: within 1 % of the multibody at
    5.8 m, 1.7 % at 3.0 m, 9.6 % stowed (docs/model.md, "The low modes, two ways")."""
    from sim.assembly import settled_lift
    from sim.limits import MODE_COUNT, STIFFNESS_RATIO, TIME_STEP_S
    from sim.modes import held_params, rigid_stack_modes
    from sim.provenance import provenance

    try:
        STIFFNESS_RATIO.check("ratio", ratio)
        PLATFORM_HEIGHT_M.check("height", height)
        MODE_COUNT.check("count", count)
        TIME_STEP_S.check("time_step", time_step)
        params = held_params({"stiffness_ratio": ratio, "loads_on": not unloaded})
    except InputError as err:
        _fail(err)
    model = settled_lift(params, height, time_step)
    lin = rigid_stack_modes(model)
    reached = model.platform_height()
    model.close()
    rows = [
        {
            "frequency_hz": round(m.frequency_hz, 5),
            "kind": m.kind,
            "antisymmetric_share": round(m.antisymmetric_share, 4),
        }
        for m in lin.modes[:count]
    ]
    if as_json:
        prov = provenance(params, time_step, platform_height_m=height, unloaded=unloaded)
        doc = {
            "stiffness_ratio": ratio,
            "platform_height_m": round(reached, 5),
            "modes": rows,
            "residual_force_N": round(lin.residual_force_N, 3),
            "provenance": prov,
        }
        typer.echo(json.dumps(doc, indent=2))
        return
    load = "unloaded" if unloaded else "rated load"
    table = Table(title=f"Modes at {height:g} m, {load}, SR {ratio:g}, tyres held")
    for col in ("mode", "frequency Hz", "kind", "antisymmetric share"):
        table.add_column(col, justify="right")
    for i, m in enumerate(lin.modes[:count], 1):
        table.add_row(str(i), f"{m.frequency_hz:.3f}", m.kind, f"{m.antisymmetric_share:.2f}")
    console.print(table)


try:  # the service commands (serve, worker, db, sweep) live in cli.service
    from cli.service import register
except ImportError:  # pragma: no cover - during development of the service
    register = None  # type: ignore[assignment]
if register is not None:
    register(app)

from cli.scenarios import register as register_scenarios  # noqa: E402

register_scenarios(app)
register_loop(app)  # synth, check, diagnose (measured data, issue 6)


if __name__ == "__main__":  # pragma: no cover
    app()
