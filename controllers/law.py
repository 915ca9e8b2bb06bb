"""The one control law every design returns: linear state feedback with a reference.

    u = -K x + k_r r + k_i xi,     xi' = r - y_i      (y_i: the state ``integral_of``)

with x the named states of the linear model it was designed on (invpend_mj.conventions),
r the reference (its unit is the law's ``reference_unit``) and u the force on the cart
along +x, N. Each design says how its document writes the law, e.g. doc 000's
Z = U - (P theta + D theta_dot) is K = (0, P, 0, D) over (x, theta, x_dot, theta_dot) and
k_r = 1. The same object drives a MuJoCo run (``command``) and a python-control
simulation (``closed_loop``), so the two can be compared.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from invpend_mj.linear.analytic import LinearModel

if TYPE_CHECKING:
    import control


@dataclass(frozen=True)
class StateFeedback:
    """A designed law u = -K x + k_r r + k_i xi with its provenance.

    Attributes
    ----------
    name : str
        Controller name (``invpend design --controller NAME``).
    states : tuple of str
        Names of the states K multiplies, in order.
    K : numpy.ndarray
        (n,) feedback gains, N per unit of each state.
    k_r : float
        Reference gain, N per unit of reference.
    k_i : float
        Integral gain, N per (m s) of integrated error of ``integral_of``; 0 for none.
    integral_of : str or None
        State whose error r - y is integrated (doc 002 eq (2.27): the cart position).
    law : str
        The law as its document writes it, with signs.
    reference_unit : str
        Unit of r.
    poles : tuple of complex
        Closed-loop poles on the design model (for reporting).
    gains : dict
        The document's own gains (e.g. P, D; H1..H3, C) with their units, for reporting.
    """

    name: str
    states: tuple[str, ...]
    K: np.ndarray
    k_r: float = 0.0
    k_i: float = 0.0
    integral_of: str | None = None
    law: str = "u = -K x + k_r r"
    reference_unit: str = "N"
    poles: tuple[complex, ...] = ()
    gains: dict = field(default_factory=dict)

    def command(self, state: Mapping[str, float], reference: float = 0.0, xi: float = 0.0) -> float:
        """Return the force u, N, for the named measured ``state``, reference and integral state."""
        x = np.array([state[s] for s in self.states])
        return float(-self.K @ x + self.k_r * reference + self.k_i * xi)

    def closed_loop(self, plant: LinearModel) -> control.StateSpace:
        """Return the closed loop on a linear plant: input r, outputs (plant states..., u).

        The plant's states are mapped by name; those the law does not read get a zero gain.
        With integral action the state vector is the plant's followed by xi.
        """
        import control  # here: the command line starts without python-control

        K = np.zeros(len(plant.states))
        for s, k in zip(self.states, self.K):
            K[plant.states.index(s)] = k
        B = plant.B[:, [0]]
        n = len(plant.states)
        if self.integral_of is None:
            A = plant.A - B @ K[None, :]
            Br = B * self.k_r
            C = np.vstack([np.eye(n), -K[None, :]])
            D = np.vstack([np.zeros((n, 1)), [[self.k_r]]])
        else:
            c = np.zeros((1, n))
            c[0, plant.states.index(self.integral_of)] = 1.0
            A = np.block([[plant.A - B @ K[None, :], B * self.k_i], [-c, np.zeros((1, 1))]])
            Br = np.vstack([B * self.k_r, [[1.0]]])
            C = np.vstack([np.hstack([np.eye(n), np.zeros((n, 1))]), np.hstack([-K[None, :], [[self.k_i]]])])
            D = np.vstack([np.zeros((n, 1)), [[self.k_r]]])
        outputs = list(plant.states) + ["u"]
        states = list(plant.states) + (["xi"] if self.integral_of else [])
        return control.ss(A, Br, C, D, inputs=["r"], outputs=outputs, states=states)

    def closed_loop_poles(self, plant: LinearModel) -> np.ndarray:
        """Return the sorted closed-loop eigenvalues on ``plant``."""
        return np.sort_complex(np.linalg.eigvals(self.closed_loop(plant).A))

    def with_poles(self, plant: LinearModel) -> StateFeedback:
        """Return this law with ``poles`` set to its closed-loop poles on ``plant``."""
        return replace(self, poles=tuple(self.closed_loop_poles(plant).tolist()))
