"""Analytic linear models of the cart-pendulum, from the documents' linearised equations.

The general case (cart friction b, pendulum inertia I about its centre of mass, hinge
friction c) linearised about upright, theta = 0:

    (M + m) x'' + b x' + m l theta''               = u      doc 000 eq (7), doc 001 eq (25)
    m l x'' + (I + m l^2) theta'' + c theta' - m g l theta = 0   doc 000 eq (8), 001 eq (24)

Doc 002 eq (2.8) is the case I = b = c = 0; doc 000 eqs (12)-(15) the case b = c = 0 and,
for the aircraft, M = 0 exactly (eq (13)). Units, signs and state order:
invpend_mj.conventions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from invpend_mj.conventions import INPUT, STATES
from invpend_mj.errors import InputError
from invpend_mj.params import PlantParams

if TYPE_CHECKING:
    import control


@dataclass(frozen=True)
class LinearModel:
    """Continuous-time linear model dx/dt = A x + B u with named states and inputs.

    Attributes
    ----------
    A : numpy.ndarray
        (n x n) state matrix, SI units of the named states.
    B : numpy.ndarray
        (n x k) input matrix.
    states : tuple of str
        Names of the n states, in order (canonical order: invpend_mj.conventions.STATES).
    inputs : tuple of str
        Names of the k inputs; "u" is the force on the cart along +x, N.
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple[str, ...] = STATES
    inputs: tuple[str, ...] = (INPUT,)

    def ss(self, outputs: tuple[str, ...] = ("x", "theta")) -> control.StateSpace:
        """Return the python-control state space whose outputs are the named states."""
        import control  # here: the command line starts without python-control

        C = np.zeros((len(outputs), len(self.states)))
        for row, name in enumerate(outputs):
            C[row, self.states.index(name)] = 1.0
        return control.ss(
            self.A,
            self.B,
            C,
            np.zeros((len(outputs), len(self.inputs))),
            states=list(self.states),
            inputs=list(self.inputs),
            outputs=list(outputs),
        )

    def subset(self, states: tuple[str, ...]) -> LinearModel:
        """Return the model on a subset of its states, e.g. doc 001's (theta, theta_dot, x_dot).

        The dropped states must not drive the kept ones (their columns of A are zero on the
        kept rows), else the reduced model would be wrong.
        """
        keep = [self.states.index(s) for s in states]
        drop = [i for i in range(len(self.states)) if i not in keep]
        coupling = self.A[np.ix_(keep, drop)]
        if np.any(coupling != 0):
            raise InputError(
                f"cannot drop states {[self.states[i] for i in drop]}: they drive "
                f"{list(states)} (A block {coupling.tolist()})"
            )
        return LinearModel(self.A[np.ix_(keep, keep)], self.B[keep], tuple(states), self.inputs)


def state_space(p: PlantParams) -> LinearModel:
    """Return the linear model (A, B) of the cart-pendulum at upright, states STATES, input u in N.

    Solves the two linear equations of the module docstring for x'' and theta''; with
    Delta = (M + m)(I + m l^2) - (m l)^2 (= m I exactly when M = 0, doc 000 eq (13)).
    """
    M, m, l, I, b, g, c = p.M, p.m, p.l, p.I, p.b, p.g, p.c
    J = I + m * l**2
    delta = (M + m) * J - (m * l) ** 2
    # x''     = [ J (u - b x') - m l (m g l theta - c theta') ] / delta
    # theta'' = [ -m l (u - b x') + (M + m)(m g l theta - c theta') ] / delta
    A = np.array(
        [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, -(m * l) * m * g * l / delta, -J * b / delta, m * l * c / delta],
            [0.0, (M + m) * m * g * l / delta, m * l * b / delta, -(M + m) * c / delta],
        ]
    )
    B = np.array([[0.0], [0.0], [J / delta], [-m * l / delta]])
    return LinearModel(A + 0.0, B + 0.0)  # + 0.0 turns -0.0 into 0.0 for printing


def _characteristic(p: PlantParams) -> np.ndarray:
    """Return D1(s) with D(s) = s D1(s) the determinant of the Laplace-transformed equations."""
    M, m, l, I, b, g, c = p.M, p.m, p.l, p.I, p.b, p.g, p.c
    J = I + m * l**2
    delta = (M + m) * J - (m * l) ** 2
    return np.array([delta, (M + m) * c + b * J, b * c - (M + m) * m * g * l, -b * m * g * l])


def _monic(num: np.ndarray, den: np.ndarray) -> control.TransferFunction:
    import control  # here: the command line starts without python-control

    return control.tf(np.asarray(num, float) / den[0], np.asarray(den, float) / den[0])


def tf_theta_u(p: PlantParams) -> control.TransferFunction:
    """Return theta(s)/U(s), rad/N, in lowest terms and monic denominator.

    -m l s / D1(s): doc 001's open-loop transfer function under eq (27) (I = c = 0) and, for
    b = 0, where one more s cancels, doc 000 eq (12) and doc 002 eq (2.12).
    """
    D1 = _characteristic(p)
    num = np.array([-p.m * p.l, 0.0])
    if D1[-1] == 0.0:  # b = 0: s divides D1 too
        num, D1 = num[:-1], D1[:-1]
    return _monic(num, D1)


def tf_x_u(p: PlantParams) -> control.TransferFunction:
    """Return X(s)/U(s), m/N: ((I + m l^2) s^2 + c s - m g l) / (s D1(s)), monic denominator."""
    J = p.I + p.m * p.l**2
    num = np.array([J, p.c, -p.m * p.g * p.l])
    den = np.polymul(_characteristic(p), [1.0, 0.0])
    while den[-1] == 0.0 and num[-1] == 0.0:  # no cancellation expected; kept general
        num, den = num[:-1], den[:-1]
    return _monic(num, den)


def pendulum_gain_and_frequency(p: PlantParams) -> tuple[float, float]:
    """Return (K, omega0^2) of doc 000 eq (14), theta/U = K / (s^2 + omega0^2).

    K in rad/(N s^2), omega0^2 in 1/s^2; from eq (12) for any M, eq (15) (K = -l/I,
    omega0^2 = -g m l / I) when M = 0. Needs b = c = 0, where the model is second order.
    """
    if p.b != 0 or p.c != 0:
        raise InputError(f"eq (14) needs b = c = 0 (got b = {p.b}, c = {p.c})")
    tf = tf_theta_u(p)
    num, den = tf.num[0][0], tf.den[0][0]
    return float(num[-1]), float(den[-1])
