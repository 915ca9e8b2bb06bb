"""What drives a run besides the law: the reference, pushes (disturbances) and sensor noise.

Units and signs: invpend_mj.conventions. Times in s; forces in N along +x; impulses in N s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from invpend_mj.conventions import STATES
from invpend_mj.errors import InputError
from invpend_mj.inputs.checks import pairs

IMPULSE_WIDTH = 0.01
"""Duration over which an impulse's force is spread, s (a short push, as the 1973 rig's)."""

MAX_PUSH = 1e12
"""Largest |SIZE| of a push, N s or N: keeps its force (an impulse's SIZE / width) and the linear
twin's response finite (1e308 N s over 10 ms is an infinite force); real pushes are far below."""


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

    def force(self, k: np.ndarray, h: float) -> np.ndarray:
        """Return the force, N, held over each physics step ``k`` (an array of step numbers; steps of ``h`` s
        from t = 0).

        An impulse covers round(width / h) steps (at least one) from step round(t / h), at
        size / (steps h) N, so the impulse delivered is exactly ``size`` N s.
        """
        k0 = round(self.t / h)
        if self.kind == "impulse":
            n = max(1, round(self.width / h))
            return np.where((k >= k0) & (k < k0 + n), self.size / (n * h), 0.0)
        return np.where(k >= k0, self.size, 0.0)


@dataclass(frozen=True)
class Noise:
    """Zero-mean Gaussian noise added to the measured states, std per state (SI units)."""

    std: dict[str, float] = field(default_factory=dict)

    def vector(self, states: tuple[str, ...] = STATES) -> np.ndarray:
        """Return the std of each of ``states`` (a plant's ``state_names``), or raise InputError naming a
        noisy state that is not among them."""
        unknown = [name for name in self.std if name not in states]
        if unknown:
            raise InputError(f"--noise: unknown state {unknown[0]!r} (states: {', '.join(states)})")
        return np.array([self.std.get(s, 0.0) for s in states])

    def stream(self, seed: int, states: tuple[str, ...] = STATES) -> Callable[[int], np.ndarray]:
        """Return a draw of the next m samples, (m x len(states)), from a generator seeded by ``seed``:
        consecutive draws give the same numbers however they are split, so a run and its linear twin,
        each drawing block by block, read the same noise."""
        rng, std = np.random.default_rng(seed), self.vector(states)
        return lambda m: rng.normal(size=(m, len(std))) * std


@dataclass(frozen=True)
class Block:
    """A run's inputs over physics steps k0 <= k < k1 (k0 a control instant): ``r`` and ``noise`` at the
    control instants among them (r in the law's unit; noise None if the run has none), ``push`` the
    force on the cart and at the pendulum at each step (None if the run has no pushes)."""

    r: np.ndarray
    noise: np.ndarray | None
    push: dict[str, np.ndarray] | None


class Inputs:
    """What a run is given, block by block (so that its memory does not grow with its duration)."""

    def __init__(
        self, reference: Reference, disturbances: tuple[Disturbance, ...], noise, seed: int, h, nc, states=STATES
    ):
        self.reference, self.disturbances, self.h, self.nc = reference, disturbances, h, nc
        self.draw = noise.stream(seed, states) if noise is not None else None

    def block(self, k0: int, k1: int) -> Block:
        """Return the inputs of steps k0..k1-1 (blocks asked for in order, k0 a whole number of control periods)."""
        j = np.arange(k0 // self.nc, -(-k1 // self.nc))
        push = None
        if self.disturbances:
            k = np.arange(k0, k1)
            push = {"cart": np.zeros(k1 - k0), "pendulum": np.zeros(k1 - k0)}
            for d in self.disturbances:
                push[d.target] += d.force(k, self.h)
        noise = self.draw(len(j)) if self.draw is not None else None
        return Block(self.reference(j * (self.nc * self.h)), noise, push)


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
    """Parse ``STATE=STD,...`` (e.g. "theta=0.001,x=0.0005"), std in the state's SI unit, each state once, in the
    table's range (invpend_mj.inputs.table; the states are the plant's: :meth:`Noise.vector` names one that is not)."""
    return Noise(pairs("--noise", text))
