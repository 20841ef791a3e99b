"""Schema revisions: upgrade, and the check serve/worker run before touching the database."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine, inspect
from sqlalchemy.exc import SQLAlchemyError

from app.store.db import as_store_error
from app.store.errors import SchemaMismatch

MIGRATIONS_DIR = Path(__file__).resolve().parents[2] / "migrations"


def alembic_config(database_url: str) -> Config:
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    config.set_main_option("sqlalchemy.url", database_url.replace("%", "%%"))
    return config


@lru_cache
def head_revision() -> str:
    head = ScriptDirectory.from_config(alembic_config("sqlite://")).get_current_head()
    assert head is not None
    return head


def current_revision(engine: Engine) -> str | None:
    try:
        with engine.connect() as conn:
            return MigrationContext.configure(conn).get_current_revision()
    except SQLAlchemyError as exc:
        raise as_store_error(exc) from exc


def upgrade(database_url: str, revision: str = "head") -> None:
    command.upgrade(alembic_config(database_url), revision)


def downgrade(database_url: str, revision: str = "base") -> None:
    command.downgrade(alembic_config(database_url), revision)


def ensure_schema(engine: Engine, database_url: str) -> str:
    """Upgrade an empty database; refuse one at another revision, saying what to run."""
    current = current_revision(engine)
    head = head_revision()
    if current == head:
        return head
    if current is None:
        tables = set(inspect(engine).get_table_names()) - {"alembic_version"}
        if not tables:
            upgrade(database_url)
            return head
        action = "Point --db at an empty database (scissorlift creates its schema there)."
        detail = f"it has tables ({', '.join(sorted(tables))}) but no scissorlift schema revision"
    else:
        action = "Run `scissorlift db upgrade --db URL` first (after a backup)."
        detail = f"its schema is at revision {current}, this code expects {head}"
    where = engine.url.render_as_string(hide_password=True)
    raise SchemaMismatch(f"database {where}: {detail}. {action}")
