"""docker-compose.yml (no Docker engine here): services, commands, health and ordering."""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def services() -> dict:
    return yaml.safe_load((ROOT / "docker-compose.yml").read_text())["services"]


def test_compose_has_postgres_migrate_api_and_scalable_worker():
    s = services()
    assert set(s) == {"postgres", "migrate", "api", "worker"}
    assert "pg_isready" in " ".join(s["postgres"]["healthcheck"]["test"])
    assert s["migrate"]["command"] == ["scissorlift", "db", "upgrade"]
    assert s["migrate"]["depends_on"]["postgres"]["condition"] == "service_healthy"
    assert s["migrate"]["restart"] == "no"
    for name in ("api", "worker"):
        assert s[name]["depends_on"]["migrate"]["condition"] == "service_completed_successfully"
    assert s["api"]["command"][:2] == ["scissorlift", "serve"] and "0.0.0.0" in s["api"]["command"]
    assert s["worker"]["command"][:2] == ["scissorlift", "worker"]
    # scalable: no fixed container name, no host port on workers
    assert "container_name" not in s["worker"] and "ports" not in s["worker"]


def test_compose_services_share_database_and_token():
    s = services()
    for name in ("migrate", "api", "worker"):
        env = s[name]["environment"]
        assert env["SCISSORLIFT_DATABASE_URL"].startswith("postgresql+psycopg://")
        assert "@postgres:5432/" in env["SCISSORLIFT_DATABASE_URL"]
        assert "SCISSORLIFT_API_TOKEN" in env  # the API binds 0.0.0.0, so it needs one
    assert (ROOT / s["api"]["build"] / "Dockerfile").is_file()


def test_the_image_carries_the_dashboard_and_what_the_build_reads():
    copied = [source for line in (ROOT / "Dockerfile").read_text().splitlines()
              if line.startswith("COPY ") for source in line.split()[1:-1]]  # fmt: skip
    assert {"sim", "app", "workers", "cli", "migrations", "frontend"} <= set(copied)
    # pip install reads all three; without setup.py the C kernel is not built and the image's
    # own check (kernel_available) fails the build
    assert {"pyproject.toml", "setup.py", "README.md"} <= set(copied)
