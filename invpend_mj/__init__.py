"""invpend-mj: three classic inverted-pendulum documents as checkable MuJoCo simulations."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("invpend-mj")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
