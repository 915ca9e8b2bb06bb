"""Input checks shared by the designs: each raises DesignError naming the values."""

from __future__ import annotations

import numpy as np

from invpend_mj.errors import InputError
from invpend_mj.linear.pbh import pbh


class DesignError(InputError):
    """A design that cannot be computed from its inputs; the message names the values."""


def check_controllable(A: np.ndarray, B: np.ndarray, states: tuple[str, ...]) -> None:
    """Raise DesignError if (A, B) is not controllable by the PBH test (:func:`pbh`), naming its weakest mode."""
    weakest = pbh(A, B)
    if not weakest.holds:
        raise DesignError(f"(A, B) is not controllable: {weakest.describe(' 1/s')} (states {', '.join(states)})")


def check_poles(poles, n: int) -> np.ndarray:
    """Return the requested poles as an array after checking count, finiteness and conjugates."""
    p = np.asarray(poles, dtype=complex)
    if p.shape != (n,):
        raise DesignError(f"{p.size} poles given ({np.array2string(p)}); the model has {n} states")
    if not np.all(np.isfinite(p)):
        raise DesignError(f"poles {np.array2string(p)} are not all finite")
    for z in p[p.imag != 0]:
        if np.sum(np.isclose(p, np.conj(z), rtol=1e-12, atol=0)) != np.sum(np.isclose(p, z, rtol=1e-12, atol=0)):
            raise DesignError(f"pole {z} has no complex conjugate in {np.array2string(p)}")
    return p


def parse_poles(text: str) -> list[complex]:
    """Parse a comma-separated pole list such as ``-1.25+5j,-1.25-5j,-4.5396,-2.9748``."""
    try:
        return [complex(item.replace(" ", "")) for item in text.split(",") if item.strip()]
    except ValueError:
        raise DesignError(f"--poles {text!r}: expected comma-separated numbers like -1.25+5j,-2") from None
