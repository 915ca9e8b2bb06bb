"""What a batch keeps of each run for its summary (``batch.run_batch(summarise=True)``): the samples a single run
records, so that a batch's summaries are the ``metrics.RunSummary`` figures ``invpend run`` reports."""

from __future__ import annotations

import mujoco
import numpy as np

from invpend_mj.model.plant import Plant
from invpend_mj.sim import metrics


class Trace:
    """What a batch keeps of each run for its summary (``run_batch(summarise=True)``): theta at every sample
    (the first link's for a chain), the largest applied force, the samples saturated and rate-limited; the same
    samples a single run records (``record.Recorder``): the state before each step with the force of that step,
    up to the step after which a stop rule holds, and at the end the state after the last step."""

    def __init__(self, plants: list[Plant], nsim: int, n: int, *, force_range):
        self.plants = plants if len(plants) > 1 else plants * nsim
        self.theta = np.empty((n + 1, nsim))
        self.count = np.full(nsim, n + 1)
        self.max_force, self.saturated, self.rate_limited = np.zeros(nsim), np.zeros(nsim, int), np.zeros(nsim, int)
        lo, hi = np.array(force_range).T
        self.lo, self.hi = (lo, hi) if len(plants) > 1 else (lo[0], hi[0])
        p0 = plants[0]
        self.dof_x, self.ia = p0.dof_x, p0.actuator
        self.nozzle = p0.drive == "nozzle" and p0.model.actuator_actnum[p0.actuator] > 0
        self.iact = int(p0.model.actuator_actadr[p0.actuator]) if self.nozzle else -1
        self.slewing = np.array([p.slewmax > 0 for p in self.plants])
        self.k, self.was_active = 0, np.ones(nsim, dtype=bool)
        self.first = np.zeros(nsim)
        self.data: mujoco.MjData | None = None

    def before(self, k: int, theta: np.ndarray, u, active: np.ndarray) -> None:
        """Sample k: theta before the step, the law's force u held over it."""
        self.k, self.was_active = k, active.copy()
        self.theta[k] = theta
        self.saturated += self.was_active & ((u < self.lo) | (u > self.hi))

    def before_first(self, b) -> None:
        """The first step's applied force, from each simulation's state and ctrl (``mujoco.batch`` leaves
        ``qfrc_actuator`` at 0 after the first step of a reset batch, measured with mujoco 4.1.0 on every
        integrator; from the second step on it holds the step's force, as ``mj_step`` leaves it)."""
        self.first = np.array([abs(self._forward(b, i)) for i in range(len(self.plants))])

    def _forward(self, b, i: int) -> float:
        """Return simulation ``i``'s actuator force on the slide at its present state and ctrl (``mj_forward``)."""
        model = self.plants[i].model
        if self.data is None or self.data.model is not model:
            self.data = mujoco.MjData(model)
        b.get_data(int(i), self.data)
        mujoco.mj_forward(model, self.data)
        return float(self.data.qfrc_actuator[self.dof_x])

    def after(self, qfrc, ctrl: np.ndarray, act) -> None:
        """The step's applied force, and whether the rate limit held the nozzle's setpoint back over it."""
        applied = self.first if self.k == 0 else np.abs(qfrc[:, self.dof_x])
        np.maximum(self.max_force, applied, out=self.max_force, where=self.was_active)
        if self.nozzle:
            held = (np.abs(act[:, self.iact] - ctrl[:, self.ia]) > 1e-12) & self.slewing
            self.rate_limited += self.was_active & held

    def finish(self, b, theta: np.ndarray, u, ctrl: np.ndarray, act, stop: np.ndarray, h: float) -> list[dict]:
        """Add the last sample of each run that went to the end and return every run's summary."""
        n = len(self.theta) - 1
        ended = self.count == n + 1
        self.theta[n] = theta
        self.saturated += ended & ((u < self.lo) | (u > self.hi))
        for i in map(int, np.flatnonzero(ended)):
            self.max_force[i] = np.maximum(self.max_force[i], abs(self._forward(b, i)))
            if self.nozzle and self.slewing[i] and abs(act[i, self.iact] - ctrl[i, self.ia]) > 1e-12:
                self.rate_limited[i] += 1
        out = []
        for i, plant in enumerate(self.plants):
            m = int(self.count[i])
            fig = metrics.response_figures(np.arange(m) * h, self.theta[:m, i], step=False)
            limit = plant.force_limit
            out.append(
                {
                    "stop": str(stop[i]),
                    "fell": bool(stop[i] == "fell"),
                    "peak_rad": fig.peak,
                    "time_to_peak_s": fig.time_to_peak_s,
                    "settling_time_s": fig.settling_time_s,
                    "steady_state_rad": fig.steady_state,
                    "max_force_N": float(self.max_force[i]),
                    "force_limit_N": limit,
                    "max_force_ratio": metrics.force_ratio(float(self.max_force[i]), limit),
                    "saturated_time_s": float(self.saturated[i] * h),
                    "rate_limited_time_s": float(self.rate_limited[i] * h),
                    "duration_s": float((m - 1) * h),
                }
            )
        return out
