"""Which OpenGL backend MuJoCo renders with (``MUJOCO_GL``), and what to do when it cannot.

:func:`choose` runs when the package is imported, before MuJoCo is: on Linux it sets
``MUJOCO_GL=egl`` unless the user chose a backend. If the chosen backend's library does not
load (no Mesa EGL, no OSMesa), MuJoCo would fail to import at all, and with it every command
that never renders; so the backend is then set to ``disable`` for MuJoCo's import, and the
first render says which backend failed and what to install. This module imports nothing from
MuJoCo, so it can explain a backend that MuJoCo itself fails to load.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
"""Backend -> the library (as ``ctypes.util.find_library`` names it) that PyOpenGL loads for it."""

_chosen = ""
_unloadable: str | None = None


def choose() -> None:
    """Settle the backend: the user's ``MUJOCO_GL``, else egl on Linux; see the module docstring."""
    global _chosen, _unloadable
    if sys.platform.startswith("linux"):  # elsewhere MuJoCo refuses "egl"; its own default stands
        os.environ.setdefault("MUJOCO_GL", "egl")
    _chosen = os.environ.get("MUJOCO_GL", "").lower().strip()
    _unloadable = None
    lib = LIBRARIES.get(_chosen)
    if lib is None:
        return
    found = ctypes.util.find_library(lib)
    try:
        if found is None:
            raise OSError(f"lib{lib} not found")
        ctypes.CDLL(found)
    except OSError as exc:
        _unloadable = " ".join(str(exc).split())
        os.environ["MUJOCO_GL"] = "disable"


def backend() -> str:
    """Return the chosen backend name ("egl", "osmesa", "glfw", ...; "" for MuJoCo's platform default)."""
    return _chosen


def unloadable() -> str | None:
    """Return why the chosen backend's library did not load, or None if it loaded (or needs none)."""
    return _unloadable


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
    return f"MUJOCO_GL={backend()}: {what} ({detail}); {hint(backend())}"
