"""The CLI interface later checks call: `scissorlift cg|response ... --json`."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

EXE = [sys.executable, "-m", "cli.main"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*EXE, *args], capture_output=True, text=True, timeout=600)


def test_cg_json_one_object_per_height():
    out = run("cg", "--height", "0.998", "--height", "3.052", "--unloaded", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)  # stdout is pure JSON
    assert [set(r) >= {"platform_height_m", "x_m", "y_m", "z_m"} for r in rows] == [True, True]
    assert rows[1]["z_m"] == pytest.approx(1.059, abs=4e-3)
    assert rows[0]["z_m"] < rows[1]["z_m"]


def test_cg_rejects_height_out_of_range_naming_the_field():
    out = run("cg", "--height", "7", "--json")
    assert out.returncode == 2
    assert "height" in out.stdout + out.stderr and "0.99..5.8 m" in out.stdout + out.stderr


@pytest.mark.slow
def test_response_json_and_csv(tmp_path: Path):
    target = tmp_path / "curb.csv"
    out = run(
        "response",
        "curb",
        "--speed",
        "0.29",
        "--ratio",
        "1",
        "--duration",
        "4",
        "--json",
        "--csv",
        str(target),
    )
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    for key in (
        "pitch_frequency_hz",
        "log_decrement",
        "lateral_frequency_hz",
        "vertical_frequency_hz",
    ):
        assert key in doc["metrics"]
    assert {"params_hash", "time_step_s", "engine", "code_version"} <= set(doc["provenance"])
    with target.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t_s", "accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2"]
    assert len(rows) > 700


def test_a_command_prints_nothing_but_its_output():
    """pybullet's banner ("pybullet build time: ...") and its connect message stay off the
    terminal: a script reading stdout gets the JSON, and stderr carries only real messages."""
    out = run("cg", "--height", "0.998", "--unloaded", "--json")
    assert out.returncode == 0
    assert out.stderr == ""
    json.loads(out.stdout)
