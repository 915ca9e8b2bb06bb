"""Which OpenGL backend MuJoCo renders with (``MUJOCO_GL``), and what to do when it cannot.

The package sets ``MUJOCO_GL=egl`` in ``invpend_mj/__init__.py`` unless the user chose one;
this module imports nothing from MuJoCo, so it can explain a backend that MuJoCo itself
fails to load.
"""

from __future__ import annotations

import os


def backend() -> str:
    """Return the chosen backend name ("egl", "osmesa", "glfw", ...)."""
    return os.environ.get("MUJOCO_GL", "egl").lower()


def hint(name: str) -> str:
    """Return what to install or set when the backend ``name`` cannot render."""
    return {"egl": "install Mesa's EGL (Debian: libegl1 libegl-mesa0) or set MUJOCO_GL=osmesa "
                   "with Debian's libosmesa6",
            "osmesa": "install Debian's libosmesa6, or set MUJOCO_GL=egl (Mesa's EGL: libegl-mesa0)",
            "glfw": "run with a display, or set MUJOCO_GL=egl for off-screen rendering"}.get(
                name, "set MUJOCO_GL=egl")


def failure(what: str, exc: BaseException) -> str:
    """Return the one-line message for backend failure ``what`` caused by ``exc``."""
    detail = " ".join(str(exc).split())[:200] or type(exc).__name__
    return f"MUJOCO_GL={backend()}: {what} ({detail}); {hint(backend())}"
