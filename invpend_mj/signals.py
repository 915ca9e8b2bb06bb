"""What drives a run besides the law: the reference, pushes (disturbances) and sensor noise.

Units and signs: invpend_mj.conventions. Times in s; forces in N along +x; impulses in N s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .conventions import STATES
from .errors import InputError
from .options import pairs

IMPULSE_WIDTH = 0.01
"""Duration over which an impulse's force is spread, s (a short push, as the 1973 rig's)."""

MAX_PUSH = 1e12
"""Largest |SIZE| of a push, N s or N: keeps its force (an impulse's SIZE / width) and the linear
twin's response finite (1e308 N s over 10 ms is an infinite force); real pushes are far below."""
MAX_NOISE = 1e12
"""Largest noise std, SI units: keeps the samples (and the law's force) finite; real sensors are far below."""


@dataclass(frozen=True)
class Reference:
    """A step of the reference r in the law's reference unit (``StateFeedback.reference_unit``):
    r = ``value`` for t >= ``t0`` (s), else 0."""

    value: float = 0.0
    t0: float = 0.0

    kind = "step"
    """What the reference is, in a log's metadata."""

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Return r at the times ``t`` (s), an array of the same shape."""
        return np.where(np.asarray(t, dtype=float) >= self.t0, self.value, 0.0)


@dataclass(frozen=True)
class Disturbance:
    """A push on the cart or at the pendulum's centre of mass, horizontal along +x.

    ``kind`` "impulse": ``size`` N s spread evenly over ``width`` s from ``t``; "step": a
    constant ``size`` N from ``t`` on. ``target`` "cart" or "pendulum".
    """

    kind: str
    target: str
    size: float
    t: float
    width: float = IMPULSE_WIDTH

    def force(self, nsteps: int, h: float) -> np.ndarray:
        """Return the (nsteps,) force, N, held over each physics step of ``h`` s from t = 0.

        An impulse covers round(width / h) steps (at least one) from step round(t / h), at
        size / (steps h) N, so the impulse delivered is exactly ``size`` N s.
        """
        out = np.zeros(nsteps)
        k0 = round(self.t / h)
        if self.kind == "impulse":
            n = max(1, round(self.width / h))
            out[k0 : k0 + n] = self.size / (n * h)
        else:
            out[k0:] = self.size
        return out


@dataclass(frozen=True)
class Noise:
    """Zero-mean Gaussian noise added to the measured states, std per state (SI units)."""

    std: dict[str, float] = field(default_factory=dict)

    def vector(self) -> np.ndarray:
        """Return the (4,) std in the canonical state order."""
        return np.array([self.std.get(s, 0.0) for s in STATES])


def parse_disturbance(text: str) -> Disturbance:
    """Parse ``KIND:TARGET:SIZE:TIME`` (e.g. "impulse:cart:0.5:1.0", "step:pendulum:2:0")."""
    parts = text.split(":")
    usage = (
        f"--disturbance {text!r}: expected KIND:TARGET:SIZE:TIME, KIND impulse (SIZE in N s) "
        f"or step (N), TARGET cart or pendulum, TIME in s, e.g. impulse:cart:0.5:1.0"
    )
    if len(parts) != 4 or parts[0] not in ("impulse", "step") or parts[1] not in ("cart", "pendulum"):
        raise InputError(usage)
    try:
        size, t = float(parts[2]), float(parts[3])
    except ValueError:
        raise InputError(usage) from None
    if not (math.isfinite(size) and math.isfinite(t)) or t < 0:
        raise InputError(f"--disturbance {text!r}: SIZE and TIME must be finite and TIME >= 0")
    if abs(size) > MAX_PUSH:
        raise InputError(
            f"--disturbance {text!r}: |SIZE| {abs(size):g} is past {MAX_PUSH:g} "
            f"({'N s' if parts[0] == 'impulse' else 'N'}), beyond any push the simulation can resolve"
        )
    return Disturbance(parts[0], parts[1], size, t)


def parse_noise(text: str) -> Noise:
    """Parse ``STATE=STD,...`` (e.g. "theta=0.001,x=0.0005"), std in the state's SI unit, each state once."""
    std = pairs("--noise", text, example="theta=0.001,x=0.0005")
    for name, value in std.items():
        if name not in STATES:
            raise InputError(f"--noise {text!r}: unknown state {name!r} (states: {', '.join(STATES)})")
        if value > MAX_NOISE:
            raise InputError(f"--noise {text!r}: std of {name} {value:g} is past {MAX_NOISE:g}")
    return Noise(std)
