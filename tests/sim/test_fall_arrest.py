"""The fall-arrest scenario (issue 3): the rear-wheel lift against the stiffness ratio and the
drop, its convergence in the time step, the energy absorber and a user's force history.

In a file of its own (about 170 s of the suite) so that pytest-xdist's workers split the
scenario tests; thesis misses are strict xfails with the reason, as in test_scenarios.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim.limits import InputError
from tests.sim.scenario_runs import RATIOS, threshold

pytestmark = pytest.mark.slow


def test_fall_arrest_lifts_the_rear_wheels_more_for_the_higher_drop_without_tipping() -> None:
    low = threshold("fall-arrest", 1.0, drop_height_m=1.83)
    high = threshold("fall-arrest", 1.0, drop_height_m=3.35)
    assert 0.0 < low["threshold"] < high["threshold"]
    assert not low["details"]["tipped"] and not high["details"]["tipped"]
    series = high["timeseries"]
    force = np.array(series["data"])[:, series["columns"].index("input_force_N")]
    assert force.max() == pytest.approx(high["details"]["peak_force_N"], rel=0.05)


@pytest.mark.parametrize(
    "drop_height_m",
    [
        1.83,
        pytest.param(
            3.35,
            marks=pytest.mark.xfail(
                strict=True,
                reason="ours 64.2 / 68.9 mm at SR 0.2 / 0.5: the 80 ms lanyard pulse rings the "
                "lift's vertical mode (docs/model.md, fall arrest)",
            ),
        ),
    ],
)
def test_fall_arrest_lift_falls_as_the_structure_stiffens(drop_height_m: float) -> None:
    """Thesis Fig. 22 (issue 3 done-when 2): the rear-wheel lift falls with SR."""
    mm = [threshold("fall-arrest", r, drop_height_m=drop_height_m)["threshold"] for r in RATIOS]
    assert all(a > b for a, b in zip(mm[:-1], mm[1:], strict=True)), mm


def test_fall_arrest_higher_drop_lifts_more_at_every_ratio_and_nothing_tips() -> None:
    """Issue 3 done-when 2, outside the strict xfail above so that it is asserted."""
    low = [threshold("fall-arrest", r, drop_height_m=1.83) for r in RATIOS]
    high = [threshold("fall-arrest", r, drop_height_m=3.35) for r in RATIOS]
    assert not any(r["details"]["tipped"] for r in low + high)
    assert all(h["threshold"] > lo["threshold"] for h, lo in zip(high, low, strict=True))


@pytest.mark.parametrize("drop_height_m", [1.83, 3.35])
def test_fall_arrest_lift_converges_when_the_time_step_halves(drop_height_m: float) -> None:
    """Issue 3 done-when 4 for the fall arrest (no search, no resolution: 1 %), at SR 10, where
    the lift bounces and outer frame 1's rollers strike their hold-down (1/8 of the step)."""
    full = threshold("fall-arrest", 10.0, drop_height_m=drop_height_m)
    half = threshold("fall-arrest", 10.0, drop_height_m=drop_height_m, time_step_s=5e-4)
    assert full["details"]["model_time_step_s"] == pytest.approx(1e-3 / 8)
    assert abs(half["threshold"] - full["threshold"]) < 0.01 * full["threshold"]


def test_fall_arrest_through_an_energy_absorber_is_the_absorber_history_as_a_csv() -> None:
    from sim.scenarios import lanyard

    built = threshold("fall-arrest", 1.0, drop_height_m=1.83, absorber_force_n=6000.0)
    csv = lanyard.arrest_csv(lanyard.arrest(1.83, 6000.0))
    given = threshold("fall-arrest", 1.0, force_csv=csv)
    assert built["details"]["peak_force_N"] == pytest.approx(6000.0, abs=1.0)
    assert "absorber deploying at 6000 N" in built["details"]["force_source"]
    assert built["threshold"] == pytest.approx(given["threshold"], abs=0.01)  # CSV: 0.01 N
    assert built["threshold"] < threshold("fall-arrest", 1.0, drop_height_m=1.83)["threshold"]
    with pytest.raises(InputError) as err:
        threshold("fall-arrest", 1.0, absorber_force_n=6000.0, force_csv=csv)
    assert err.value.field == "absorber_force_n"


def test_fall_arrest_accepts_a_user_force_csv() -> None:
    csv = "time_s,force_N\n0,0\n0.2,0\n0.25,9000\n0.3,0\n1.0,0\n"
    r = threshold("fall-arrest", 1.0, force_csv=csv)
    assert r["details"]["force_source"] == "user CSV" and r["details"]["peak_force_N"] == 9000
