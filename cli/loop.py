"""Measured-data commands: synth (a dataset with an undeclared effect), check, diagnose.

`cli.main` calls `register(app)` to add them to the `scissorlift` command.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from sim.limits import InputError

console = Console(soft_wrap=True)
err_console = Console(stderr=True, soft_wrap=True)


def _fail(err: Exception) -> typer.Exit:
    err_console.print(f"[red]error:[/red] {err}")
    return typer.Exit(2)


def synth(
    test: Annotated[str, typer.Option(help="curb or pothole")] = "curb",
    effect: Annotated[
        str, typer.Option(help="an effect name, a comma-separated list, or none")
    ] = "none",
    seed: Annotated[int, typer.Option(help="random seed")] = 0,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("synthetic"),
    stiffness_error: Annotated[
        float, typer.Option(help="relative stiffness-ratio error built into the data")
    ] = 0.0,
    size: Annotated[float, typer.Option(help="effect size, times the realistic size")] = 1.0,
    duration: Annotated[float, typer.Option(help="record length, s")] = 6.0,
) -> None:
    """Write a synthetic accelerometer dataset with an undeclared effect (truth in truth.json)."""
    from sim.loop.synth import synthesize

    try:
        if test not in ("curb", "pothole"):
            raise InputError("test", test, "curb or pothole")
        if not 3.0 <= duration <= 20.0:
            raise InputError("duration", duration, "3..20 s")
        path = synthesize(test, effect, seed, out, stiffness_error, size, duration)
    except InputError as err:
        raise _fail(err) from err
    typer.echo(str(path))


def check(dataset: Annotated[Path, typer.Argument(help="the dataset's metadata JSON")]) -> None:
    """Validate a measured dataset and summarise it."""
    from sim.loop.dataset import load_dataset

    try:
        ds = load_dataset(dataset)
    except InputError as err:
        raise _fail(err) from err
    n = len(next(iter(ds.columns.values())))
    typer.echo(f"ok: {ds.kind}, {n} rows, columns {', '.join([*ds.columns, *ds.text_columns])}")


def diagnose(
    dataset: Annotated[Path, typer.Argument(help="the dataset's metadata JSON")],
    as_json: Annotated[bool, typer.Option("--json", help="print the report as JSON")] = False,
    html: Annotated[
        Path | None, typer.Option("--html", help="write the report with its plots here")
    ] = None,
) -> None:
    """Find what the model misses in a measurement, add it, refit, report before and after."""
    from sim.loop.dataset import load_dataset
    from sim.loop.jobs import json_clean
    from sim.loop.report import run_diagnosis, split_report

    try:
        ds = load_dataset(dataset)
        report = run_diagnosis(ds)
    except InputError as err:
        raise _fail(err) from err
    public, figures = split_report(report)
    public = json_clean(public)
    if html is not None:
        _write_html(html, public, json_clean(figures))
    if as_json:
        typer.echo(json.dumps(public, indent=2))
        return
    console.print(f"verdict: [bold]{public['verdict']}[/bold]")
    table = Table(title="candidates")
    for col in ("effect", "score", "parameters"):
        table.add_column(col)
    for c in public["candidates"]:
        params = ", ".join(f"{k}={v:.4g}" for k, v in c["parameters"].items() if v is not None)
        table.add_row(c["effect"], f"{c['score']:.3f}", params)
    console.print(table)
    for s in public["selected"]:
        console.print(f"selected {s['effect']}: {s['parameters']} (95% {s['intervals']})")
    console.print(f"error before: {public['baseline']['error']}")
    console.print(f"error after:  {public['after']['error']}")


def _write_html(path: Path, report: dict[str, Any], figures: list[dict[str, Any]]) -> None:
    """One self-contained page: plotly.js from the installed plotly package, no CDN."""
    from importlib import resources

    plotly_js = resources.files("plotly").joinpath("package_data", "plotly.min.js").read_text()
    divs = "\n".join(f'<div id="fig{i}" style="height:420px"></div>' for i in range(len(figures)))
    calls = "\n".join(
        f"Plotly.newPlot('fig{i}', {json.dumps(f['data'])}, {json.dumps(f['layout'])});"
        for i, f in enumerate(figures)
    )
    body = json.dumps(report, indent=2).replace("<", "&lt;")
    path.write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>diagnosis</title>"
        f"<script>{plotly_js}</script></head><body>"
        f"<h1>Diagnosis: {report['verdict']}</h1>{divs}<pre>{body}</pre>"
        f"<script>{calls}</script></body></html>"
    )


def register(app: typer.Typer) -> None:
    app.command()(synth)
    app.command()(check)
    app.command()(diagnose)
