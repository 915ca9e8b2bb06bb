"""Shared helpers: inline foreign MJCF files and the CLI run as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m invpend_mj ARGS`` in a subprocess, as a user would, and return it.

    It runs outside the repository (default: the system's temporary folder), so it uses the
    installed package, as a user's shell does, not the source tree on the current folder.
    """
    env = dict(os.environ, PYTHONWARNINGS="error")
    return subprocess.run([sys.executable, "-m", "invpend_mj", *args], capture_output=True,
                          text=True, cwd=cwd or tempfile.gettempdir(), env=env, timeout=300)


@pytest.fixture
def write_xml(tmp_path):
    """Write an MJCF text to a file in tmp_path and return its path."""
    def write(text: str, name: str = "model.xml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write
