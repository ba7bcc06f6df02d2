"""A folder nobody can write into, for the tests of unwritable outputs and caches.

Permissions alone do not stop root: as root the folder is made immutable (``chattr +i``,
which needs CAP_LINUX_IMMUTABLE); where neither works the test is skipped.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from pathlib import Path

import pytest

__all__ = ["read_only"]


@contextlib.contextmanager
def read_only(folder: Path):
    """Within the block, ``folder`` (and what it holds) cannot be written into."""
    folder = Path(folder)
    if os.geteuid() != 0:
        mode = folder.stat().st_mode
        folder.chmod(0o555)
        try:
            yield folder
        finally:
            folder.chmod(mode)
        return
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(folder)],
                                        capture_output=True).returncode != 0:
        pytest.skip("root without chattr +i: no folder is read-only here")
    try:
        yield folder
    finally:
        subprocess.run([chattr, "-i", str(folder)], check=True)
