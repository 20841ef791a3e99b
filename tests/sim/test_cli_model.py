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


def test_modes_json_lists_the_lowest_roll_and_pitch_with_provenance():
    out = run("modes", "--ratio", "1", "--count", "4", "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert len(doc["modes"]) == 4
    frequencies = [m["frequency_hz"] for m in doc["modes"]]
    assert frequencies == sorted(frequencies)
    assert [m["kind"] for m in doc["modes"][:2]] == ["roll", "pitch"]
    assert 0.7 < frequencies[0] < 0.9 and 1.0 < frequencies[1] < 1.2  # tests/sim/test_modes.py
    assert doc["residual_force_N"] < 50.0
    assert doc["provenance"]["params"]["stiffness_ratio"] == 1.0
    assert {"params_hash", "time_step_s", "engine", "code_version"} <= set(doc["provenance"])


@pytest.mark.parametrize(
    ("args", "field", "allowed"),
    [(["--ratio", "30"], "ratio", "0.05..20"), (["--count", "13"], "count", "1..12")],
)
def test_modes_rejects_bad_input_naming_the_field(args, field, allowed):
    out = run("modes", *args)
    assert out.returncode == 2
    assert f"{field}=" in out.stdout + out.stderr and allowed in out.stdout + out.stderr


def test_reproduce_puts_the_thesis_and_our_deviation_from_it_beside_each_threshold():
    """`reproduce` (issue 3's interface) on a quick subset: the JSON rows carry the thesis's value
    where it gives one, and the table prints our deviation from it."""
    args = ("reproduce", "--ratios", "0.5,1", "--scenarios", "tilt", "--resolution", "coarse")
    out = run(*args, "--json")
    assert out.returncode == 0, out.stderr
    rows = {r["stiffness_ratio"]: r for r in json.loads(out.stdout)["rows"]}
    assert rows[1.0]["thesis"] == 7.21 and rows[0.5]["thesis"] is None  # thesis gives 0.2, 1, 10
    assert rows[0.5]["threshold"] < rows[1.0]["threshold"] < rows[1.0]["iso16368_rigid"]
    table = run(*args)
    assert table.returncode == 0, table.stderr
    deviation = 100 * (rows[1.0]["threshold"] / 7.21 - 1)
    line = next(ln for ln in table.stdout.splitlines() if "7.21 deg" in ln)
    assert f"{deviation:+.1f} %" in line, table.stdout


def test_threshold_refuses_push_outside_the_lateral_scenario():
    out = run("threshold", "tilt", "--push", "step", "--json")
    assert out.returncode == 2 and "push='step'" in out.stdout + out.stderr
    assert "only with scenario lateral" in out.stdout + out.stderr
    bad = run("threshold", "lateral", "--push", "shove", "--resolution", "coarse", "--json")
    assert bad.returncode == 2 and "one of ramp, step" in bad.stdout + bad.stderr
