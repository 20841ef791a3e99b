"""Service commands: serve, worker, db upgrade, sweep submit|status|results.

`cli.main` calls `register(app)` to add them to the `scissorlift` command.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import httpx2
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from app.settings import Settings, get_settings

console = Console(soft_wrap=True)
err_console = Console(stderr=True, soft_wrap=True)

DbOption = Annotated[
    str | None,
    typer.Option(
        "--db",
        help="database URL [env SCISSORLIFT_DATABASE_URL; default sqlite:///./scissorlift.db]",
    ),
]
ServerOption = Annotated[
    str, typer.Option("--server", envvar="SCISSORLIFT_SERVER", help="the service's base URL")
]
TokenOption = Annotated[
    str | None, typer.Option("--token", envvar="SCISSORLIFT_API_TOKEN", help="API token")
]
DEFAULT_SERVER = "http://127.0.0.1:8000"


def _settings(db: str | None, **overrides: Any) -> Settings:
    if db is None and not overrides:
        return get_settings()
    if db is not None:
        overrides["database_url"] = db
    return Settings(**overrides)


def _fail(message: str, code: int = 1) -> typer.Exit:
    err_console.print(f"[red]error:[/red] {message}")
    return typer.Exit(code)


def _prepare_database(settings: Settings) -> None:
    """Upgrade an empty database; refuse an old schema with the command to run."""
    from app.store.db import make_engine
    from app.store.errors import StoreError
    from app.store.migrate import ensure_schema

    engine = make_engine(settings.database_url)
    try:
        ensure_schema(engine, settings.database_url)
    except StoreError as exc:
        raise _fail(str(exc)) from exc
    finally:
        engine.dispose()


def serve(
    host: Annotated[
        str, typer.Option(envvar="SCISSORLIFT_HOST", help="address to listen on")
    ] = "127.0.0.1",
    port: Annotated[
        int, typer.Option(envvar="SCISSORLIFT_PORT", help="port", min=1, max=65535)
    ] = 8000,
    workers: Annotated[int, typer.Option("--workers", help="local worker processes", min=0)] = 2,
    db: DbOption = None,
) -> None:
    """Run the API, the dashboard and N local worker processes (SQLite by default)."""
    import uvicorn

    from app.api.main import UnsafeBinding, create_app
    from workers.loop import WorkerConfig
    from workers.pool import start_workers, stop_workers

    settings = _settings(db, host=host, port=port)
    try:
        app = create_app(settings)
    except UnsafeBinding as exc:
        raise _fail(str(exc), 2) from exc
    _prepare_database(settings)
    processes = start_workers(settings.database_url, workers, WorkerConfig.from_settings(settings))
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    console.print(
        f"scissorlift serving on [bold]http://{shown}:{port}/[/bold] "
        f"(API docs at /docs, {workers} worker(s), database {settings.database_url})"
    )
    # uvicorn re-raises SIGTERM to the handler found at start; make that one unwind this frame.
    signal.signal(signal.SIGTERM, _exit_on_signal)
    try:
        uvicorn.run(app, host=host, port=port, log_level="warning")
    finally:
        if processes:
            console.print("stopping workers (they finish their current job; Ctrl-C to release)")
            try:
                stop_workers(processes)
            except KeyboardInterrupt:
                stop_workers(processes, timeout_s=30)


def _exit_on_signal(signum: int, _frame: Any) -> None:
    raise SystemExit(128 + signum)


def worker(
    db: DbOption = None,
    concurrency: Annotated[int, typer.Option(help="worker processes", min=1)] = 1,
) -> None:
    """Run worker processes against a database (anywhere that reaches it)."""
    from app.store.errors import StoreError
    from workers.pool import run_pool

    settings = _settings(db)
    _prepare_database(settings)
    try:
        run_pool(settings, concurrency)
    except StoreError as exc:
        raise _fail(str(exc)) from exc


db_app = typer.Typer(help="Database schema.", no_args_is_help=True)


@db_app.command("upgrade")
def db_upgrade(db: DbOption = None) -> None:
    """Bring the database schema to the current revision."""
    from app.store import migrate

    settings = _settings(db)
    migrate.upgrade(settings.database_url)
    console.print(f"database schema at revision {migrate.head_revision()}")


@db_app.command("current")
def db_current(db: DbOption = None) -> None:
    """Print the database's schema revision and the one this code expects."""
    from app.store import migrate
    from app.store.db import make_engine

    engine = make_engine(_settings(db).database_url)
    try:
        console.print(
            f"current {migrate.current_revision(engine)}, expected {migrate.head_revision()}"
        )
    finally:
        engine.dispose()


sweep_app = typer.Typer(
    help="Submit sweeps to a running service and read their results.", no_args_is_help=True
)


@contextmanager
def _client(server: str, token: str | None) -> Iterator[httpx2.Client]:
    """A client for the service; a service that cannot be reached is an error that says so,
    not a traceback."""
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    base = server.rstrip("/")
    try:
        with httpx2.Client(base_url=base, headers=headers, timeout=30) as client:
            yield client
    except httpx2.TransportError as exc:
        raise _fail(
            f"cannot reach the service at {base} ({type(exc).__name__}: {exc}); start it with "
            "`./run serve`, or give its URL with --server or SCISSORLIFT_SERVER"
        ) from exc


def _checked(response: httpx2.Response) -> Any:
    if response.status_code >= 400:
        try:
            detail = response.json().get("detail")
        except ValueError:
            detail = response.text
        if isinstance(detail, list):
            detail = "; ".join(str(d.get("msg", d)) for d in detail)
        # a refused request (bad input, unknown id, conflict) exits 2 like every command's bad
        # input; a fault of the service exits 1
        raise _fail(f"{response.status_code}: {detail}", 2 if response.status_code < 500 else 1)
    return response.json() if "json" in response.headers.get("content-type", "") else response.text


@sweep_app.command("submit")
def sweep_submit(
    file: Annotated[Path, typer.Argument(exists=True, dir_okay=False, help="sweep or batch JSON")],
    server: ServerOption = DEFAULT_SERVER,
    token: TokenOption = None,
    wait: Annotated[bool, typer.Option("--wait", help="show progress until done")] = False,
) -> None:
    """Submit a sweep ({"scenario", "stiffness_ratios", "options"}) or a batch ({"sweeps"})."""
    try:
        body = json.loads(file.read_text())
    except json.JSONDecodeError as exc:
        raise _fail(f"{file}: not valid JSON ({exc})", 2) from exc
    with _client(server, token) as client:
        if isinstance(body, dict) and "sweeps" in body:
            sweeps = _checked(client.post("/api/batches", json=body))["sweeps"]
        else:
            sweeps = [_checked(client.post("/api/sweeps", json=body))]
        for sweep in sweeps:
            console.print(
                f"sweep {sweep['id']}: {sweep['status']}, {sweep['progress']['total']} point(s)"
            )
        if wait:
            _wait(client, [s["id"] for s in sweeps])


def _wait(client: httpx2.Client, sweep_ids: list[int], poll_s: float = 1.0) -> None:
    columns = (
        TextColumn("sweep {task.fields[sweep_id]}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
    )
    final = {"done", "failed", "cancelled"}
    with Progress(*columns, console=console) as bar:
        tasks = {i: bar.add_task("", total=None, sweep_id=i, status="queued") for i in sweep_ids}
        pending = set(sweep_ids)
        while pending:
            for sweep_id in sorted(pending):
                sweep = _checked(client.get(f"/api/sweeps/{sweep_id}"))
                p = sweep["progress"]
                bar.update(
                    tasks[sweep_id],
                    total=p["total"],
                    status=sweep["status"],
                    completed=p["done"] + p["failed"] + p["cancelled"],
                )
                if sweep["status"] in final:
                    pending.discard(sweep_id)
            if pending:
                time.sleep(poll_s)
    statuses = [_checked(client.get(f"/api/sweeps/{i}"))["status"] for i in sweep_ids]
    if any(s != "done" for s in statuses):
        raise typer.Exit(1)


@sweep_app.command("chapter4")
def sweep_chapter4(
    server: ServerOption = DEFAULT_SERVER,
    token: TokenOption = None,
    resolution: Annotated[
        str | None, typer.Option(help="search resolution: coarse, normal (default) or fine")
    ] = None,
    wait: Annotated[bool, typer.Option("--wait", help="show progress until done")] = False,
    show: Annotated[
        bool, typer.Option("--show", help="only print what is stored; queue nothing")
    ] = False,
) -> None:
    """Queue the thesis's Chapter 4: the seven readings (tilt, lateral ramp and held step, curb,
    pothole, fall arrest at 1.83 and 3.35 m) at SR 0.2-10, as the dashboard's Chapter 4 page does;
    with --wait, print each reading beside the thesis's values when done (--show: print now)."""
    params = {"resolution": resolution} if resolution else {}
    with _client(server, token) as client:
        if show:
            _chapter4_table(_checked(client.get("/api/chapter4", params=params)))
            return
        preset = _checked(client.get("/api/chapter4", params=params))["batch"]
        created = _checked(client.post("/api/batches", json=preset))
        ids = [s["id"] for s in created["sweeps"]]
        console.print(f"batch {created['id']}: sweeps {', '.join(str(i) for i in ids)} queued")
        if not wait:
            return
        try:
            _wait(client, ids)
        finally:
            _chapter4_table(_checked(client.get("/api/chapter4")))


def _chapter4_table(chapter: dict[str, Any]) -> None:
    ratios = chapter["stiffness_ratios"]
    table = Table("reading", "unit", *(f"SR {r:g}" for r in ratios), "sweep", title="Chapter 4")
    for reading in chapter["readings"]:
        at = {p["stiffness_ratio"]: p for p in reading["points"]}

        def shown(ratio: float, at: dict[float, Any] = at) -> str:
            point = at.get(ratio)
            if point is None:
                return "–"
            if point["thesis"] is None:
                return f"{point['threshold']:.4g}"
            ours, theirs, off = point["threshold"], point["thesis"], point["vs_thesis_pct"]
            return f"{ours:.4g} ({theirs:g}, {off:+.1f} %)"

        table.add_row(
            reading["label"],
            reading["unit"] or "–",
            *(shown(r) for r in ratios),
            str(reading["sweep_id"] or "–"),
        )
    console.print(table)


@sweep_app.command("status")
def sweep_status(
    sweep_id: Annotated[int, typer.Argument(help="sweep id")],
    server: ServerOption = DEFAULT_SERVER,
) -> None:
    """Print a sweep's status and progress."""
    with _client(server, None) as client:
        sweep = _checked(client.get(f"/api/sweeps/{sweep_id}"))
    p = sweep["progress"]
    console.print(
        f"sweep {sweep['id']} ({sweep['kind']} {sweep['scenario']}): {sweep['status']}; "
        f"{p['done']}/{p['total']} done, {p['failed']} failed, {p['running']} running"
    )


@sweep_app.command("list")
def sweep_list(
    server: ServerOption = DEFAULT_SERVER,
    limit: Annotated[int, typer.Option(help="how many, newest first", min=1, max=1000)] = 20,
) -> None:
    """List the newest sweeps with their scenario, ratios, options and progress."""
    with _client(server, None) as client:
        sweeps = _checked(client.get("/api/sweeps", params={"limit": limit}))
    table = Table("id", "kind", "scenario", "ratios", "options", "status", "done", title="sweeps")
    for sweep in sweeps:
        p = sweep["progress"]
        ratios = sweep["stiffness_ratios"]
        shown = ", ".join(f"{r:g}" for r in ratios[:6]) + (" ..." if len(ratios) > 6 else "")
        options = ", ".join(f"{k} {v}" for k, v in sorted(sweep["options"].items()))
        table.add_row(
            str(sweep["id"]),
            sweep["kind"],
            sweep["scenario"],
            shown,
            options or "defaults",
            sweep["status"],
            f"{p['done']}/{p['total']}",
        )
    console.print(table)


@sweep_app.command("cancel")
def sweep_cancel(
    sweep_id: Annotated[int, typer.Argument(help="sweep id")],
    server: ServerOption = DEFAULT_SERVER,
    token: TokenOption = None,
) -> None:
    """Cancel a sweep's queued points; running points finish and are kept."""
    with _client(server, token) as client:
        sweep = _checked(client.post(f"/api/sweeps/{sweep_id}/cancel"))
    p = sweep["progress"]
    console.print(
        f"sweep {sweep_id}: {sweep['status']}; {p['cancelled']} cancelled, "
        f"{p['running']} still running, {p['done']} done"
    )


@sweep_app.command("delete")
def sweep_delete(
    sweep_id: Annotated[int, typer.Argument(help="sweep id")],
    server: ServerOption = DEFAULT_SERVER,
    token: TokenOption = None,
    yes: Annotated[bool, typer.Option("--yes", help="do not ask")] = False,
) -> None:
    """Delete a sweep, its points and the results no other sweep uses."""
    if not yes:
        typer.confirm(f"delete sweep {sweep_id} and its results?", abort=True)
    with _client(server, token) as client:
        _checked(client.delete(f"/api/sweeps/{sweep_id}"))
    console.print(f"sweep {sweep_id} deleted")


@sweep_app.command("results")
def sweep_results(
    sweep_id: Annotated[int, typer.Argument(help="sweep id")],
    server: ServerOption = DEFAULT_SERVER,
    as_csv: Annotated[bool, typer.Option("--csv", help="print CSV instead of a table")] = False,
) -> None:
    """Print a sweep's results as a table (or CSV with --csv)."""
    with _client(server, None) as client:
        if as_csv:
            sys.stdout.write(
                _checked(client.get(f"/api/sweeps/{sweep_id}/results", params={"format": "csv"}))
            )
            return
        sweep = _checked(client.get(f"/api/sweeps/{sweep_id}"))
        rows = _checked(client.get(f"/api/sweeps/{sweep_id}/results"))
    if sweep["kind"] == "response":  # a response run's outcome is its metrics, not a threshold
        columns = ["stiffness_ratio", *RESPONSE_COLUMNS, "success"]
        values = [
            [row["stiffness_ratio"], *((row["metrics"] or {}).get(m) for m in RESPONSE_COLUMNS),
             row["success"]]
            for row in rows
        ]  # fmt: skip
    else:
        columns = [
            "stiffness_ratio", "threshold", "unit", "iso16368_rigid", "simulations", "success"
        ]  # fmt: skip
        values = [[row[k] for k in columns] for row in rows]
    table = Table(title=f"sweep {sweep_id} ({sweep['kind']} {sweep['scenario']})")
    for column in columns:  # a narrow terminal folds a name (which carries the unit), not cuts it
        table.add_column(column, overflow="fold")
    for cells in values:
        table.add_row(*(_cell(v) for v in cells))
    console.print(table)


# what a response run's row shows (each carries its unit in its name); the rest is in --csv
RESPONSE_COLUMNS = [
    "pitch_frequency_hz",
    "log_decrement",
    "lateral_frequency_hz",
    "vertical_frequency_hz",
]


def _cell(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def register(app: typer.Typer) -> None:
    """Add serve, worker, db and sweep to the `scissorlift` command."""
    app.command("serve")(serve)
    app.command("worker")(worker)
    app.add_typer(db_app, name="db")
    app.add_typer(sweep_app, name="sweep")


def main() -> None:
    """`python -m cli.service ...`: the service commands on their own."""
    app = typer.Typer(no_args_is_help=True, add_completion=False)
    register(app)
    app()


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    main()
