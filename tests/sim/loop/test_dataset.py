"""The measured-data format: the examples load, and every kind of bad input is named precisely."""

from __future__ import annotations

import csv
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from sim.limits import InputError
from sim.loop.dataset import DatasetError, load_dataset, parse_dataset, write_dataset

MEASURED = Path(str(resources.files("sim").joinpath("data", "measured")))


_SENSOR = {
    "location_on_platform_m": [0, 0, 0],
    "orientation_rpy_deg": [0, 0, 0],
    "sample_rate_hz": 200,
}


def accel_meta(**over):
    meta = {
        "format": "scissorlift.measured",
        "format_version": 1,
        "kind": "accelerometer",
        "conditions": {"test": "curb", "speed_m_per_s": 0.29, "platform_height_m": 5.8},
        "sensor": {
            "location_on_platform_m": [0, 0, 0],
            "orientation_rpy_deg": [0, 0, 0],
            "sample_rate_hz": 200,
        },
        "channels": {"file": "a.csv"},
    }
    meta.update(over)
    return meta


def accel_csv(n=100, fs=200.0, edit=None):
    rows = [["t_s", "accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2"]]
    for i in range(n):
        rows.append([f"{i / fs:.6f}", "0.1", "0.0", "9.81"])
    if edit:
        edit(rows)
    return "\n".join(",".join(r) for r in rows) + "\n"


def test_table6_example_is_the_thesis_measurement():
    ds = load_dataset(MEASURED / "table6_cg.json")
    assert ds.kind == "cg_table" and ds.conditions["loads_on"] is False
    text = resources.files("sim").joinpath("data", "cg_measured.csv").read_text()
    rows = list(csv.DictReader(ln for ln in text.splitlines() if not ln.startswith("#")))
    np.testing.assert_allclose(ds.columns["z_m"], [float(r["measured_z_m"]) for r in rows])
    np.testing.assert_allclose(ds.columns["x_m"], [float(r["measured_x_m"]) for r in rows])
    np.testing.assert_allclose(
        ds.columns["platform_height_m"], [float(r["platform_height_m"]) for r in rows]
    )


def test_modal_example_keeps_unreported_values_as_nan():
    ds = load_dataset(MEASURED / "thesis_modal.json")
    modes = ds.text_columns["mode"]
    i = modes.index("curb_pitch")
    assert ds.columns["log_decrement_1"][i] == pytest.approx(0.24)
    assert ds.columns["thesis_model_log_decrement_1"][i] == pytest.approx(0.36)
    assert math.isnan(ds.columns["log_decrement_1"][modes.index("curb_vertical")])


def test_write_then_load_round_trips(tmp_path):
    t = np.arange(128) / 200.0
    cols = {"t_s": t, **{f"accel_{a}_m_per_s2": np.sin(t) for a in "xyz"}}
    meta = {k: v for k, v in accel_meta().items() if k not in ("format", "format_version")}
    path = write_dataset(tmp_path, "rec", meta, cols)
    ds = load_dataset(path)
    np.testing.assert_allclose(ds.columns["accel_x_m_per_s2"], np.sin(t), atol=1e-6)


def _set(rows, r, c, v):  # rows[r] is line r + 1 of the file (the header is line 1)
    rows[r][c] = v


BAD = [
    ("nan", accel_meta(), accel_csv(edit=lambda r: _set(r, 57, 1, "nan")), "a.csv:row 58:accel_x"),
    ("text", accel_meta(), accel_csv(edit=lambda r: _set(r, 9, 3, "abc")), "a.csv:row 10:accel_z"),
    ("range", accel_meta(), accel_csv(edit=lambda r: _set(r, 5, 1, "900")), "row 6:accel_x"),
    (
        "time goes back",
        accel_meta(),
        accel_csv(edit=lambda r: _set(r, 30, 0, "0.1")),
        "row 31:t_s",
    ),
    ("gap", accel_meta(), accel_csv(edit=lambda r: r.pop(40)), "gap of"),
    ("rate", accel_meta(), accel_csv(fs=100.0), "sensor.sample_rate_hz"),
    ("short", accel_meta(), accel_csv(n=20), "fewer than 64"),
    (
        "no unit",
        accel_meta(),
        accel_csv().replace("accel_y_m_per_s2", "accel_y"),
        "lacks the required column 'accel_y_m_per_s2'",
    ),
    ("version", accel_meta(format_version=2), accel_csv(), "format_version"),
    ("kind", accel_meta(kind="video"), accel_csv(), "kind"),
    ("test", accel_meta(conditions={"test": "ramp", "speed_m_per_s": 0.29}), accel_csv(), "test"),
    ("speed", accel_meta(conditions={"test": "curb", "speed_m_per_s": 9}), accel_csv(), "speed"),
    ("sensor", accel_meta(sensor={"sample_rate_hz": 200}), accel_csv(), "sensor.location"),
    (
        "anti-alias above the rate",
        accel_meta(sensor={**_SENSOR, "anti_alias_hz": 500}),
        accel_csv(),
        "sensor.anti_alias_hz",
    ),
    (
        "anti-alias order",
        accel_meta(sensor={**_SENSOR, "anti_alias_hz": 80, "anti_alias_order": 2.5}),
        accel_csv(),
        "sensor.anti_alias_order",
    ),
    ("path", accel_meta(channels={"file": "../etc/passwd"}), accel_csv(), "channels.file"),
    ("fields", accel_meta(), accel_csv(edit=lambda r: r[12].append("1")), "row 13"),
]


@pytest.mark.parametrize("name,meta,text,where", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_rejected_saying_what_and_where(name, meta, text, where):
    with pytest.raises(DatasetError) as err:
        parse_dataset(json.dumps(meta), text)
    assert where in str(err.value)
    assert isinstance(err.value, InputError)  # the API and CLI map it like any bad input


def test_extra_column_needs_a_unit_suffix():
    text = accel_csv().splitlines()
    text = [text[0] + ",temperature"] + [ln + ",20" for ln in text[1:]]
    with pytest.raises(DatasetError, match="'temperature' has no unit suffix"):
        parse_dataset(json.dumps(accel_meta()), "\n".join(text))


def test_a_good_record_loads():
    ds = parse_dataset(json.dumps(accel_meta()), accel_csv())
    assert len(ds.columns["t_s"]) == 100 and ds.columns["accel_z_m_per_s2"][0] == 9.81


def test_size_limits(tmp_path):
    big = "x" * 70_000
    with pytest.raises(DatasetError, match="larger than"):
        parse_dataset(json.dumps(accel_meta(title=big)), accel_csv())
