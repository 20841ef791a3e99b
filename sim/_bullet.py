"""pybullet, imported with its module-init banner ("pybullet build time: ...", on fd 2) kept
off the terminal: every CLI command, worker process and test run printed it once per process."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def fd_silenced(fd: int) -> Iterator[None]:
    """Point the OS-level file descriptor `fd` at /dev/null for the duration (C code writes
    there directly, past sys.stdout/sys.stderr). Does nothing if `fd` is not open."""
    (sys.stdout if fd == 1 else sys.stderr).flush()
    try:
        saved = os.dup(fd)
    except OSError:
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(devnull)
        os.close(saved)


with fd_silenced(2):
    import pybullet

from pybullet_utils.bullet_client import BulletClient  # noqa: E402

__all__ = ["BulletClient", "fd_silenced", "pybullet"]
