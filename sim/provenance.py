"""What produced a result: parameters (and their hash), time step, engine and code version."""

from __future__ import annotations

import hashlib
import platform
from functools import lru_cache
from importlib import metadata, resources
from typing import Any

from sim.params import LiftParams


@lru_cache(maxsize=1)
def code_version() -> str:
    """Package version plus a hash of the sim package's source, so edits change the version."""
    digest = hashlib.sha256()
    root = resources.files("sim")
    for entry in sorted(_walk(root), key=str):
        digest.update(str(entry).split("sim", 1)[-1].encode())
        digest.update(entry.read_bytes())
    try:
        version = metadata.version("scissorlift")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        version = "0+unknown"
    return f"{version}+{digest.hexdigest()[:12]}"


def _walk(node: Any) -> list[Any]:
    out = []
    for child in node.iterdir():
        if child.is_dir() and child.name != "__pycache__":
            out.extend(_walk(child))
        elif child.name.endswith((".py", ".c", ".json", ".csv")):
            out.append(child)
    return out


@lru_cache(maxsize=1)
def engine_version() -> str:
    from sim._bullet import pybullet

    return f"pybullet {metadata.version('pybullet')} (API {pybullet.getAPIVersion()})"


def provenance(params: LiftParams, time_step_s: float, **conditions: Any) -> dict[str, Any]:
    return {
        "params_hash": params.hash,
        "params": params.to_dict(),
        "time_step_s": time_step_s,
        "engine": engine_version(),
        "code_version": code_version(),
        "python": platform.python_version(),
        "conditions": conditions,
    }
