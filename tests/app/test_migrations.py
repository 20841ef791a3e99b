"""Migrations: empty -> head -> base -> head, no autogenerate diff, refusal of an old schema."""

from __future__ import annotations

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect, text

from app.store import migrate
from app.store.db import make_engine
from app.store.errors import SchemaMismatch
from app.store.models import Base


def tables(url: str) -> set[str]:
    engine = make_engine(url)
    try:
        return set(inspect(engine).get_table_names()) - {"alembic_version"}
    finally:
        engine.dispose()


def test_upgrade_downgrade_upgrade(empty_database_url: str):
    models = set(Base.metadata.tables)
    migrate.upgrade(empty_database_url)
    assert tables(empty_database_url) == models
    migrate.downgrade(empty_database_url, "base")
    assert tables(empty_database_url) == set()
    migrate.upgrade(empty_database_url)
    assert tables(empty_database_url) == models


def test_autogenerate_finds_no_difference(database_url: str):
    engine = make_engine(database_url)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    engine.dispose()
    assert diff == []


def test_empty_database_is_upgraded_on_start(empty_database_url: str):
    engine = make_engine(empty_database_url)
    assert migrate.ensure_schema(engine, empty_database_url) == migrate.head_revision()
    assert migrate.current_revision(engine) == migrate.head_revision()
    engine.dispose()


@pytest.mark.parametrize("state", ["older revision", "tables without revision"])
def test_old_schema_is_refused_with_the_command_to_run(database_url: str, state: str):
    engine = make_engine(database_url)
    with engine.begin() as conn:
        if state == "older revision":
            conn.execute(text("UPDATE alembic_version SET version_num = '0000'"))
        else:
            conn.execute(text("DROP TABLE alembic_version"))
    expected = "scissorlift db upgrade" if state == "older revision" else "empty database"
    with pytest.raises(SchemaMismatch, match=expected):
        migrate.ensure_schema(engine, database_url)
    engine.dispose()
