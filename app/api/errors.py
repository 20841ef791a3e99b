"""The one place that maps domain errors to HTTP status codes, and words 422 messages."""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from app.api.schemas import BODY_FIELDS, COUNT_RANGES, FIELD_RANGES
from app.store.errors import (
    Conflict,
    NotFound,
    SchemaMismatch,
    StoreError,
    TransientStoreError,
)
from sim.limits import InputError

log = logging.getLogger("scissorlift.api")

STATUS_BY_ERROR: list[tuple[type[Exception], int]] = [
    (NotFound, 404),
    (Conflict, 409),
    (SchemaMismatch, 503),
    (TransientStoreError, 503),
    (StoreError, 500),
]


def field_path(loc: tuple[Any, ...] | list[Any]) -> str:
    """('body', 'options', 'time_step_s') -> 'options.time_step_s'; list indices in brackets."""
    parts = [p for p in loc if p not in ("body", "query", "path")]
    text = ""
    for part in parts:
        if isinstance(part, int):
            text += f"[{part}]"
        elif not str(part).startswith("function-"):
            text += ("." if text else "") + str(part)
    return text or "body"


def _allowed_keys(loc: tuple[Any, ...] | list[Any], batch: bool) -> list[str]:
    """The fields of the object that holds the key at `loc` (a sweep's options, a sweep, a
    batch): ('body', 'options', 'x') -> options; ('body', 'sweeps', 0, 'x') -> a sweep."""
    parts = [p for p in loc if p not in ("body", "query", "path")][:-1]
    if parts and parts[-1] == "options":
        return BODY_FIELDS["options"]
    return BODY_FIELDS["batch" if batch and not parts else "sweep"]


def describe_error(error: dict[str, Any], batch: bool = False) -> str:
    """A message that names the field and, where it has one, the allowed range (or, for a key
    the body may not hold, the keys it may). `batch`: the body is a batch of sweeps."""
    loc = error.get("loc", ())
    path = field_path(loc)
    names = [p for p in loc if isinstance(p, str)]
    name = names[-1] if names else ""
    kind = error.get("type", "")
    message = str(error.get("msg", "invalid")).removeprefix("Value error, ")
    if kind == "extra_forbidden":
        return f"{path}: {message} (the fields here are {', '.join(_allowed_keys(loc, batch))})"
    if kind in ("too_short", "too_long") and name in COUNT_RANGES:
        count = len(error["input"]) if isinstance(error.get("input"), list) else "?"
        return f"{path} must have {COUNT_RANGES[name].describe()} items (got {count})"
    if name in FIELD_RANGES:
        got = error.get("input")
        return f"{path}={got!r} is outside the allowed range {FIELD_RANGES[name].describe()}"
    return f"{path}: {message}"


def install(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        batch = request.url.path.rstrip("/").endswith("/batches")
        details = []
        for error in exc.errors():
            details.append(
                {
                    "loc": list(error.get("loc", ())),
                    "field": field_path(error.get("loc", ())),
                    "msg": describe_error(error, batch),
                    "type": error.get("type", "value_error"),
                }
            )
        return JSONResponse({"detail": details}, status_code=422)

    @app.exception_handler(InputError)
    async def _input(_request: Request, exc: InputError) -> JSONResponse:
        detail = [
            {"loc": ["body", exc.field], "field": exc.field, "msg": str(exc), "type": "input_error"}
        ]
        return JSONResponse({"detail": detail}, status_code=422)

    @app.exception_handler(StoreError)
    async def _store(_request: Request, exc: StoreError) -> JSONResponse:
        status = next(code for cls, code in STATUS_BY_ERROR if isinstance(exc, cls))
        if status >= 500:
            log.error("store error: %s", exc)
        headers = {"Retry-After": "5"} if status == 503 else None
        return JSONResponse({"detail": str(exc)}, status_code=status, headers=headers)
