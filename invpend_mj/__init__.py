"""invpend-mj: three classic inverted-pendulum documents as checkable MuJoCo simulations."""

import os
from importlib.metadata import PackageNotFoundError, version

# Off-screen rendering through EGL (Mesa's software EGL on a CPU-only machine, a GPU's EGL
# where there is one) unless the user chose a backend; MuJoCo reads this when it is imported.
os.environ.setdefault("MUJOCO_GL", "egl")

try:
    __version__ = version("invpend-mj")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
