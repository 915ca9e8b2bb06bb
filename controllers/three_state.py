"""Three-state feedback of doc 001 (001_2b71566d0b29e135.txt), chapters V and VII.

Law (Figure 5, eq (29)): u = C (r - H1 theta - H2 theta_dot - H3 x_dot), u in N, r in
1/s^2 (C r is a force; with C = -m1 l the closed loop theta/r is exactly
s / ((s + z)(s^2 + 2 xi omega_n s + omega_n^2)), eqs (32), (35)).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from invpend_mj import units
from invpend_mj.documents.doc001 import SPEC
from invpend_mj.linear.analytic import LinearModel

from .checks import DesignError, check_controllable
from .law import StateFeedback

STATES = ("theta", "theta_dot", "x_dot")
"""Doc 001's states z1, z2, z3 (eq (27))."""


def target_polynomial(z: float, omega_n: float, xi: float) -> np.ndarray:
    """Return s^3 + a s^2 + b s + c of eq (33).

    a = 2 xi omega_n + z, b = omega_n^2 + 2 xi omega_n z, c = z omega_n^2.
    """
    return np.array([1.0, 2 * xi * omega_n + z, omega_n**2 + 2 * xi * omega_n * z, z * omega_n**2])


def three_state(
    plant: LinearModel,
    *,
    z: float = SPEC["z"],
    omega_n: float = SPEC["omega_n"],
    xi: float = SPEC["xi"],
    C: float | None = None,
) -> StateFeedback:
    """Design H1, H2, H3 (and C) of eqs (36a)-(36c) on any cart-pendulum model.

    The gains match the characteristic polynomial of A - B C H on (theta, theta_dot, x_dot)
    to eq (33) (eq (36) is this match written out for the thesis's model). C defaults to the
    thesis's choice -m1 l, read off the model as 1 / B[theta_dot] (B[theta_dot] = -1/(m1 l)
    for a point bob), which makes the closed loop's numerator exactly s.
    """
    if min(z, omega_n, xi) <= 0:
        raise DesignError(f"z = {z}, omega_n = {omega_n}, xi = {xi}: expected all > 0")
    H, C = gains_for(plant, target_polynomial(z, omega_n, xi), C)
    law = law_from_gains(plant, H, C, name="three-state")
    return replace(law, gains={**law.gains, "thesis_units": to_thesis_units(H, C)})


def gains_for(plant: LinearModel, targets: np.ndarray, C: float | None = None) -> tuple[np.ndarray, float]:
    """Return the SI gains H (one row per target, or a vector for one) whose closed loop A - B C H on (theta,
    theta_dot, x_dot) has each characteristic polynomial of ``targets`` (rows s^3 + a s^2 + b s + c), and C
    (default -m1 l, :func:`three_state`). The polynomial is affine in H: one linear solve for all targets."""
    sub = plant.subset(STATES)
    A, B = sub.A, sub.B[:, [0]]
    check_controllable(A, B, STATES)
    if C is None:
        C = 1.0 / float(B[STATES.index("theta_dot"), 0])
    base = np.poly(A)
    cols = []
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        cols.append(np.poly(A - B @ (C * e)[None, :]) - base)
    M = np.array(cols).T[1:]
    H = np.linalg.solve(M, (np.atleast_2d(targets) - base)[:, 1:].T).T
    return (H[0] if np.ndim(targets) == 1 else H), C


def to_thesis_units(H: np.ndarray, C: float) -> dict[str, float]:
    """Return H1 (1/s^2), H2 (1/s), H3 (1/(ft s)) and C (lbf s^2) from SI (1/(m s), N s^2)."""
    return {"H1": float(H[0]), "H2": float(H[1]), "H3": float(H[2]) * units.FOOT_M, "C": C / units.LBF_N}


def from_thesis_units(g: dict[str, float]) -> tuple[np.ndarray, float]:
    """Return (H in SI, C in N s^2) from thesis-unit gains (keys H1, H2, H3, C)."""
    return np.array([g["H1"], g["H2"], g["H3"] / units.FOOT_M]), g["C"] * units.LBF_N


def law_from_gains(plant: LinearModel, H: np.ndarray, C: float, name: str = "three-state-printed") -> StateFeedback:
    """Return the law u = C (r - H z) for given SI gains (e.g. the thesis's printed ones)."""
    K = np.zeros(len(plant.states))
    for s, h in zip(STATES, H):
        K[plant.states.index(s)] = C * h
    return StateFeedback(
        name,
        plant.states,
        K,
        k_r=C,
        reference_unit="1/s^2",
        law="u = C (r - H1 theta - H2 theta_dot - H3 x_dot)",
        gains={"H1_per_s2": H[0], "H2_per_s": H[1], "H3_per_ms": H[2], "C_Ns2": C},
    ).with_poles(plant)
