"""Code version and input hash: the key under which a computed point is reused."""

from __future__ import annotations

import hashlib
import importlib.util
import json
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any


@lru_cache
def physics_code_version() -> str:
    """A digest of the `sim` package's source and data, plus the engine's version.

    It changes exactly when the physics could give a different number, so results computed by
    other code are never reused. Read from the files; `sim` itself is not imported.
    """
    digest = hashlib.sha256()
    spec = importlib.util.find_spec("sim")
    roots = list(spec.submodule_search_locations or []) if spec else []
    for root in roots:
        for path in sorted(Path(root).rglob("*")):
            if path.suffix in {".py", ".json", ".csv", ".urdf"} and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(root)).encode())
                digest.update(path.read_bytes())
    try:
        engine = metadata.version("pybullet")
    except metadata.PackageNotFoundError:
        engine = "unknown"
    return f"sim-{digest.hexdigest()[:12]}+pybullet-{engine}"


def input_hash(kind: str, spec: dict[str, Any], code_version: str) -> str:
    """SHA-256 of the job's kind, its inputs (canonical JSON) and the code version."""
    canonical = json.dumps(
        {"kind": kind, "spec": spec, "code_version": code_version},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(canonical.encode()).hexdigest()
