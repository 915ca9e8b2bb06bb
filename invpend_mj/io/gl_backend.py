"""Which OpenGL backend a renderer uses (``MUJOCO_GL``), and what to do when it cannot.

Importing the package sets nothing. The backend is chosen when a renderer is made
(:func:`backend`): the user's ``MUJOCO_GL`` if set, else egl on Linux (off-screen: Mesa's
software EGL on a CPU-only machine, a GPU's EGL where there is one), else MuJoCo's platform
default. MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is imported, to pick
``mujoco.GLContext`` (glfw's when it is unset, which needs a display); so the renderer makes its
context from the chosen backend's own module (``mujoco.egl``, ``mujoco.osmesa``, ``mujoco.glfw``),
which works whatever was chosen then (invpend_mj.io.frames). A backend's library is loaded first
(:func:`unloadable`), so that one that is missing (no Mesa EGL, no OSMesa) is one line saying what
to install, not PyOpenGL's error. This module imports nothing from MuJoCo.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
"""Backend -> the library (as ``ctypes.util.find_library`` names it) that PyOpenGL loads for it."""
MODULES = ("egl", "osmesa", "glfw")
"""The backends whose GL context a renderer makes from MuJoCo's module of that name (``mujoco.egl``)."""


def backend() -> str:
    """Return the backend a renderer made now uses: ``MUJOCO_GL`` as the user set it, else "egl" on Linux, else ""
    (MuJoCo's platform default; elsewhere MuJoCo refuses "egl")."""
    chosen = os.environ.get("MUJOCO_GL", "").lower().strip()
    return chosen or ("egl" if sys.platform.startswith("linux") else "")


def unloadable(name: str) -> str | None:
    """Return why the library of backend ``name`` does not load, or None if it loads (or needs none)."""
    lib = LIBRARIES.get(name)
    if lib is None:
        return None
    found = ctypes.util.find_library(lib)
    try:
        if found is None:
            raise OSError(f"lib{lib} not found")
        ctypes.CDLL(found)
    except OSError as exc:
        return " ".join(str(exc).split())
    return None


def hint(name: str) -> str:
    """Return what to install or set when the backend ``name`` cannot render."""
    return {
        "egl": "install Mesa's EGL (Debian: libegl1 libegl-mesa0) or set MUJOCO_GL=osmesa with Debian's libosmesa6",
        "osmesa": "install Debian's libosmesa6, or set MUJOCO_GL=egl (Mesa's EGL: libegl-mesa0)",
        "glfw": "run with a display, or set MUJOCO_GL=egl for off-screen rendering",
    }.get(name, "set MUJOCO_GL=egl")


def failure(what: str, exc: BaseException | str) -> str:
    """Return the one-line message for backend failure ``what`` caused by ``exc``."""
    detail = " ".join(str(exc).split())[:200] or type(exc).__name__
    name = backend()
    return f"MUJOCO_GL={name}: {what} ({detail}); {hint(name)}"
