"""Code version and input hash: the key under which a computed point is reused."""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from importlib import metadata
from typing import Any


@lru_cache
def physics_code_version() -> str:
    """The physics code's version (`sim.provenance.code_version`: the package version and a
    digest of the `sim` package's Python, C and data files) plus the engine's version.

    It changes exactly when the physics could give a different number, so results computed by
    other code are never reused. One definition for the service and for every result's
    provenance (until session 7 this module hashed its own file list, without the C kernel, so
    a kernel edit would have reused results of the old kernel). Importing `sim.provenance`
    loads no engine and no numerics.
    """
    from sim.provenance import code_version

    try:
        engine = metadata.version("pybullet")
    except metadata.PackageNotFoundError:
        engine = "unknown"
    return f"sim-{code_version()}+pybullet-{engine}"


def input_hash(kind: str, spec: dict[str, Any], code_version: str) -> str:
    """SHA-256 of the job's kind, its inputs (canonical JSON) and the code version."""
    canonical = json.dumps(
        {"kind": kind, "spec": spec, "code_version": code_version},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(canonical.encode()).hexdigest()
