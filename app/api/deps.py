"""Dependencies as type aliases (full-stack-fastapi-template style).

Routes open their transaction explicitly with `app.store.db.transaction(sessions)`, so a
commit failure becomes an error response, never a lost write after a 201.
"""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session, sessionmaker

from app.settings import Settings

bearer = HTTPBearer(auto_error=False, description="the server's SCISSORLIFT_API_TOKEN")


def get_settings(request: Request) -> Settings:
    return request.app.state.settings  # type: ignore[no-any-return]


def get_sessions(request: Request) -> sessionmaker[Session]:
    return request.app.state.sessions  # type: ignore[no-any-return]


SettingsDep = Annotated[Settings, Depends(get_settings)]
SessionsDep = Annotated[sessionmaker[Session], Depends(get_sessions)]


def require_token(
    settings: SettingsDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)],
) -> None:
    """Write routes need `Authorization: Bearer <token>` whenever the server has a token."""
    if settings.api_token is None:
        return
    given = credentials.credentials if credentials else ""
    if not secrets.compare_digest(given.encode(), settings.api_token.encode()):
        raise HTTPException(401, "missing or wrong API token", {"WWW-Authenticate": "Bearer"})


TokenDep = Annotated[None, Depends(require_token)]
