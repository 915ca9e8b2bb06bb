"""What the cross-checks of analytic against MuJoCo models share (``invpend validate``): results whose JSON
is their fields, the comparison of two linear models, the relative difference of two matrices, poles
sorted, matrices and poles as text."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


class Fields:
    """A result whose JSON is its fields, by name (numpy arrays as lists when written)."""

    def to_json(self) -> dict:
        """Return the result as ``--json`` writes it."""
        return {f.name: getattr(self, f.name) for f in fields(self)}  # type: ignore[arg-type]


def max_rel_diff(reference: np.ndarray, other: np.ndarray) -> float:
    """Return the largest entrywise difference of ``other`` from ``reference``, relative to the matrix's scale
    (the largest |entry| of ``reference``; 1 for a zero matrix).

    Finite-difference noise (about 1e-12 of the scale) on an entry that is zero, or small against the
    rest, then reads as the 1e-12 it is, not as that noise divided by (nearly) zero.
    """
    reference, other = np.asarray(reference, float), np.asarray(other, float)
    scale = float(np.abs(reference).max(initial=0.0)) or 1.0
    return float(np.abs(other - reference).max(initial=0.0) / scale)


def sorted_poles(A: np.ndarray) -> list[complex]:
    eig = np.linalg.eigvals(A)
    return sorted(eig.tolist(), key=lambda z: (round(z.real, 9), z.imag))


def fmt_matrix(M) -> str:
    return "\n".join("    [" + "  ".join(f"{v: .6g}".rjust(13) for v in row) + " ]" for row in np.atleast_2d(M))


def fmt_poles(poles) -> str:
    return ", ".join(f"{p.real:.6g}{p.imag:+.6g}j" if abs(p.imag) > 0 else f"{p.real:.6g}" for p in poles)


@dataclass(frozen=True)
class Comparison(Fields):
    """An analytic linear model beside MuJoCo's: both (A, B) in the named states, their largest relative
    differences (:func:`max_rel_diff`) and both sets of open-loop poles."""

    states: list[str]
    A_analytic: np.ndarray
    A_mujoco: np.ndarray
    B_analytic: np.ndarray
    B_mujoco: np.ndarray
    max_rel_diff_A: float
    max_rel_diff_B: float
    poles_analytic: list[complex]
    poles_mujoco: list[complex]


def comparison(an, lin) -> dict:
    """Return the :class:`Comparison` fields of an analytic model ``an`` and MuJoCo's ``lin`` (LinearModels)."""
    return dict(
        states=list(an.states),
        A_analytic=an.A,
        A_mujoco=lin.A,
        B_analytic=an.B,
        B_mujoco=lin.B,
        max_rel_diff_A=max_rel_diff(an.A, lin.A),
        max_rel_diff_B=max_rel_diff(an.B, lin.B),
        poles_analytic=sorted_poles(an.A),
        poles_mujoco=sorted_poles(lin.A),
    )
