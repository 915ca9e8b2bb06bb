"""What the command line imports before it has work to do (issue 31): ``invpend --help``, ``invpend models`` and an
argument error load argparse, the option table, MuJoCo and NumPy, and none of the heavy libraries; each of those
loads where it is used. Read from ``python -X importtime -m invpend_mj ...``, which lists every module the process
imports (``benchmarks/startup.py`` times the same commands)."""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile

import pytest

HEAVY = ("control", "scipy", "matplotlib", "pandas", "pyarrow", "dask", "distributed", "imageio")
IMPORTED = re.compile(r"^import time:\s+\d+ \|\s+\d+ \|\s*([\w.]+)$", re.MULTILINE)

COMMANDS = [
    (["--help"], 0),
    (["models"], 0),
    (["run", "--help"], 0),
    (["run"], 2),  # no MODEL: argparse's error
    (["run", "cartpole_katupitiya", "--controller", "lqr", "--theta0-deg", "ten"], 2),  # not a number
    (["run", "cartpole_katupitiya", "--controller", "lqr", "--duration-s", "-1"], 2),  # outside the table's range
    (["run", "cartpole_katupitiya", "--controller", "lqr", "--fps", "30"], 2),  # an option without the one it needs
    (["nonsense"], 2),  # no such command
]


def imported(args: list[str]) -> tuple[int, set[str]]:
    """Return the exit status of ``python -m invpend_mj ARGS`` and the top-level names of the modules it imported."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "invpend_mj", *args], capture_output=True,
                          text=True, timeout=120, cwd=tempfile.gettempdir())  # the installed package, not ./invpend_mj
    return proc.returncode, {name.split(".")[0] for name in IMPORTED.findall(proc.stderr)}


@pytest.mark.parametrize("args, status", COMMANDS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_the_command_line_imports_no_heavy_library_before_it_has_work(args, status):
    code, names = imported(args)
    assert code == status
    assert {"argparse", "mujoco", "numpy", "invpend_mj"} <= names  # the reading is of the real start-up
    assert not names & set(HEAVY), f"invpend {' '.join(args)} imported {sorted(names & set(HEAVY))}"


def test_a_command_that_designs_a_law_does_import_python_control():
    code, names = imported(["design", "cartpole_katupitiya", "--controller", "lqr"])
    assert code == 0
    assert "control" in names  # the lazy imports are where the work is (and the reading can see them)
