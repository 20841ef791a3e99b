"""The service's one configuration object, read from SCISSORLIFT_* environment variables."""

from __future__ import annotations

import ipaddress
from functools import lru_cache
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

DEFAULT_DATABASE_URL = "sqlite:///./scissorlift.db"
REPO_ROOT = Path(__file__).resolve().parent.parent


class Settings(BaseSettings):
    """Everything the API, the workers and the CLI may be told from outside."""

    model_config = SettingsConfigDict(env_prefix="SCISSORLIFT_", extra="ignore")

    database_url: str = DEFAULT_DATABASE_URL
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=1, le=65535)
    api_token: str | None = None
    frontend_dir: Path = REPO_ROOT / "frontend"
    max_body_bytes: int = Field(default=1_000_000, ge=1024)
    heartbeat_interval_s: float = Field(default=2.0, gt=0)
    stale_after_s: float = Field(default=30.0, gt=0)
    poll_interval_s: float = Field(default=0.5, gt=0)
    max_attempts: int = Field(default=3, ge=1, le=100)
    code_version: str | None = None

    @property
    def bound_beyond_loopback(self) -> bool:
        """True if the server listens on anything but a loopback address."""
        if self.host == "localhost":
            return False
        try:
            return not ipaddress.ip_address(self.host).is_loopback
        except ValueError:
            return True


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings, built on first use (never at import time)."""
    return Settings()
