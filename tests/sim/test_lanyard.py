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
