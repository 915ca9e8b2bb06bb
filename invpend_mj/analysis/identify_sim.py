"""The record's segments simulated on MuJoCo for ``invpend identify`` (invpend_mj.analysis.identify): each
parameter set is the start model with the edits of ``sweep grid --vary`` (invpend_mj.model.variants), each segment
simulated with ``mujoco.rollout`` from its own initial state with the recorded force; and the Jacobian of the
weighted residual by forward differences of those rollouts.

A simulation that diverges (a state not finite, or MuJoCo warning of one, which it would reset and go on from) is
not a result: :func:`rollout_checked` silences MuJoCo's warnings while it runs and raises Diverged instead.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import rollout

from invpend_mj.analysis.identify_data import Record
from invpend_mj.model import variants
from invpend_mj.model.plant import Plant

SEGMENT_S = 0.5
"""Length of each simulated segment, s: short enough that a starting model 30 % off stays near the record."""
STATE_STEP = 1e-7
"""Finite-difference step of the initial states (m, rad, m/s, rad/s) and of the parameters (relative)."""


class Diverged(Exception):
    """A simulation of the fit diverged: its message is MuJoCo's first warning (or the state not finite)."""


def rollout_checked(models, data, init, ctrl) -> np.ndarray:
    """``mujoco.rollout``'s states, MuJoCo's warnings silenced; raise Diverged on a warning or a state not finite."""
    warnings: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(warnings.append)
    try:
        out, _ = rollout.rollout(models, data, init, ctrl)
    finally:
        mujoco.set_mju_user_warning(previous)
    if warnings or not np.all(np.isfinite(out)):
        raise Diverged(warnings[0].split(". ")[0] if warnings else "a simulated state is not finite")
    return out


class Simulator:
    """The record's segments simulated on the start model edited to parameter values."""

    def __init__(self, model: str, plant: Plant, record: Record, names: tuple[str, ...], scale, rows: slice):
        self.model, self.plant, self.names, self.scale = model, plant, names, scale
        self.h = record.h
        n = max(2, round(SEGMENT_S / self.h))
        first, last = rows.start, rows.stop - 1  # segments start at rows first, first + n, ...; fit rows after each
        self.count = max(1, (last - first) // n)
        self.n = (last - first) // self.count
        self.starts = first + self.n * np.arange(self.count)
        index = self.starts[:, None] + 1 + np.arange(self.n)[None, :]
        self.outputs = tuple(record.outputs)
        self.y = np.stack([record.outputs[o][index] for o in self.outputs], axis=-1)  # (segments, steps, outputs)
        self.t = record.t[index]
        data = mujoco.MjData(plant.model)
        plant.reset(data)
        self.ctrl0 = data.ctrl.copy()
        self.template = np.empty(mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(plant.model, data, self.template, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.force = record.force[self.starts[:, None] + np.arange(self.n)[None, :]]
        self.data = [mujoco.MjData(plant.model) for _ in range(2)]
        self._models: dict[tuple, mujoco.MjModel] = {}
        self._last: tuple | None = None

    def compiled(self, values: np.ndarray) -> mujoco.MjModel:
        key = tuple(values.tolist())
        if key not in self._models:
            if len(self._models) > 64:
                self._models.clear()
            edits = dict(zip(self.names, map(float, values)))
            mj = variants.variant(self.model, self.plant, edits, nozzle="servo", limits="position_rate").model
            mj.opt.timestep = self.h
            self._models[key] = mj
        return self._models[key]

    def initial_guess(self, record: Record) -> np.ndarray:
        """(segments, 4) initial states from the record: each output at the segment's start and its slope over
        the next 20 ms (0 for an output not recorded)."""
        k = max(3, round(0.02 / self.h))
        guess = np.zeros((self.count, 4))
        tt = np.arange(k) * self.h
        for j, name in enumerate(("x_m", "theta_rad")):
            if name in record.outputs:
                y = record.outputs[name][self.starts[:, None] + np.arange(k)[None, :]]
                slope, offset = np.polyfit(tt, y.T, 1)
                guess[:, j], guess[:, 2 + j] = offset, slope
        return guess

    def simulate(self, values: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Return the outputs (segments, steps, outputs) of every segment from ``states`` (segments, 4)."""
        return self.simulate_many([(values, states)])[0]

    def simulate_many(self, jobs: list[tuple[np.ndarray, np.ndarray]]) -> list[np.ndarray]:
        """:meth:`simulate` of each (values, states), all in one rollout (both cores)."""
        p = self.plant
        (ith,), (vth,), (sgn,), (thr,) = p.qpos_thetas, p.dof_thetas, p.theta_signs, p.theta_refs
        models = [self.compiled(values) for values, states in jobs for _ in range(len(states))]
        states = np.concatenate([s for _, s in jobs])
        nq = p.model.nq
        init = np.tile(self.template, (len(states), 1))
        init[:, 1 + p.qpos_x] = states[:, 0] + p.x_ref
        init[:, 1 + ith] = thr + sgn * states[:, 1]
        init[:, 1 + nq + p.dof_x] = states[:, 2]
        init[:, 1 + nq + vth] = sgn * states[:, 3]
        ctrl = np.tile(self.ctrl0, (len(states), self.n, 1))
        ctrl[:, :, p.actuator] = np.tile(p.ctrl(self.force), (len(states) // self.count, 1))
        out = rollout_checked(models, self.data, init, ctrl)
        by_name = {"x_m": out[:, :, 1 + p.qpos_x] - p.x_ref, "theta_rad": sgn * (out[:, :, 1 + ith] - thr)}
        y = np.stack([by_name[o] for o in self.outputs], axis=-1)
        return np.split(y, np.cumsum([len(s) for _, s in jobs])[:-1])

    def residual(self, values, states, weights) -> np.ndarray:
        return ((self.simulate(values, states) - self.y) * weights).ravel()

    def jacobian(self, values, states, weights, *, parameters: bool = True) -> np.ndarray:
        """d residual / d (parameters in units of ``values``' scale, then every segment's 4 states), dense (the
        last one kept: least_squares asks again where the check or its own last step already had it)."""
        key = (values.tobytes(), states.tobytes(), np.asarray(weights).tobytes(), parameters)
        if self._last is None or self._last[0] != key:
            self._last = (key, self._jacobian(values, states, weights, parameters))
        return self._last[1]

    def _jacobian(self, values, states, weights, parameters: bool) -> np.ndarray:
        jobs = [(values, states)]
        steps = list(STATE_STEP * self.scale) if parameters else []
        for i, step in enumerate(steps):
            v = values.copy()
            v[i] += step
            jobs.append((v, states))
        jobs.append((values, np.concatenate([states + STATE_STEP * np.eye(4)[c] for c in range(4)])))
        base, *moved, shifted = self.simulate_many(jobs)
        cols = [((y - base) * weights).ravel() / step for y, step in zip(moved, steps)]
        diff = (shifted - np.tile(base, (4, 1, 1))) * weights / STATE_STEP
        diff = diff.reshape(4, self.count, -1)  # (state, segment, rows of that segment)
        block = np.zeros((base.size, 4 * self.count))
        rows = diff.shape[2]
        for s in range(self.count):
            block[s * rows : (s + 1) * rows, 4 * s : 4 * s + 4] = diff[:, s, :].T
        return np.column_stack([*cols, block]) if cols else block


def noise_estimate(y: np.ndarray) -> np.ndarray:
    """Per output (last axis), the white noise std that the record's second differences show (var = 6 sigma^2
    where the signal's own curvature is small at the record's rate), at least 1e-12 of the output's unit."""
    second = np.diff(y, n=2, axis=1).reshape(-1, y.shape[-1])
    return np.maximum(second.std(axis=0) / np.sqrt(6.0), 1e-12)
