"""The job contract workers call (sim.jobs.run_job): a spec with a key the job does not take is
refused naming the key, before anything runs, rather than run as if the key were not there."""

from __future__ import annotations

import pytest

from sim.jobs import run_job
from sim.limits import InputError


@pytest.mark.parametrize(
    ("kind", "spec", "field"),
    [
        ("threshold", {"scenario": "tilt", "overrides": {"stiffness_ratio": 2}}, "overrides"),
        ("response", {"test": "curb", "speed_m_per_s": 0.5}, "speed_m_per_s"),
        ("unknown", {}, "kind"),
    ],
)
def test_a_spec_key_the_job_does_not_take_is_refused_naming_it(kind, spec, field):
    with pytest.raises(InputError) as err:
        run_job(kind, spec)
    assert err.value.field == field
    assert "is not allowed (the keys of a" in str(err.value) or kind == "unknown"
