"""Backends for the store suite: every store/queue test runs on SQLite and on Postgres."""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import psycopg
import pytest
from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker

from app.store import migrate
from app.store.db import make_engine, make_sessionmaker

PG_ADMIN = os.environ.get("SCISSORLIFT_TEST_PG", "postgresql://postgres@127.0.0.1:5432/postgres")


def postgres_reachable() -> bool:
    try:
        with psycopg.connect(PG_ADMIN, connect_timeout=2):
            return True
    except psycopg.Error:
        return False


PG_UP = postgres_reachable()


@dataclass
class Store:
    url: str
    engine: Engine
    sessions: sessionmaker[Session]

    @property
    def backend(self) -> str:
        return self.engine.dialect.name


def _pg_database() -> Iterator[str]:
    name = f"scissorlift_test_{uuid.uuid4().hex[:10]}"
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    try:
        yield PG_ADMIN.rsplit("/", 1)[0] + f"/{name}"
    finally:
        with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def empty_database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """An empty database on each backend (Postgres skipped only when unreachable)."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'scissorlift.db'}"
        return
    if not PG_UP:
        pytest.skip(f"Postgres unreachable at {PG_ADMIN}")
    yield from _pg_database()


@pytest.fixture
def database_url(empty_database_url: str) -> str:
    """A database at the current schema revision."""
    migrate.upgrade(empty_database_url)
    return empty_database_url


@pytest.fixture
def store(database_url: str) -> Iterator[Store]:
    engine = make_engine(database_url)
    yield Store(database_url, engine, make_sessionmaker(engine))
    engine.dispose()


@pytest.fixture
def pg_url() -> Iterator[str]:
    """A migrated Postgres database, for tests that only make sense there."""
    if not PG_UP:
        pytest.skip(f"Postgres unreachable at {PG_ADMIN}")
    for url in _pg_database():
        migrate.upgrade(url)
        yield url
