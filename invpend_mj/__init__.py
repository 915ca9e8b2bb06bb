"""invpend-mj: three classic inverted-pendulum documents as checkable MuJoCo simulations."""

from importlib.metadata import PackageNotFoundError, version

from . import gl_backend

# Off-screen rendering through EGL (Mesa's software EGL on a CPU-only machine, a GPU's EGL
# where there is one) unless the user chose a backend; MuJoCo reads it when it is imported.
gl_backend.choose()

try:
    __version__ = version("invpend-mj")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
