"""LQR state feedback (beyond the documents): a user's first alternative to pole placement."""

from __future__ import annotations

import numpy as np

from invpend_mj.linear.analytic import LinearModel

from .checks import DesignError, check_controllable
from .law import StateFeedback


def default_q(states: tuple[str, ...]) -> dict[str, float]:
    """Return the default state weights (per SI unit squared): 1 on x, 10 on each angle (theta, or a chain's
    theta_k), 0.1 on each velocity."""
    return {s: 0.1 if s.endswith("_dot") else 1.0 if s == "x" else 10.0 for s in states}


DEFAULT_R = 0.01
"""Default input weight, 1/N^2."""


def lqr(plant: LinearModel, *, q: dict[str, float] | None = None, r: float = DEFAULT_R) -> StateFeedback:
    """Return K minimising the integral of x'Qx + r u^2 (Q = diag(q) by state name); apply u = -K x.

    ``q`` names the weights to change: a state it does not name keeps its default weight (:func:`default_q`), so
    ``q={"theta": 10}`` is the default Q with theta's 10, never a zero weight on the cart (which would leave it
    wherever the pendulum's recovery takes it)."""
    unknown = set(q or {}) - set(plant.states)
    if unknown:
        raise DesignError(f"LQR weights for unknown states {sorted(unknown)}; states: {list(plant.states)}")
    q = default_q(plant.states) | dict(q or {})
    weights = np.array([q[s] for s in plant.states])
    if np.any(weights < 0) or r <= 0:
        raise DesignError(f"LQR weights q = {q}, r = {r}: expected q >= 0 and r > 0")
    check_controllable(plant.A, plant.B, plant.states)
    import control  # here: the command line starts without python-control

    try:
        K, _, _ = control.lqr(plant.A, plant.B[:, [0]], np.diag(weights), np.array([[r]]))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise DesignError(
            f"LQR weights q = {q}, r = {r}: the Riccati equation has no stabilising solution "
            f"({' '.join(str(exc).split())}); use weights nearer 1"
        ) from None
    law = StateFeedback(
        "lqr", plant.states, np.asarray(K)[0], law="u = -K x (LQR)", reference_unit="m", gains={"q": q, "r": r}
    )
    return law.with_poles(plant)
