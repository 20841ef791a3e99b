"""Request and response bodies. Ranges come from sim.limits, so every layer says the same."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    field_validator,
    model_validator,
)

from sim import limits
from sim.force_history import parse_force_csv

Scenario = Literal["tilt", "lateral", "curb", "pothole", "fall-arrest"]
ResponseTest = Literal["curb", "pothole"]
Status = Literal["queued", "running", "done", "failed", "cancelled"]
DROP_HEIGHT_M = limits.Range(*limits.DROP_HEIGHT_M, "m")
RESPONSE_DURATION_S = limits.Range(0.5, 30.0, "s")  # not in sim.limits; a service-side bound
MAX_FORCE_CSV_CHARS = 256_000
StiffnessRatio = Annotated[
    float, Field(ge=limits.STIFFNESS_RATIO.low, le=limits.STIFFNESS_RATIO.high)
]


def _as_utc(moment: datetime) -> datetime:
    """SQLite hands back naive timestamps; they are UTC (the database clock)."""
    return moment if moment.tzinfo else moment.replace(tzinfo=UTC)


UtcDateTime = Annotated[datetime, AfterValidator(_as_utc)]

# The allowed range of each named field, for 422 messages (see app.api.errors).
FIELD_RANGES: dict[str, limits.Range] = {
    "stiffness_ratios": limits.STIFFNESS_RATIO,
    "stiffness_ratio": limits.STIFFNESS_RATIO,
    "platform_height_m": limits.PLATFORM_HEIGHT_M,
    "speed_m_per_s": limits.SPEED_M_PER_S,
    "time_step_s": limits.TIME_STEP_S,
    "drop_height_m": DROP_HEIGHT_M,
    "absorber_force_n": limits.ABSORBER_FORCE_N,
    "duration_s": RESPONSE_DURATION_S,
}
COUNT_RANGES: dict[str, limits.Range] = {
    "stiffness_ratios": limits.RATIOS_PER_SWEEP,
    "sweeps": limits.SWEEPS_PER_BATCH,
}


def _bounded(r: limits.Range, description: str) -> Any:
    return Field(None, ge=r.low, le=r.high, description=f"{description}; {r.describe()}")


class SweepOptions(BaseModel):
    """Options shared by every point of a sweep; omitted ones take the model's defaults."""

    model_config = ConfigDict(extra="forbid")

    platform_height_m: float | None = _bounded(limits.PLATFORM_HEIGHT_M, "platform height")
    loads: bool | None = Field(default=None, description="apply the rated platform loads")
    time_step_s: float | None = _bounded(limits.TIME_STEP_S, "simulation time step")
    resolution: Literal["coarse", "normal", "fine"] | None = Field(
        default=None,
        description="threshold search resolution: " + limits.RESOLUTION_HELP,
    )
    speed_m_per_s: float | None = _bounded(limits.SPEED_M_PER_S, "drive speed")
    push: Literal["ramp", "step"] | None = Field(
        default=None, description="lateral force: how it is applied. " + limits.PUSH_HELP
    )
    drop_height_m: float | None = _bounded(DROP_HEIGHT_M, "fall-arrest drop height")
    absorber_force_n: float | None = _bounded(
        limits.ABSORBER_FORCE_N,
        "fall-arrest lanyard's energy absorber, its deployment force (omit: the elastic lanyard)",
    )
    duration_s: float | None = _bounded(RESPONSE_DURATION_S, "simulated time of a response run")
    force_csv: str | None = Field(
        default=None,
        max_length=MAX_FORCE_CSV_CHARS,
        description="fall-arrest force history: CSV with columns time_s,force_N",
    )

    @field_validator("force_csv")
    @classmethod
    def _force_history(cls, text: str | None) -> str | None:
        if text is not None:
            parse_force_csv(text)
        return text


class SweepIn(BaseModel):
    """A sweep: one scenario (or response test) over a list of stiffness ratios."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["threshold", "response"] = "threshold"
    scenario: Scenario | None = Field(None, description="threshold scenario (kind=threshold)")
    test: ResponseTest | None = Field(None, description="response test (kind=response)")
    stiffness_ratios: list[StiffnessRatio] = Field(
        min_length=int(limits.RATIOS_PER_SWEEP.low),
        max_length=int(limits.RATIOS_PER_SWEEP.high),
        description=f"bushing stiffness ratios, {limits.RATIOS_PER_SWEEP.describe()} of them",
    )
    options: SweepOptions = Field(default_factory=lambda: SweepOptions())

    @model_validator(mode="after")
    def _target_matches_kind(self) -> SweepIn:
        if self.kind == "threshold":
            if self.scenario is None or self.test is not None:
                raise ValueError(
                    "kind=threshold needs scenario (one of "
                    f"{', '.join(limits.SCENARIOS)}) and no test"
                )
        elif self.test is None or self.scenario is not None:
            tests = ", ".join(limits.RESPONSE_TESTS)
            raise ValueError(f"kind=response needs test (one of {tests}) and no scenario")
        is_fall_arrest = self.scenario == "fall-arrest"
        for name in ("drop_height_m", "force_csv", "absorber_force_n"):
            if getattr(self.options, name) is not None and not is_fall_arrest:
                raise ValueError(f"options.{name} applies only to scenario fall-arrest")
        if self.options.absorber_force_n is not None and self.options.force_csv is not None:
            raise ValueError(
                "options.absorber_force_n builds the force history, so not with options.force_csv"
            )
        speed = self.options.speed_m_per_s
        if speed is not None and self.kind == "threshold" and self.scenario != "pothole":
            raise ValueError(
                "options.speed_m_per_s applies only to scenario pothole (the curb threshold "
                "is a speed) and to kind=response"
            )
        if self.options.push is not None and self.scenario != "lateral":
            raise ValueError("options.push applies only to scenario lateral")
        if self.options.duration_s is not None and self.kind != "response":
            raise ValueError("options.duration_s applies only to kind=response")
        return self

    @property
    def target(self) -> str:
        return self.test if self.kind == "response" else self.scenario  # type: ignore[return-value]


class BatchIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    sweeps: list[SweepIn] = Field(
        min_length=int(limits.SWEEPS_PER_BATCH.low), max_length=int(limits.SWEEPS_PER_BATCH.high)
    )


# the keys each request body may hold, for the message on one it may not (pydantic names only the
# key): app.api.errors words it, GET /api/limits hands the lists to the dashboard's own check
BODY_FIELDS: dict[str, list[str]] = {
    "options": list(SweepOptions.model_fields),
    "sweep": list(SweepIn.model_fields),
    "batch": list(BatchIn.model_fields),
}


class ProgressOut(BaseModel):
    done: int
    total: int
    failed: int
    queued: int
    running: int
    cancelled: int


class SweepOut(BaseModel):
    id: int
    status: Status
    kind: str
    scenario: str
    batch_id: int | None
    options: dict[str, Any]
    stiffness_ratios: list[float]
    progress: ProgressOut
    created_at: UtcDateTime
    cancelled_at: UtcDateTime | None


class BatchOut(BaseModel):
    id: int
    created_at: UtcDateTime
    sweeps: list[SweepOut]


class ResultOut(BaseModel):
    """One computed point. `threshold` is in `unit`; the ISO value is in the same unit."""

    stiffness_ratio: float
    threshold: float | None
    unit: str | None
    simulations: int | None
    wall_s: float | None
    iso16368_rigid: float | None
    success: bool
    message: str
    result_id: int
    job_id: int
    reused: bool
    has_timeseries: bool
    metrics: dict[str, Any] | None
    criterion: str | None = Field(None, description="the scenario's tip-over criterion")
    details: dict[str, Any] | None = Field(
        None, description="search bracket, evaluations, simulated seconds (threshold kinds)"
    )
    provenance: dict[str, Any] | None


class ValidationTargetOut(BaseModel):
    """The thesis's section 4.1 value for one response metric, in that metric's unit."""

    thesis_model: float | None = Field(None, description="the thesis's ADAMS model at SR 1")
    measured_low: float | None = Field(None, description="measured on the real lift: low end")
    measured_high: float | None = Field(None, description="measured: high end (= low if one)")


class StoredResultOut(BaseModel):
    """One stored result, shared by every sweep that asked for the same inputs, with the thesis's
    values beside ours. `threshold`, `iso16368_rigid` and `thesis_threshold` are in `unit`;
    each metric's unit ends its name."""

    result_id: int
    kind: str
    scenario: str | None = Field(None, description="the threshold scenario or response test")
    stiffness_ratio: float
    threshold: float | None
    unit: str | None
    thesis_threshold: float | None = Field(
        None, description="the thesis model's threshold at this stiffness ratio, if it gives one"
    )
    iso16368_rigid: float | None
    simulations: int | None
    wall_s: float | None
    success: bool
    message: str
    has_timeseries: bool
    metrics: dict[str, Any] | None
    thesis_validation: dict[str, ValidationTargetOut] = Field(
        default_factory=dict, description="response runs: section 4.1's values per metric"
    )
    criterion: str | None = None
    details: dict[str, Any] | None = None
    provenance: dict[str, Any] | None
    sweep_ids: list[int] = Field(description="the sweeps whose points this result is")


class PointOut(BaseModel):
    job_id: int
    stiffness_ratio: float
    status: Status
    attempts: int
    last_error: str | None
    result_id: int | None


class TimeseriesOut(BaseModel):
    result_id: int
    columns: list[str]
    data: list[list[Any]]


class ForceHistoryOut(BaseModel):
    force_csv: str
    samples: int
    duration_s: float
    peak_force_n: float


class ErrorOut(BaseModel):
    detail: Any


class HealthOut(BaseModel):
    status: Literal["ok"]
    database: str
    schema_revision: str | None
    schema_expected: str
    schema_current: bool
    live_workers: int
    code_version: str
