"""The PBH test of controllability (and, by duality, observability) on a model of unit scale."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PBH_TOLERANCE = 1e-6
"""A mode counts as controllable (observable) where the PBH test's smallest singular value, relative to the
balanced model's scale (:func:`pbh`), exceeds this: a relative change of the model smaller than it cannot make
the mode uncontrollable, a larger one may. dm_control's cart-pole with 1 to 8 half-metre poles: 0.14 to 6e-3;
two identical decoupled pendulums on one input: 1e-17."""


@dataclass(frozen=True)
class Pbh:
    """The PBH test's weakest mode (:func:`pbh`): its smallest singular value and eigenvalue."""

    sigma: float
    """min over the eigenvalues lambda of the smallest singular value of [A - lambda I, B], A and B balanced and
    each divided by its 2-norm (dimensionless)."""
    eigenvalue: complex
    """The eigenvalue of A where that minimum is, in A's own units."""

    @property
    def holds(self) -> bool:
        """Whether every mode is controllable (or, by duality, observable): sigma > PBH_TOLERANCE."""
        return self.sigma > PBH_TOLERANCE

    def describe(self, unit: str) -> str:
        """Return the weakest mode in words: its singular value and eigenvalue (``unit``: the eigenvalue's)."""
        z = complex(self.eigenvalue)
        value = f"{z.real:.6g}" if z.imag == 0 else f"{z.real:.6g}{z.imag:+.6g}j"
        return (
            f"smallest PBH singular value {self.sigma:.3g} at the eigenvalue {value}{unit}, relative to the "
            f"model's scale: refused at or below {PBH_TOLERANCE:g}"
        )


def pbh(A: np.ndarray, B: np.ndarray) -> Pbh:
    """Return the weakest mode of (A, B) by the PBH test: (A, B) is controllable exactly when [A - lambda I, B]
    has full row rank at every eigenvalue lambda of A; observability of (A, C) is that of (A', C').

    The test is made on a model of unit scale: A and B balanced together (``scipy.linalg.matrix_balance`` of
    [[A, B], [0, 0]]: a diagonal change of the states' and inputs' units, which keeps controllability) and each
    divided by its 2-norm, so the answer does not depend on the units the states are in nor on how fast the
    model is. The smallest singular value is then the relative distance of that mode to an uncontrollable one."""
    import scipy.linalg  # here: the command line starts without scipy

    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    system = np.block([[A, B], [np.zeros((m, n + m))]])
    _, (d, _) = scipy.linalg.matrix_balance(system, permute=False, separate=True)
    dx, du = d[:n], d[n:]
    Ab, Bb = A * dx[None, :] / dx[:, None], B * du[None, :] / dx[:, None]
    scale = np.linalg.norm(Ab, 2)
    An = Ab / scale if scale > 0 else Ab
    Bn = Bb / np.linalg.norm(Bb, 2) if Bb.any() else Bb
    weakest = Pbh(np.inf, 0.0)
    for lam in np.linalg.eigvals(An):
        sigma = float(np.linalg.svd(np.hstack([An - lam * np.eye(n), Bn]), compute_uv=False)[-1])
        if sigma < weakest.sigma:
            weakest = Pbh(sigma, complex(lam * (scale if scale > 0 else 1.0)))
    return weakest
