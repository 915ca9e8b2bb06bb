"""Shared helpers: inline foreign MJCF files and the CLI run as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m invpend_mj ARGS`` in a subprocess, as a user would, and return it."""
    env = dict(os.environ, PYTHONWARNINGS="error")
    return subprocess.run([sys.executable, "-m", "invpend_mj", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=300)


@pytest.fixture
def write_xml(tmp_path):
    """Write an MJCF text to a file in tmp_path and return its path."""
    def write(text: str, name: str = "model.xml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write
