"""The linear twin of a run: the same law on the linear model, sampled at the run's control instants.

The linear plant (python-control) is discretised by zero-order hold over the control period
(the run holds the command over it too), the law closes the loop in discrete time exactly as
the run evaluates it (u_j = -K (x_j + n_j) + k_r r_j + k_i xi_j, xi_{j+1} = xi_j + T_c
(r_j - y_j)), and pushes enter as their mean force over each period through their own input
columns. The actuator is ideal: no saturation, no rate limit, no nozzle servo.
"""

from __future__ import annotations

import control
import numpy as np

from .analytic import LinearModel
from .controllers import StateFeedback
from .conventions import STATES
from .simulate import RunConfig, RunResult, law_gains

BLOCK = 100_000
"""Control instants per python-control call (bounds the memory of long runs)."""


def twin_response(
    lin: LinearModel, law: StateFeedback, config: RunConfig, result: RunResult, push_columns: dict[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Return the linear twin's t (s), states (STATES names) and u (N) at the control instants.

    Parameters
    ----------
    lin
        Linear plant in STATES with input u (N along +x on the cart).
    push_columns
        "cart" / "pendulum" -> the (4,) input column of a horizontal force (N) there.
    """
    h, nc = result.h, result.control_steps
    tc = h * nc
    t = result["t_s"][::nc]
    n = len(t)
    K = np.array(law_gains(law))
    B = lin.B[:, [0]]
    Bp = np.column_stack([push_columns["cart"], push_columns["pendulum"]])
    plant = control.c2d(control.ss(lin.A, np.hstack([B, Bp]), np.eye(4), np.zeros((4, 3))), tc, "zoh")
    Phi, Gu, Gp = plant.A, plant.B[:, [0]], plant.B[:, 1:]
    c = np.zeros((1, 4))
    if law.integral_of:
        c[0, STATES.index(law.integral_of)] = 1.0
    # z = (x, xi); inputs w = (r, push_cart, push_pendulum, noise x4)
    A = np.block([[Phi - Gu @ K[None, :], Gu * law.k_i], [-tc * c, np.ones((1, 1))]])
    Bw = np.block([[Gu * law.k_r, Gp, -Gu @ K[None, :]], [np.full((1, 1), tc), np.zeros((1, 2)), -tc * c]])
    C = np.block([[np.eye(4), np.zeros((4, 1))], [-K[None, :], np.full((1, 1), law.k_i)]])
    D = np.zeros((5, 7))
    D[4, 0], D[4, 3:] = law.k_r, -K
    sys = control.ss(A, Bw, C, D, dt=tc)
    force = {target: result[f"disturbance_{target}_N"] for target in ("cart", "pendulum")}
    z = np.array([config.initial.get(s, 0.0) for s in STATES] + [0.0])
    outputs = np.empty((5, n))
    # blocks that share their end points, so memory stays bounded on hour-long runs
    for i0 in range(0, max(n - 1, 1), BLOCK):
        i1 = min(i0 + BLOCK, n - 1)
        idx = np.arange(i0, i1 + 1)
        w = np.zeros((7, len(idx)))
        w[0] = config.reference(t[idx])
        for i, target in enumerate(("cart", "pendulum")):
            steps = idx[:, None] * nc + np.arange(nc)[None, :]
            w[1 + i] = np.where(
                steps < len(force[target]), force[target][np.minimum(steps, len(force[target]) - 1)], 0.0
            ).mean(axis=1)
        if result.noise is not None:
            w[3:] = result.noise[idx].T
        with np.errstate(over="ignore", invalid="ignore"):  # a sampled loop that diverges is a result
            resp = control.forced_response(sys, U=w, X0=z) if len(idx) > 1 else None  # T: 0, dt, 2 dt, ...
        if resp is None:
            outputs[:, i0] = C @ z + D @ w[:, 0]
            break
        outputs[:, idx] = resp.outputs
        z = resp.states[:, -1]
    out = {"t": t, "u": outputs[4]}
    out.update({s: outputs[i] for i, s in enumerate(STATES)})
    return out
