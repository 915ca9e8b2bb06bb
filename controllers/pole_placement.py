"""State feedback of doc 002 (002_48d7415e9a048277.txt): pole placement, reference scaling, integral action."""

from __future__ import annotations

import numpy as np

from invpend_mj.documents.doc002 import TASK2_POLES, TASK3_POLES
from invpend_mj.linear.analytic import LinearModel

from .checks import DesignError, check_controllable, check_poles
from .law import StateFeedback


def place(A: np.ndarray, B: np.ndarray, poles, states: tuple[str, ...]) -> np.ndarray:
    """Return K such that A - B K has eigenvalues ``poles``; apply u = -K x.

    Single input: Ackermann's formula (``control.acker``), which places repeated poles, as
    Task 3's double pole needs (``scipy``'s place_poles cannot for a single input).
    """
    p = check_poles(poles, A.shape[0])
    if B.shape[1] != 1:
        raise DesignError(f"pole placement here is single-input; B has {B.shape[1]} columns")
    check_controllable(A, B, states)
    import control  # here: the command line starts without python-control

    return np.real(np.atleast_2d(control.acker(A, B, p)))[0]


def pole_placement(
    plant: LinearModel, poles=TASK2_POLES, *, setpoint_state: str | None = None, name: str = "pole-placement"
) -> StateFeedback:
    """Design Task 2's u = -K x (eqs (2.18)-(2.21)), with reference scaling if asked.

    Parameters
    ----------
    plant
        Linear model (analytic or MuJoCo-linearised), input u in N.
    poles
        Closed-loop poles, 1/s.
    setpoint_state
        If given (``"x"``), scale the reference by eq (2.26) so that the state settles at r:
        u = -K x + (K x_f + u_f) r with (x_f, u_f) = [[A, B], [C', 0]]^-1 (0, ..., 0, 1).
    """
    K = place(plant.A, plant.B, poles, plant.states)
    k_r, law = 0.0, "u = -K x (eq (2.18))"
    gains: dict[str, object] = {"K": dict(zip(plant.states, K.tolist()))}
    if setpoint_state is not None:
        n = len(plant.states)
        C = np.zeros((1, n))
        C[0, plant.states.index(setpoint_state)] = 1.0
        sol = np.linalg.solve(np.block([[plant.A, plant.B], [C, np.zeros((1, 1))]]), np.r_[np.zeros(n), 1.0])
        k_r = float(K @ sol[:n] + sol[n])
        law = "u = -K x + (K x_f + u_f) r (eqs (2.18), (2.26))"
        gains["reference_scale_N_per_m"] = k_r
    return StateFeedback(name, plant.states, K, k_r=k_r, law=law, reference_unit="m", gains=gains).with_poles(plant)


def pole_placement_integral(
    plant: LinearModel, poles=TASK3_POLES, *, integral_of: str = "x", name: str = "pole-placement-integral"
) -> StateFeedback:
    """Design Task 3's u = -K x + k_I xi, xi' = r - x (eqs (2.27)-(2.38)).

    Places the poles of the augmented A' = [[A, 0], [-C, 0]], B' = [B; 0] with
    K' = [K, -k_I] (eq (2.37)).
    """
    n = len(plant.states)
    C = np.zeros((1, n))
    C[0, plant.states.index(integral_of)] = 1.0
    Aa = np.block([[plant.A, np.zeros((n, 1))], [-C, np.zeros((1, 1))]])
    Ba = np.vstack([plant.B[:, [0]], [[0.0]]])
    Kp = place(Aa, Ba, poles, plant.states + ("xi",))
    K, k_i = Kp[:n], float(-Kp[n])
    gains = {"K": dict(zip(plant.states, K.tolist())), "k_I_N_per_ms": k_i}
    law = StateFeedback(
        name,
        plant.states,
        K,
        k_i=k_i,
        integral_of=integral_of,
        law="u = -K x + k_I xi, xi' = r - x (eqs (2.27), (2.38))",
        reference_unit="m",
        gains=gains,
    )
    return law.with_poles(plant)
