"""The FastAPI app factory: routes under /api, docs at /docs, the dashboard at /."""

from __future__ import annotations

import threading
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline

from app.api import chapter4, dashboard, errors
from app.api.loop_routes import router as loop_router
from app.api.routes import router
from app.api.security import BodySizeLimit
from app.settings import Settings, get_settings
from app.store.db import make_engine, make_sessionmaker


class UnsafeBinding(RuntimeError):
    """Refusal to listen beyond loopback without an API token."""


def check_binding(settings: Settings) -> None:
    if settings.bound_beyond_loopback and not settings.api_token:
        raise UnsafeBinding(
            f"refusing to listen on {settings.host} without an API token: "
            "set SCISSORLIFT_API_TOKEN (write routes then require `Authorization: Bearer ...`)"
        )


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the app for these settings; the engine is made here, never at import time."""
    settings = settings or get_settings()
    check_binding(settings)
    engine = make_engine(settings.database_url)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> Any:
        threading.Thread(target=dashboard.warm_up, name="figure-warm-up", daemon=True).start()
        yield
        engine.dispose()

    # the docs pages' Swagger UI and ReDoc come from the installed package, not a CDN: FastAPI's
    # own /docs loads them from cdn.jsdelivr.net and stands blank on a machine without internet
    app = FastAPIOffline(
        title="scissorlift sweep service",
        version="0.1.0",
        description="Queue threshold and response sweeps of the scissor-lift model; read results.",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.engine = engine
    app.state.sessions = make_sessionmaker(engine)
    errors.install(app)
    app.include_router(router)
    app.include_router(dashboard.router)
    app.include_router(chapter4.router)
    app.include_router(dashboard.assets)
    app.include_router(loop_router)
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    frontend = settings.frontend_dir
    if (frontend / "index.html").is_file():
        app.mount("/", StaticFiles(directory=frontend, html=True), name="frontend")
    return app
