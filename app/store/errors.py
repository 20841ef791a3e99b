"""The store's own exceptions; the API maps them to status codes in one place."""

from __future__ import annotations


class StoreError(Exception):
    """A database operation failed (connection lost, constraint, driver error)."""


class TransientStoreError(StoreError):
    """The database could not be reached or dropped the connection; retrying may succeed."""


class NotFound(StoreError):
    """The sweep, job or result asked for does not exist."""

    def __init__(self, what: str, ident: object):
        self.what = what
        self.ident = ident
        super().__init__(f"{what} {ident} not found")


class Conflict(StoreError):
    """The request contradicts the current state (e.g. cancelling a finished sweep)."""


class LostClaim(StoreError):
    """A worker tried to finish a job it no longer holds (requeued, cancelled or deleted)."""


class SchemaMismatch(StoreError):
    """The database schema is not the revision this code expects."""
