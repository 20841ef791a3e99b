"""Fall-arrest force histories: calibrated on the public peak, rebuildable, and checked on input."""

from __future__ import annotations

import numpy as np
import pytest

from sim.limits import InputError
from sim.scenarios import lanyard


def test_calibration_reproduces_the_public_peak_force() -> None:
    rows = lanyard.force_history(lanyard.CALIBRATION_DROP_M)
    assert rows[:, 1].max() == pytest.approx(lanyard.CALIBRATION_PEAK_N, rel=1e-3)


def test_undamped_limit_matches_the_closed_form_peak() -> None:
    m, g, h, k = lanyard.MANIKIN_MASS_KG, lanyard.GRAVITY, 1.83, 8.0e4
    damping, lanyard.DAMPING_RATIO = lanyard.DAMPING_RATIO, 0.0
    try:
        peak = lanyard._simulate(k, h, 0.5)[:, 1].max()
    finally:
        lanyard.DAMPING_RATIO = damping
    assert peak == pytest.approx(m * g * (1 + np.sqrt(1 + 2 * k * h / (m * g))), rel=2e-3)


def test_higher_drop_pulls_harder_and_the_manikin_ends_hanging() -> None:
    low, high = (lanyard.force_history(h) for h in (1.83, 3.35))
    assert high[:, 1].max() > 1.2 * low[:, 1].max()
    for rows in (low, high):
        tail = rows[rows[:, 0] > rows[-1, 0] - 0.3, 1]
        assert tail.mean() == pytest.approx(lanyard.MANIKIN_MASS_KG * lanyard.GRAVITY, rel=0.05)


@pytest.mark.parametrize("drop", [1.83, 3.35])
def test_shipped_histories_are_rebuilt_by_the_documented_model(drop: float) -> None:
    shipped = lanyard.shipped_history(drop)
    rebuilt = lanyard.force_history(drop)
    assert shipped.shape == rebuilt.shape
    assert np.allclose(shipped, rebuilt, atol=0.01)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("time_s,force_N\n0,0\n0,10\n", "force_csv row 3 time_s"),
        ("time_s,force_N\n0,0\n0.1,2e5\n", "force_csv row 3 force_N"),
        ("time_s,force_N\n0,0\n0.1,abc\n", "force_csv row 3"),
        ("time_s,force_N\n0,0\n", "force_csv"),
    ],
)
def test_bad_force_csv_names_the_row_and_field(text: str, field: str) -> None:
    with pytest.raises(InputError) as err:
        lanyard.parse_force_csv(text)
    assert err.value.field == field


def test_a_load_cell_wired_either_way_round_gives_the_same_pull() -> None:
    pulling = lanyard.parse_force_csv("time_s,force_N\n0,0\n0.1,5000\n0.2,0\n")
    negative = lanyard.parse_force_csv("time_s,force_N\n0,0\n0.1,-5000\n0.2,0\n")
    assert np.array_equal(pulling, negative) and pulling[1, 1] == 5000


def test_unknown_drop_height_is_refused() -> None:
    with pytest.raises(InputError, match="drop_height_m"):
        lanyard.shipped_history(2.0)


# ------------------------------------------------------------------- energy-absorbing lanyard
@pytest.mark.parametrize("drop", [1.83, 3.35])
def test_absorber_holds_the_pull_at_its_deployment_force_and_tears_further_for_a_higher_drop(
    drop: float,
) -> None:
    a = lanyard.arrest(drop, 4000.0)
    force = a.rows[:, 1]
    assert a.peak_force_n == pytest.approx(4000.0, abs=1.0)
    plateau = np.count_nonzero(force > 3990.0) / lanyard.SAMPLE_RATE_HZ
    weight = lanyard.MANIKIN_MASS_KG * lanyard.GRAVITY
    v0 = np.sqrt(2 * lanyard.GRAVITY * drop)
    # the absorber stops the fall at about (F - W) / m: the plateau lasts about v0 m / (F - W)
    assert plateau == pytest.approx(v0 * lanyard.MANIKIN_MASS_KG / (4000.0 - weight), rel=0.25)
    # it tears no more than the rigid-plastic bound m g (h + F/k) / (F - m g) (the webbing's own
    # damping takes some of the energy), and most of it
    bound = weight * (drop + 4000.0 / lanyard.calibrated_stiffness()) / (4000.0 - weight)
    assert 0.8 * bound < a.torn_m <= bound
    if drop == 1.83:
        assert a.torn_m < lanyard.arrest(3.35, 4000.0).torn_m


@pytest.mark.parametrize("deploy_force_n", [None, 4000.0, 8000.0])
def test_the_lanyard_impulse_stops_the_fall_and_holds_the_weight(deploy_force_n) -> None:
    """Momentum: from the lanyard biting to the manikin hanging at rest, the force's impulse is
    the fall's momentum m v0 plus the weight over the time (whatever the lanyard's law)."""
    drop, lead = 1.83, 0.2
    a = lanyard.arrest(drop) if deploy_force_n is None else lanyard.arrest(drop, deploy_force_n)
    t, force = a.rows[:, 0], a.rows[:, 1]
    after = t >= lead
    m, g = lanyard.MANIKIN_MASS_KG, lanyard.GRAVITY
    duration = t[after][-1] - lead
    impulse = np.trapezoid(force[after], t[after])
    assert impulse == pytest.approx(m * np.sqrt(2 * g * drop) + m * g * duration, rel=0.01)


def test_an_absorber_stronger_than_the_elastic_peak_never_deploys() -> None:
    elastic = lanyard.arrest(1.83)
    strong = lanyard.arrest(1.83, elastic.peak_force_n + 500.0)
    assert strong.torn_m == 0.0
    assert np.allclose(strong.rows, elastic.rows, atol=2.0)


def test_a_fully_torn_absorber_leaves_the_webbing_to_stop_the_rest() -> None:
    a = lanyard.arrest(6.0, 1000.0)  # would need ~18 m of tear at 1 kN
    assert a.torn_m == pytest.approx(lanyard.MAX_TEAR_M, abs=0.01)
    assert a.peak_force_n > 2000.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"drop_m": 9.0}, "drop_height_m"),
        ({"drop_m": 1.83, "mass_kg": 300.0}, "mass_kg"),
        ({"drop_m": 1.83, "deploy_force_n": 50e3}, "absorber_force_n"),
        ({"drop_m": 1.83, "deploy_force_n": 1000.0, "mass_kg": 120.0}, "absorber_force_n"),
    ],
)
def test_bad_lanyard_inputs_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(InputError) as err:
        lanyard.arrest(**kwargs)
    assert err.value.field == field


def test_cli_lanyard_writes_a_history_the_fall_arrest_scenario_reads(tmp_path) -> None:
    import json
    import subprocess
    import sys

    csv = tmp_path / "eal.csv"
    cmd = [sys.executable, "-m", "cli.main", "lanyard", "--drop-height", "3.35"]
    made = subprocess.run(
        [*cmd, "--absorber-force", "4500", "--out", str(csv)], capture_output=True, text=True
    )
    assert made.returncode == 0, made.stderr
    header = csv.read_text().splitlines()[0]
    assert "drop_height_m 3.35" in header and "4500 N" in header and "code " in header
    out = subprocess.run(
        [sys.executable, "-m", "cli.main", "threshold", "fall-arrest", "--force-csv", str(csv),
         "--json"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert r["details"]["force_source"] == "user CSV"
    assert r["details"]["peak_force_N"] == pytest.approx(4500.0, abs=1.0)
    bad = subprocess.run([*cmd, "--absorber-force", "500"], capture_output=True, text=True)
    assert bad.returncode == 2 and "absorber-force" in bad.stderr and "1000..20000" in bad.stderr
