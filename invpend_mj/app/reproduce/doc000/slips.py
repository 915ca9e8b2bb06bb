"""Document 000's equation slips solved here: eq (5) printed without eq (3)-(4)'s sin theta on its theta_dot^2 term."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from invpend_mj.documents.doc000 import PARAMS


def eq5_slip_deg(P: float, D: float, t: np.ndarray, U: float) -> float:
    """Return the largest |theta| difference, deg, between eqs (5)-(6) with their theta_dot^2 term as printed
    (m l theta_dot^2) and as eqs (3)-(4) give it (m l theta_dot^2 sin theta), for the step U under the PD u = U - P
    theta - D theta_dot: M = 0 and b = 0 (section 3), so m x'' = u - m l (theta'' cos - theta_dot^2 s) and
    (I + m l^2 sin^2) theta'' = m g l sin - l cos (u + m l theta_dot^2 s), s = 1 or sin theta."""
    m, l, I, gravity = PARAMS.m, PARAMS.l, PARAMS.I, PARAMS.g

    def f(_, y, printed: bool):
        th, thd = y
        sn, cs = math.sin(th), math.cos(th)
        u = U - P * th - D * thd
        s = 1.0 if printed else sn
        return [thd, (m * gravity * l * sn - l * cs * (u + m * l * thd**2 * s)) / (I + m * l * l * sn * sn)]

    theta = [
        solve_ivp(f, (0.0, t[-1]), [0.0, 0.0], t_eval=t, args=(p,), rtol=1e-10, atol=1e-13, method="DOP853").y[0]
        for p in (True, False)
    ]
    return float(np.degrees(np.abs(theta[0] - theta[1])).max())
