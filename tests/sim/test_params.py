"""Parameters: Table 5 units, the stiffness ratio of eq. 27, validation of overrides."""

import pytest

from sim.limits import InputError
from sim.params import LiftParams, ParamError


def test_mmks_reading_of_contact_stiffness():
    p = LiftParams.default()
    assert p.contact_law(1).k == pytest.approx(1.39e6 / 1000 * 1000**1.5)  # 4.40e7 N/m^1.5
    si = p.with_overrides({"contact_stiffness_units": "si"})
    assert si.contact_law(1).k == pytest.approx(1.39e6)
    # exponent-1 contacts would read the same either way; the bushings are linear
    assert si.bushing_gains() == p.bushing_gains()


def test_stiffness_ratio_scales_exactly_the_eq27_elements():
    base, sr = LiftParams.default(), LiftParams.default().with_overrides({"stiffness_ratio": 2.5})
    kb, cb = base.bushing_gains()
    ks, cs = sr.bushing_gains()
    assert ks[2] == pytest.approx(2.5 * kb[2]) and cs[2] == pytest.approx(2.5 * cb[2])
    assert ks[:2] + ks[3:] == kb[:2] + kb[3:] and cs[:2] + cs[3:] == cb[:2] + cb[3:]
    assert sr.contact_law(4).k == pytest.approx(2.5 * base.contact_law(4).k)
    assert sr.contact_law(4).cmax == pytest.approx(2.5 * base.contact_law(4).cmax)
    for cid in (1, 2, 3, 5):
        assert sr.contact_law(cid) == base.contact_law(cid)
    assert sr.actuator_gains() == base.actuator_gains()


def test_override_validation_names_the_field():
    with pytest.raises(ParamError, match="geometry.nope"):
        LiftParams.default().with_overrides({"geometry.nope": 1.0})
    with pytest.raises(InputError, match=r"stiffness_ratio=100.*0.05..20"):
        LiftParams.default().with_overrides({"stiffness_ratio": 100})
    with pytest.raises(InputError):
        LiftParams.default().with_overrides({"stiffness_ratio": float("nan")})


def test_hash_changes_with_any_value_and_not_otherwise():
    a, b = LiftParams.default(), LiftParams.default()
    assert a.hash == b.hash
    assert a.with_overrides({"geometry.track_m": 0.7}).hash != a.hash


def test_unloaded_drops_only_the_two_loads():
    p = LiftParams.default().with_overrides({"loads_on": False})
    assert sum(x["mass_kg"] for x in p.parts.values()) == pytest.approx(1170.0, abs=0.1)
    assert sum(x["mass_kg"] for x in LiftParams.default().parts.values()) == pytest.approx(
        1419.0, abs=0.1
    )


def test_input_errors_survive_pickling_across_a_process_pool():
    """reproduce --jobs runs thresholds in a process pool: an error raised there must arrive
    with its field and range, not break the pool."""
    import pickle

    for err in (InputError("stiffness_ratio", 30.0, "0.05 to 20"), ParamError("x.y", 1, "z")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err)
        assert (back.field, back.value, back.allowed, str(back)) == (
            err.field,
            err.value,
            err.allowed,
            str(err),
        )


def test_the_resolution_help_states_the_rates_and_steps_in_use():
    """The help the API, the CLI and the form show (sim.limits, which imports no scenario) says
    each resolution's ramp rates and search steps: it must follow the scenarios' own tables."""
    from sim.limits import RESOLUTION_HELP
    from sim.scenarios import curb, lateral, pothole, tilt

    coarse, normal = RESOLUTION_HELP.split("; normal ")
    normal, fine = normal.split("; fine ")
    said = {"coarse": coarse, "normal": normal}
    for resolution, text in said.items():
        assert f"{tilt.RAMP_DEG_PER_S[resolution]:g} deg/s" in text, text
        assert f"{lateral.RAMP_N_PER_S[resolution]:g} N/s" in text, text
        assert f"{curb.RESOLUTION_M_PER_S[resolution]:g} m/s" in text, text
        assert f"{pothole.RESOLUTION_MM[resolution]:g} mm" in text, text
    assert "halves every step and rate" in fine
    for table in (tilt.RAMP_DEG_PER_S, lateral.RAMP_N_PER_S, curb.RESOLUTION_M_PER_S):
        assert table["fine"] == table["normal"] / 2
    assert pothole.RESOLUTION_MM["fine"] == pothole.RESOLUTION_MM["normal"] / 2
