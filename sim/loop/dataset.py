"""Measured data in: format `scissorlift.measured` version 1 (docs/loop.md describes it).

A dataset is a JSON metadata file beside one CSV file of channels:

    {"format": "scissorlift.measured", "format_version": 1, "kind": "accelerometer",
     "title": ..., "source": ..., "conditions": {...}, "sensor": {...},
     "channels": {"file": "accel.csv"}}

The CSV's header names the columns; every name ends in its unit (`t_s`, `accel_x_m_per_s2`,
`z_m`, `wheel_fl_N`). Kinds: accelerometer, cg_table, modal_summary, wheel_loads, force_history.
`parse_dataset` checks everything (format, kind, conditions, units, NaN, ranges, monotonic time,
gaps, sample rate, length and size limits) and raises `DatasetError` naming the field and, for a
value, the file, row and column.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sim.limits import InputError, Range

FORMAT = "scissorlift.measured"
FORMAT_VERSION = 1
MAX_META_BYTES = 64_000
MAX_CSV_BYTES = 20_000_000
MAX_ROWS = 500_000
MIN_TIMESERIES_ROWS = 64
SAMPLE_RATE_HZ = Range(20.0, 20_000.0, "Hz")
ANTI_ALIAS_HZ = Range(0.0, 10_000.0, "Hz")  # the sensor's anti-alias (causal Butterworth) cutoff
GAP_FACTOR = 1.5  # a step longer than 1.5 nominal steps is a gap
RATE_TOLERANCE = 0.01  # median step within 1% of 1/sample_rate_hz

UNIT_SUFFIXES = ("_m_per_s2", "_m_per_s", "_s", "_m", "_N", "_hz", "_kg", "_rad", "_deg", "_1")
COLUMN_RANGES = {  # by unit suffix: physically possible values for this machine's tests
    "_m_per_s2": Range(-500.0, 500.0, "m/s^2"),
    "_m": Range(-20.0, 20.0, "m"),
    "_N": Range(-1e6, 1e6, "N"),
    "_hz": Range(0.0, 1000.0, "Hz"),
    "_1": Range(-10.0, 10.0),
    "_s": Range(-1e5, 1e5, "s"),
}
TEXT_COLUMNS = {"mode"}  # modal summaries name their mode

KINDS: dict[str, dict[str, Any]] = {
    "accelerometer": {
        "columns": ("t_s", "accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2"),
        "timeseries": True,
        "conditions": {"test": ("curb", "pothole", "free_decay"), "speed_m_per_s": Range(0, 2.5)},
        "sensor": True,
    },
    "cg_table": {
        "columns": ("platform_height_m", "x_m", "y_m", "z_m"),
        "timeseries": False,
        "conditions": {"loads_on": (True, False)},
    },
    "modal_summary": {
        "columns": ("mode", "frequency_hz", "log_decrement_1"),
        "timeseries": False,
        "conditions": {},
    },
    "wheel_loads": {
        "columns": ("platform_height_m", "wheel_fl_N", "wheel_fr_N", "wheel_rl_N", "wheel_rr_N"),
        "timeseries": False,
        "conditions": {"loads_on": (True, False)},
    },
    "force_history": {
        "columns": ("t_s", "force_N"),
        "timeseries": True,
        "conditions": {},
    },
}
PLATFORM_HEIGHT_M = Range(0.5, 10.0, "m")


class DatasetError(InputError):
    """A dataset that breaks the format: `field` says where (file:row:column or a JSON path)."""

    def __init__(self, where: str, problem: str):
        self.field = where
        self.value = None
        self.allowed = problem
        ValueError.__init__(self, f"{where}: {problem}")


@dataclass
class Dataset:
    meta: dict[str, Any]
    columns: dict[str, np.ndarray]
    text_columns: dict[str, list[str]] = field(default_factory=dict)
    path: Path | None = None

    @property
    def kind(self) -> str:
        return str(self.meta["kind"])

    @property
    def conditions(self) -> dict[str, Any]:
        return dict(self.meta.get("conditions") or {})

    @property
    def name(self) -> str:
        return str(self.meta.get("title") or (self.path.stem if self.path else "dataset"))


def _unit_of(column: str) -> str | None:
    for suffix in UNIT_SUFFIXES:
        if column.endswith(suffix):
            return suffix
    return None


def _check_meta(meta: Any) -> dict[str, Any]:
    if not isinstance(meta, dict):
        raise DatasetError("metadata", "must be a JSON object")
    if meta.get("format") != FORMAT:
        raise DatasetError("format", f"must be {FORMAT!r}, got {meta.get('format')!r}")
    if meta.get("format_version") != FORMAT_VERSION:
        raise DatasetError(
            "format_version", f"must be {FORMAT_VERSION}, got {meta.get('format_version')!r}"
        )
    kind = meta.get("kind")
    if kind not in KINDS:
        raise DatasetError("kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    channels = meta.get("channels")
    if not isinstance(channels, dict) or not isinstance(channels.get("file"), str):
        raise DatasetError("channels.file", "must name the CSV file beside the metadata")
    if "/" in channels["file"] or "\\" in channels["file"] or channels["file"].startswith("."):
        raise DatasetError("channels.file", "must be a plain file name in the same directory")
    conditions = meta.get("conditions")
    if not isinstance(conditions, dict):
        raise DatasetError("conditions", "must be an object with the test's conditions")
    for key, allowed in KINDS[kind]["conditions"].items():
        if key not in conditions:
            raise DatasetError(f"conditions.{key}", "is required")
        value = conditions[key]
        if isinstance(allowed, Range):
            if not isinstance(value, int | float) or not allowed.low <= value <= allowed.high:
                raise DatasetError(f"conditions.{key}", f"must be in {allowed.describe()}")
        elif value not in allowed:
            raise DatasetError(f"conditions.{key}", f"must be one of {list(allowed)}")
    if "platform_height_m" in conditions:
        h = conditions["platform_height_m"]
        if (
            not isinstance(h, int | float)
            or not PLATFORM_HEIGHT_M.low <= h <= PLATFORM_HEIGHT_M.high
        ):
            raise DatasetError(
                "conditions.platform_height_m", f"must be in {PLATFORM_HEIGHT_M.describe()}"
            )
    if KINDS[kind].get("sensor"):
        _check_sensor(meta.get("sensor"))
    return meta


def _check_sensor(sensor: Any) -> None:
    if not isinstance(sensor, dict):
        raise DatasetError("sensor", "must give location_on_platform_m, orientation_rpy_deg, ...")
    for key in ("location_on_platform_m", "orientation_rpy_deg"):
        v = sensor.get(key)
        if (
            not isinstance(v, list)
            or len(v) != 3
            or not all(isinstance(x, int | float) and math.isfinite(x) for x in v)
        ):
            raise DatasetError(f"sensor.{key}", "must be a list of 3 finite numbers")
    if any(abs(x) > 3.0 for x in sensor["location_on_platform_m"]):
        raise DatasetError("sensor.location_on_platform_m", "must be within 3 m of the deck centre")
    if any(abs(x) > 180.0 for x in sensor["orientation_rpy_deg"]):
        raise DatasetError("sensor.orientation_rpy_deg", "must be in -180..180 deg")
    rate = sensor.get("sample_rate_hz")
    if not isinstance(rate, int | float) or not SAMPLE_RATE_HZ.low <= rate <= SAMPLE_RATE_HZ.high:
        raise DatasetError("sensor.sample_rate_hz", f"must be in {SAMPLE_RATE_HZ.describe()}")
    aa = sensor.get("anti_alias_hz")
    if aa is not None and (
        not isinstance(aa, int | float) or not 0.0 < aa <= ANTI_ALIAS_HZ.high or aa > rate
    ):
        raise DatasetError(
            "sensor.anti_alias_hz",
            f"must be a cutoff in 0..{ANTI_ALIAS_HZ.high:g} Hz and at most sample_rate_hz",
        )
    order = sensor.get("anti_alias_order", 4)
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 8:
        raise DatasetError(
            "sensor.anti_alias_order", "must be an integer 1..8 (a causal Butterworth filter)"
        )
    if sensor.get("axes", "platform") != "platform":
        raise DatasetError(
            "sensor.axes", "must be 'platform' (x forward, y left, z up on the platform)"
        )


def parse_dataset(meta_text: str, csv_text: str, path: Path | None = None) -> Dataset:
    """Check and load a dataset from its metadata text and its CSV text."""
    if len(meta_text.encode()) > MAX_META_BYTES:
        raise DatasetError("metadata", f"is larger than {MAX_META_BYTES} bytes")
    try:
        meta = json.loads(meta_text)
    except json.JSONDecodeError as exc:
        raise DatasetError("metadata", f"is not JSON ({exc.msg} at line {exc.lineno})") from exc
    meta = _check_meta(meta)
    spec = KINDS[meta["kind"]]
    fname = meta["channels"]["file"]
    if len(csv_text.encode()) > MAX_CSV_BYTES:
        raise DatasetError(fname, f"is larger than {MAX_CSV_BYTES} bytes")
    lines = [ln for ln in csv_text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        raise DatasetError(fname, "has no header row")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    header = [h.strip() for h in next(reader)]
    if len(set(header)) != len(header):
        raise DatasetError(f"{fname}:header", "repeats a column name")
    for required in spec["columns"]:
        if required not in header:
            raise DatasetError(f"{fname}:header", f"lacks the required column {required!r}")
    for name in header:
        if name not in TEXT_COLUMNS and _unit_of(name) is None:
            raise DatasetError(
                f"{fname}:header",
                f"column {name!r} has no unit suffix (one of {', '.join(UNIT_SUFFIXES)})",
            )
    rows = list(reader)
    if len(rows) > MAX_ROWS:
        raise DatasetError(fname, f"has {len(rows)} rows, more than {MAX_ROWS}")
    minimum = MIN_TIMESERIES_ROWS if spec["timeseries"] else 1
    if len(rows) < minimum:
        raise DatasetError(fname, f"has {len(rows)} rows, fewer than {minimum}")
    numeric = {h: np.empty(len(rows)) for h in header if h not in TEXT_COLUMNS}
    text: dict[str, list[str]] = {h: [] for h in header if h in TEXT_COLUMNS}
    for i, row in enumerate(rows):
        rowno = i + 2  # 1-based, after the header
        if len(row) != len(header):
            raise DatasetError(
                f"{fname}:row {rowno}", f"has {len(row)} fields, the header {len(header)}"
            )
        for name, cell in zip(header, row, strict=True):
            if name in text:
                text[name].append(cell.strip())
                continue
            if cell.strip() == "" and not spec["timeseries"] and name != spec["columns"][0]:
                numeric[name][i] = math.nan  # a table may leave a value unreported
                continue
            try:
                value = float(cell)
            except ValueError:
                raise DatasetError(
                    f"{fname}:row {rowno}:{name}", f"{cell!r} is not a number"
                ) from None
            if not math.isfinite(value):
                raise DatasetError(f"{fname}:row {rowno}:{name}", f"{cell.strip()} (not finite)")
            allowed = COLUMN_RANGES.get(_unit_of(name) or "")
            if allowed is not None and not allowed.low <= value <= allowed.high:
                raise DatasetError(
                    f"{fname}:row {rowno}:{name}", f"{value:g} outside {allowed.describe()}"
                )
            numeric[name][i] = value
    if spec["timeseries"]:
        _check_time(fname, numeric["t_s"], meta)
    if "platform_height_m" in numeric:
        h = numeric["platform_height_m"]
        bad = np.where((h < PLATFORM_HEIGHT_M.low) | (h > PLATFORM_HEIGHT_M.high))[0]
        if len(bad):
            raise DatasetError(
                f"{fname}:row {bad[0] + 2}:platform_height_m",
                f"{h[bad[0]]:g} outside {PLATFORM_HEIGHT_M.describe()}",
            )
    return Dataset(meta, numeric, text, path)


def _check_time(fname: str, t: np.ndarray, meta: dict[str, Any]) -> None:
    dt = np.diff(t)
    bad = np.where(dt <= 0)[0]
    if len(bad):
        i = int(bad[0])
        raise DatasetError(
            f"{fname}:row {i + 3}:t_s", f"time does not increase ({t[i]:g} then {t[i + 1]:g})"
        )
    nominal = float(np.median(dt))
    rate = (meta.get("sensor") or {}).get("sample_rate_hz")
    if rate is not None and abs(nominal * rate - 1.0) > RATE_TOLERANCE:
        raise DatasetError(
            "sensor.sample_rate_hz",
            f"says {rate:g} Hz but the median time step is {nominal:g} s ({1 / nominal:.4g} Hz)",
        )
    gaps = np.where(dt > GAP_FACTOR * nominal)[0]
    if len(gaps):
        i = int(gaps[0])
        raise DatasetError(
            f"{fname}:row {i + 3}:t_s",
            f"gap of {dt[i]:.4g} s after t={t[i]:g} s (nominal step {nominal:.4g} s)",
        )


def load_dataset(path: str | Path) -> Dataset:
    """Load the dataset whose metadata JSON is at `path` (its CSV sits beside it)."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(str(path), "no such metadata file")
    if path.stat().st_size > MAX_META_BYTES:
        raise DatasetError(str(path), f"is larger than {MAX_META_BYTES} bytes")
    meta_text = path.read_text()
    try:
        fname = json.loads(meta_text)["channels"]["file"]
    except (json.JSONDecodeError, KeyError, TypeError):
        return parse_dataset(meta_text, "", path)  # parse_dataset names the problem
    csv_path = path.parent / str(fname)
    if not csv_path.is_file():
        raise DatasetError("channels.file", f"{csv_path} does not exist")
    if csv_path.stat().st_size > MAX_CSV_BYTES:
        raise DatasetError(str(fname), f"is larger than {MAX_CSV_BYTES} bytes")
    return parse_dataset(meta_text, csv_path.read_text(), path)


def write_dataset(
    directory: str | Path,
    stem: str,
    meta: dict[str, Any],
    columns: dict[str, np.ndarray | list[Any]],
    digits: int = 7,
) -> Path:
    """Write `stem`.json and `stem`.csv into `directory`; return the metadata path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        **meta,
        "channels": {"file": f"{stem}.csv"},
    }
    names = list(columns)
    n = len(next(iter(columns.values())))
    with (directory / f"{stem}.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        for i in range(n):
            writer.writerow(
                [
                    c[i]
                    if isinstance(c[i], str)
                    else (f"{float(c[i]):.{digits}g}" if math.isfinite(float(c[i])) else "")
                    for c in (columns[name] for name in names)
                ]
            )
    meta_path = directory / f"{stem}.json"
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    parse_dataset(meta_path.read_text(), (directory / f"{stem}.csv").read_text(), meta_path)
    return meta_path
