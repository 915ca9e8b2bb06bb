"""PD regulator of doc 000 (000_d482e6076fd8546b.txt); its force's nozzle allocation is the plant's.

Law (eqs (16)-(19)): Z = U - (P theta + D theta_dot), Z the lateral force on the pivot
(N, along +x), U the reference force input (N). Closed loop (eq (19)):
theta/U = K / (s^2 + K D s + (P K + omega0^2)), matched to s^2 + 2 omega_z s + omega_z^2.
"""

from __future__ import annotations

import math

import numpy as np

from invpend_mj.documents.doc000 import OMEGA_Z
from invpend_mj.linear.analytic import LinearModel

from .checks import DesignError
from .law import StateFeedback


def pd_gains(K: float, omega0_sq: float, omega_z: float = OMEGA_Z) -> tuple[float, float]:
    """Return (P, D) placing both closed-loop poles of eq (19) at -omega_z.

    From K D = 2 omega_z and P K + omega0^2 = omega_z^2. With K = -l/I and
    omega0^2 = -g m l/I (eq (15)) this is eq (20): P = -(I/l omega_z^2 + m g),
    D = -2 I/l omega_z. P in N/rad, D in N s/rad.
    """
    if K == 0 or not math.isfinite(K):
        raise DesignError(f"plant gain K = {K}: the force does not reach theta")
    if omega_z <= 0:
        raise DesignError(f"omega_z = {omega_z} rad/s: expected > 0")
    return (omega_z**2 - omega0_sq) / K, 2 * omega_z / K


def pd_aircraft(plant: LinearModel, omega_z: float = OMEGA_Z) -> StateFeedback:
    """Design the PD of eq (20) on any cart-pendulum model (its theta rows give K, omega0^2).

    K and omega0^2 are read off the model's theta_dot row: theta'' = -omega0^2 theta + K u
    (exact for the massless-cart aircraft; for a cart with mass the x states stay free).
    """
    i, j = plant.states.index("theta_dot"), plant.states.index("theta")
    K, omega0_sq = float(plant.B[i, 0]), float(-plant.A[i, j])
    P, D = pd_gains(K, omega0_sq, omega_z)
    gains = np.array([0.0 if s not in ("theta", "theta_dot") else (P if s == "theta" else D) for s in plant.states])
    law = StateFeedback(
        "pd-aircraft",
        plant.states,
        gains,
        k_r=1.0,
        law="Z = U - (P theta + D theta_dot) (eqs (16)-(19))",
        reference_unit="N",
        gains={
            "P_N_per_rad": P,
            "D_Ns_per_rad": D,
            "omega_z_radps": omega_z,
            "K_rad_per_Ns2": K,
            "omega0_sq_per_s2": omega0_sq,
            "theta_ss_rad_per_N": theta_ss_per_newton(K, omega0_sq, P),
            "t_r_s": settling_estimate(omega_z),
        },
    )
    return law.with_poles(plant)


def theta_ss_per_newton(K: float, omega0_sq: float, P: float) -> float:
    """Return theta(inf)/U of eq (21), rad/N: K / (P K + omega0^2) (= -l/(I omega_z^2))."""
    return K / (P * K + omega0_sq)


def settling_estimate(omega_z: float) -> float:
    """Return t_r = 7/omega_z, s: doc 000's approximate time of regulation (after eq (21))."""
    return 7.0 / omega_z
