"""The database's clock as a SQL expression: heartbeats and staleness never use a worker's clock."""

from __future__ import annotations

from typing import Any

from sqlalchemy.ext.compiler import compiles
from sqlalchemy.sql.expression import FunctionElement
from sqlalchemy.types import DateTime


class db_now(FunctionElement[Any]):  # noqa: N801 - reads like a SQL function
    """The database's current time, optionally shifted by `offset_s` seconds."""

    type = DateTime(timezone=True)
    inherit_cache = False  # offset_s is rendered literally, so never share a cached statement

    def __init__(self, offset_s: float = 0.0):
        self.offset_s = float(offset_s)
        super().__init__()


@compiles(db_now)
def _now_default(element: db_now, compiler: Any, **kw: Any) -> str:
    if element.offset_s:
        return f"(CURRENT_TIMESTAMP + INTERVAL '{element.offset_s:.6f} seconds')"
    return "CURRENT_TIMESTAMP"


@compiles(db_now, "postgresql")
def _now_postgresql(element: db_now, compiler: Any, **kw: Any) -> str:
    if element.offset_s:
        return f"(clock_timestamp() + interval '{element.offset_s:.6f} seconds')"
    return "clock_timestamp()"


@compiles(db_now, "sqlite")
def _now_sqlite(element: db_now, compiler: Any, **kw: Any) -> str:
    # Same text layout SQLAlchemy uses for SQLite DATETIME, so string comparison orders by time.
    if element.offset_s:
        return f"strftime('%Y-%m-%d %H:%M:%f', 'now', '{element.offset_s:+.3f} seconds')"
    return "strftime('%Y-%m-%d %H:%M:%f', 'now')"
