"""Force histories (fall-arrest lanyard loads) as CSV: the one parser, shared by the fall-arrest
scenario and the API's upload check, so what the API accepts the simulation accepts too.
Pure Python and numpy: importing it loads no physics engine."""

from __future__ import annotations

import csv
import math

import numpy as np

from sim.limits import InputError

MAX_ROWS = 200_000
MAX_FORCE_N = 1.0e5
MAX_DURATION_S = 60.0


def parse_force_csv(text: str) -> np.ndarray:
    """A user's force history: CSV with two columns time_s, force_N (a header row and '#'
    comments allowed); time strictly increasing; forces finite. The lanyard only pulls, so the
    force is taken as a magnitude (load cells are wired either way round), at most 1e5 N.
    The one parser of force histories: the API checks uploads with it too."""
    rows: list[tuple[float, float]] = []
    reader = csv.reader(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    for number, row in enumerate(reader, start=1):
        if not row:
            continue
        try:
            t, f = float(row[0]), abs(float(row[1]))
        except (ValueError, IndexError):
            if number == 1:
                continue  # header
            raise InputError(
                f"force_csv row {number}", ",".join(row), "two numbers time_s,force_N"
            ) from None
        if len(row) != 2 or not (math.isfinite(t) and math.isfinite(f)):
            raise InputError(f"force_csv row {number}", ",".join(row), "two finite numbers")
        if rows and t <= rows[-1][0]:
            raise InputError(
                f"force_csv row {number} time_s", t, f"time_s must increase (> {rows[-1][0]:g})"
            )
        if f > MAX_FORCE_N:
            raise InputError(f"force_csv row {number} force_N", f, f"0..{MAX_FORCE_N:g} N")
        rows.append((t, f))
        if len(rows) > MAX_ROWS:
            raise InputError("force_csv rows", len(rows), f"at most {MAX_ROWS}")
    if len(rows) < 2:
        raise InputError("force_csv", "fewer than two rows", "at least two rows time_s,force_N")
    if rows[-1][0] - rows[0][0] > MAX_DURATION_S:
        raise InputError(
            "force_csv duration_s", rows[-1][0] - rows[0][0], f"at most {MAX_DURATION_S:g} s"
        )
    return np.array(rows)
