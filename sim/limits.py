"""Allowed ranges of every user-settable input, in one place.

The API, the CLI and the dashboard validate against these same numbers, so a bad input gets the
same message everywhere. SI units unless the name says otherwise.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_NUMERIC_RANGE = re.compile(r"^-?[0-9.]+ *\.\.")  # '0..4 (times ...)', '-0.5..0.5'


@dataclass(frozen=True)
class Range:
    """A closed interval [low, high] with its unit, for messages like 'must be in 0.05..20'."""

    low: float
    high: float
    unit: str = ""

    def check(self, field: str, value: float) -> float:
        """Return value if inside the range, else raise InputError naming field and range."""
        if not (self.low <= value <= self.high):  # also rejects NaN
            raise InputError(field, value, self)
        return value

    def describe(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.low:g}..{self.high:g}{unit}"


class InputError(ValueError):
    """A user input outside its allowed range."""

    def __init__(self, field: str, value: object, allowed: Range | str):
        self.field = field
        self.value = value
        self.allowed = allowed.describe() if isinstance(allowed, Range) else allowed
        if isinstance(allowed, Range) or _NUMERIC_RANGE.match(self.allowed):
            message = f"{field}={value!r} is outside the allowed range {self.allowed}"
        else:  # choices or a form, not an interval: "one of a, b", "the keys of ... are"
            message = f"{field}={value!r} is not allowed ({self.allowed})"
        super().__init__(message)

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:
        # rebuild from the three fields, so the error crosses a process pool intact (pickle's
        # default would call __init__ with the message alone and break the pool)
        return (type(self), (self.field, self.value, self.allowed))


STIFFNESS_RATIO = Range(0.05, 20.0)
PLATFORM_HEIGHT_M = Range(0.99, 5.8, "m")
SPEED_M_PER_S = Range(0.0, 2.5, "m/s")
TIME_STEP_S = Range(2.5e-4, 2.0e-3, "s")  # what a user may ask for (scenarios, jobs, the API)
# what the model itself accepts: finer steps are for reference solutions (the synthetic-data
# generator runs at 1/16 ms, docs/loop.md), too slow for a sweep a user would queue
MODEL_TIME_STEP_S = Range(3.125e-5, 2.0e-3, "s")
DROP_HEIGHT_M = (1.83, 3.35)
# a lanyard history rebuilt for any drop (`scissorlift lanyard`): free fall before the lanyard
# bites, the falling mass, and a tear-web absorber's deployment force
LANYARD_DROP_M = Range(0.1, 6.0, "m")
MANIKIN_MASS = Range(40.0, 150.0, "kg")
ABSORBER_FORCE_N = Range(1.0e3, 2.0e4, "N")
RATIOS_PER_SWEEP = Range(1, 60)
SWEEPS_PER_BATCH = Range(1, 50)
MODE_COUNT = Range(1, 12)  # `scissorlift modes`: two rigid bodies have twelve
SCENARIOS = ("tilt", "lateral", "curb", "pothole", "fall-arrest")
RESPONSE_TESTS = ("curb", "pothole")
# how the lateral-force scenario loads the lift (sim.scenarios.lateral, docs/model.md)
PUSHES = ("ramp", "step")
PUSH_HELP = (
    "ramp: one slow ramp, read at wheel lift-off (the static threshold); step: the least force "
    "that, applied at once and held, rolls the lift over (how the thesis's 416 / 518 / 574 N "
    "read: its lateral force was 'increased until rollover occurred', as its curb speed was)"
)
# what a resolution costs, said alike by the API, the CLI (docs/model.md, "Static lift-off")
RESOLUTION_HELP = (
    "coarse is a quicker look (curb to 0.05 m/s, pothole to 1 mm; ramps of 0.4 deg/s and 10 N/s, "
    "which read tilt within 0.9 % and lateral force within 0.25 % of the static lift-off); normal "
    "ramps at the thesis's 0.2 deg/s and at 5 N/s (both within 0.4 %) and searches curb to 0.005 "
    "m/s and pothole to 0.1 mm; fine halves every step and rate"
)


def check_spec_keys(spec: dict[str, object], keys: tuple[str, ...], job: str) -> None:
    """Refuse a job spec key the job does not take, naming it: a misplaced key (say
    "overrides" outside "options") would otherwise be ignored without a word."""
    for key in spec:
        if key not in keys:
            raise InputError(key, spec[key], f"the keys of a {job} job are " + ", ".join(keys))
