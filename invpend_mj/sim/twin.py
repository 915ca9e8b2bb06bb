"""The linear twin of a run: the same law on the linear model, sampled at the run's control instants.

The linear plant (python-control) is discretised by zero-order hold over the control period
(the run holds the command over it too), the law closes the loop in discrete time exactly as
the run evaluates it (u_j = -K (x_j + n_j) + k_r r_j + k_i xi_j, xi_{j+1} = xi_j + T_c
(r_j - y_j)), and pushes enter as their mean force over each period through their own input
columns. The actuator is ideal: no saturation, no rate limit, no nozzle servo.

With an estimator (invpend_mj.sim.observer) the twin's law reads the observer's estimate x̂, the observer fed
the measured states with the run's noise: z = (x, x̂, xi); its sensors have no counts and no delay (the
linear model of the measurement), and the estimate starts from the noise-free first measurement.

The twin is one of a run's sinks (``invpend_mj.sim.record.Sink``): it reads the record block by block
(the control instants, the pushes, MuJoCo's x and theta), draws the run's noise from the same
seed, steps the linear loop ``BLOCK`` instants per python-control call, and keeps the largest
linear-vs-MuJoCo differences; so its memory does not grow with the run's duration.
"""

from __future__ import annotations

import control
import numpy as np

from invpend_mj.controllers import StateFeedback
from invpend_mj.linear.analytic import LinearModel
from invpend_mj.sim import record
from invpend_mj.sim.simulate import RunConfig
from invpend_mj.sim.steps import law_gains

BLOCK = 10_000
"""Control instants per python-control call (bounds the memory of long runs)."""


class Twin:
    """The linear twin of a run, fed the run's record (``write``), finished by :meth:`finish`.

    Parameters
    ----------
    lin
        Linear plant in the run's states (the plant's ``state_names``) with input u (N along +x on the cart).
    law, config
        The run's law and configuration (initial state, noise and its seed).
    columns, h, nc
        The record's column names, the physics timestep (s) and the physics steps per control period.
    push_columns
        "cart" / "pendulum" -> the (n,) input column of a horizontal force (N) there.
    keep
        Hold the twin's whole response (:meth:`response`); else only the differences.
    """

    def __init__(
        self,
        lin: LinearModel,
        law: StateFeedback,
        config: RunConfig,
        columns: tuple[str, ...],
        h: float,
        nc: int,
        push_columns: dict[str, np.ndarray],
        *,
        keep: bool = False,
    ):
        tc, states = h * nc, lin.states
        n = self.n = len(states)
        K = np.array(law_gains(law, states))
        B = lin.B[:, [0]]
        Bp = np.column_stack([push_columns["cart"], push_columns["pendulum"]])
        plant = control.c2d(control.ss(lin.A, np.hstack([B, Bp]), np.eye(n), np.zeros((n, 3))), tc, "zoh")
        Phi, Gu, Gp = plant.A, plant.B[:, [0]], plant.B[:, 1:]
        c = np.zeros((1, n))
        if law.integral_of:
            c[0, states.index(law.integral_of)] = 1.0
        est = config.estimator
        x0 = np.array([config.initial.get(s, 0.0) for s in states])
        if est is None or est.observer.kind == "none":  # the law reads the (noisy) state
            # z = (x, xi); inputs w = (r, push_cart, push_pendulum, noise x n)
            A = np.block([[Phi - Gu @ K[None, :], Gu * law.k_i], [-tc * c, np.ones((1, 1))]])
            Bw = np.block([[Gu * law.k_r, Gp, -Gu @ K[None, :]], [np.full((1, 1), tc), np.zeros((1, 2)), -tc * c]])
            self.C = np.block([[np.eye(n), np.zeros((n, 1))], [-K[None, :], np.full((1, 1), law.k_i)]])
            self.D = np.zeros((n + 1, n + 3))
            self.D[n, 0], self.D[n, 3:] = law.k_r, -K
            self.z = np.append(x0, 0.0)
        else:  # the law reads the estimate x̂ of the observer: z = (x, x̂, xi), noise on the measured states
            obs = est.observer
            Cm, L = obs.C, obs.L
            F, Bd, Kr = obs.Ad - L @ Cm, obs.Bd, K[None, :]
            zn, z1 = np.zeros((n, n)), np.zeros((1, n))
            A = np.block(
                [[Phi, -Gu @ Kr, Gu * law.k_i], [L @ Cm, F - Bd @ Kr, Bd * law.k_i], [z1, -tc * c, np.ones((1, 1))]]
            )
            Bw = np.block(
                [
                    [Gu * law.k_r, Gp, zn],
                    [Bd * law.k_r, np.zeros((n, 2)), L @ Cm],
                    [np.full((1, 1), tc), np.zeros((1, 2)), z1],
                ]
            )
            self.C = np.block([[np.eye(n), zn, np.zeros((n, 1))], [z1, -Kr, np.full((1, 1), law.k_i)]])
            self.D = np.zeros((n + 1, n + 3))
            self.D[n, 0] = law.k_r
            start = x0 if est.start == "true" else Cm.T @ (Cm @ x0)  # the first measurement, the rest 0
            self.z = np.concatenate([x0, start, [0.0]])
        self.sys = control.ss(A, Bw, self.C, self.D, dt=tc)
        self.nc, self.reference, self.states = nc, config.reference, states
        self.draw = config.noise.stream(config.seed, states) if config.noise is not None else None
        self.angles = n // 2 - 1  # the pendulum's theta, or a chain's link angles: outputs 1 .. angles
        self.at = {"t_s": columns.index("t_s")}
        self.at.update({t: columns.index(f"disturbance_{t}_N") for t in ("cart", "pendulum")})
        self.state_at = [columns.index(record.state_column(s)) for s in states[: 1 + self.angles]]
        self.pending: list[np.ndarray] = []  # (n + 3) + 1 + (1 + angles) x m: inputs w, then t, MuJoCo's x and angles
        self.carry: np.ndarray | None = None  # the last instant stepped: the next call starts there
        self.max_abs_diff = {"theta": 0.0, "x": 0.0}
        self.kept: list[np.ndarray] | None = [] if keep else None

    def write(self, block: np.ndarray) -> None:
        """Take a block of the record (whole control periods, but for the run's last block)."""
        nc, at = self.nc, self.at
        rows = block[::nc]
        m = len(rows)
        nw = self.n + 3
        w = np.zeros((nw + 2 + self.angles, m))
        w[0] = self.reference(rows[:, at["t_s"]])
        for i, target in enumerate(("cart", "pendulum")):
            force = np.zeros(m * nc)
            force[: len(block)] = block[:, at[target]]
            w[1 + i] = force.reshape(m, nc).mean(axis=1)
        if self.draw is not None:
            w[3:nw] = self.draw(m).T
        w[nw] = rows[:, at["t_s"]]
        w[nw + 1 :] = rows[:, self.state_at].T
        self.pending.append(w)
        if sum(p.shape[1] for p in self.pending) >= BLOCK:
            self._step()

    def finish(self) -> None:
        """Step the instants still pending (call once the run has ended)."""
        self._step()

    def _step(self) -> None:
        if not self.pending:
            return
        w = np.hstack(([self.carry[:, None]] if self.carry is not None else []) + self.pending)
        self.pending = []
        nw = self.n + 3
        if w.shape[1] == 1:  # the run's only instant
            out = (self.C @ self.z + self.D @ w[:nw, 0])[:, None]
        else:
            with np.errstate(over="ignore", invalid="ignore"):  # a sampled loop that diverges is a result
                resp = control.forced_response(self.sys, U=w[:nw], X0=self.z)  # T: 0, dt, 2 dt, ...
            out, self.z = resp.outputs, resp.states[:, -1]
        if self.carry is not None:  # its output was counted with the call before
            out, w = out[:, 1:], w[:, 1:]
        self.carry = w[:, -1]
        diff = np.abs(out[: 1 + self.angles] - w[nw + 1 :])  # np.maximum: a diverged twin's nan or inf stays
        self.max_abs_diff["x"] = float(np.maximum(self.max_abs_diff["x"], diff[0].max()))
        self.max_abs_diff["theta"] = float(np.maximum(self.max_abs_diff["theta"], diff[1:].max()))
        if self.kept is not None:
            self.kept.append(np.vstack([w[nw : nw + 1], out]))

    def response(self) -> dict[str, np.ndarray]:
        """Return the twin's t (s), states (the plant's names) and u (N) at the control instants (if kept)."""
        if self.kept is None:
            raise ValueError("this twin kept only its differences (keep=False)")
        n = self.n
        out = np.hstack(self.kept) if self.kept else np.zeros((n + 2, 0))
        response = {"t": out[0], "u": out[n + 1]}
        response.update({s: out[1 + i] for i, s in enumerate(self.states)})
        return response
