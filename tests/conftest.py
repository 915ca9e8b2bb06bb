"""Shared helpers: inline foreign MJCF files and the CLI run as a user runs it."""

from __future__ import annotations

import contextlib
import fcntl
import io
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np
import pytest


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m invpend_mj ARGS`` in a subprocess, as a user would, and return it.

    It runs outside the repository (default: the system's temporary folder), so it uses the
    installed package, as a user's shell does, not the source tree on the current folder.
    """
    env = dict(os.environ, PYTHONWARNINGS="error")
    return subprocess.run([sys.executable, "-m", "invpend_mj", *args], capture_output=True,
                          text=True, cwd=cwd or tempfile.gettempdir(), env=env, timeout=300)


def in_process(*args: str) -> subprocess.CompletedProcess:
    """Run ``invpend ARGS`` through ``main`` in this process and return what :func:`run_cli` returns: for tests
    whose subject is a command's answer, not the process (no interpreter start, no imports again)."""
    from invpend_mj.app.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as e:  # argparse's own exits
            code = e.code if isinstance(e.code, int) else 2
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def report(request, tmp_path_factory):
    """The whole ``invpend reproduce`` (videos too) into a new folder, run once for every test that reads it: once per
    test session, whatever the number of pytest-xdist workers (the first to need it runs it, under a lock on a file
    all of them share; the others wait for it and read the same folder)."""
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if hasattr(request.config, "workerinput") else base  # a worker's basetemp is popen-gwN
    out = shared / "reproduce" / "report"
    out.parent.mkdir(exist_ok=True)
    with open(shared / "reproduce.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (out / "results.json").is_file():
            r = run_cli("reproduce", "--out", str(out), "--quiet")
            assert r.returncode == 0, r.stderr
            assert str(out) in r.stdout
    return out


@pytest.fixture
def write_xml(tmp_path):
    """Write an MJCF text to a file in tmp_path and return its path."""
    def write(text: str, name: str = "model.xml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


KATUPITIYA_XML = Path(__file__).resolve().parents[1] / "models" / "cartpole_katupitiya.xml"


@pytest.fixture
def katupitiya(tmp_path):
    """Write doc 002's bundled model with text edits (old -> new, each must match) and return its path."""
    def variant(*edits: tuple[str, str], name: str = "variant.xml") -> Path:
        text = KATUPITIYA_XML.read_text()
        for old, new in edits:
            assert old in text, old
            text = text.replace(old, new)
        path = tmp_path / name
        path.write_text(text)
        return path
    return variant


def tree(folder: Path) -> dict[str, tuple[int, bytes | str]]:
    """Return every entry under ``folder`` (relative path -> (mode, bytes of a file, or a link's target))."""
    out = {}
    for path in sorted(folder.rglob("*")):
        st = path.lstat()
        if path.is_symlink():
            body = os.readlink(path)
        elif path.is_file():
            body = path.read_bytes()
        else:
            body = b""
        out[str(path.relative_to(folder))] = (st.st_mode, body)
    return out


def segmentation(r) -> np.ndarray:
    """Return the (height x width) id of the geom a FrameRenderer sees at each pixel (-1: background), by
    MuJoCo's segmentation rendering of its scene."""
    flags = r._scene.flags
    flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
    try:
        rgb = r.render().astype(np.int64)
    finally:
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
    segid = rgb[..., 0] + (rgb[..., 1] << 8) + (rgb[..., 2] << 16) - 1
    geoms = -np.ones(r._scene.ngeom + 1, dtype=np.int64)
    for i in range(r._scene.ngeom):
        g = r._scene.geoms[i]
        if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
            geoms[g.segid] = g.objid
    return np.where(segid >= 0, geoms[np.clip(segid, 0, len(geoms) - 1)], -1)


def nonlinear_loop(p, law, x0, *, r: float, duration: float, force_limit: float, dt: float = 1e-5):
    """(t, states) of the documents' nonlinear cart-pendulum (doc 002 eqs (2.6)-(2.7), doc 001's eqs (3)-(4) in SI)
    under the continuous law u = k_r r + k_i xi - K x (xi' = r - x), clipped to the force limit; solve_ivp, rtol
    1e-10, sampled every ``dt`` s (default 10 us). Returns (t, states): an independent reference for MuJoCo's runs."""
    import math

    from scipy.integrate import solve_ivp

    K = np.array([law.K[law.states.index(s)] if s in law.states else 0.0 for s in ("x", "theta", "x_dot", "theta_dot")])

    def f(t, s):
        x, th, xd, thd, xi = s
        u = min(max(law.k_r * r + law.k_i * xi - K @ s[:4], -force_limit), force_limit)
        c = math.cos(th)
        mass = np.array([[p.M + p.m, p.m * p.l * c], [p.m * p.l * c, p.m * p.l ** 2 + p.I]])
        rhs = np.array([u - p.b * xd + p.m * p.l * thd ** 2 * math.sin(th), p.m * p.g * p.l * math.sin(th) - p.c * thd])
        return [xd, thd, *np.linalg.solve(mass, rhs), r - x]

    t = np.linspace(0.0, duration, round(duration / dt) + 1)
    sol = solve_ivp(f, (0.0, duration), [*x0, 0.0], t_eval=t, rtol=1e-10, atol=1e-13, method="DOP853")
    return t, sol.y
