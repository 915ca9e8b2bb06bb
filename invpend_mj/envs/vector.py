"""Many copies of a plant's environment stepped together on ``mujoco.batch`` (:class:`PlantVectorEnv`).

Every env step is one ``Batch.step`` call (``frame_skip`` substeps of each copy on MuJoCo's thread pool), plus one
``Batch.reset`` of the copies that autoreset. Copy i is the single env (invpend_mj.envs.env.PlantEnv) of the same
options reset with seed ``seed + i`` (or the i-th of a list of seeds): the same reset noise from the same generator,
the same initial state (the equilibrium's qpos plus the noise, added as ``simulate.initial_data`` adds it), the same
steps, rewards and ends, bit for bit (``mujoco.batch`` steps as ``mj_step`` does). Autoreset is Gymnasium's
default, next-step: a copy that ended at one step is reset at the next, which ignores its action and returns its
first observation with reward 0, terminated and truncated False.
"""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco import batch

from invpend_mj.envs.env import PlantEnv
from invpend_mj.envs.options import action_range, checked_action, whole
from invpend_mj.errors import InputError
from invpend_mj.inputs.table import CLUSTER_PER_CPU
from invpend_mj.sim import observer
from invpend_mj.sim.steps import warnings


class PlantVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`PlantEnv` (its options, its table of reward and ends) on one ``mujoco.batch``.

    ``max_episode_steps`` truncates each copy's episode as Gymnasium's TimeLimit does a single env's (None: never);
    ``nthread`` is the batch's threads (default: the CPUs of this machine). With ``measure=`` each copy reads its
    channels as a single env does (its noise from its own generator); a measurement delay then takes a
    ``Batch.step`` per physics step (each step's reading is kept).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        model: str | None = None,
        *,
        max_episode_steps: int | None = None,
        nthread: int | None = None,
        render_mode: str | None = None,
        **options,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError(f"num_envs={num_envs!r}: expected a whole number >= 1")
        most = CLUSTER_PER_CPU * (os.cpu_count() or 1)
        if nthread is not None and not 1 <= whole("nthread", nthread, f"a whole number 1 .. {most}") <= most:
            raise InputError(
                f"nthread={nthread}: expected 1 .. {most} threads ({CLUSTER_PER_CPU} per CPU of this machine)"
            )
        self.env = PlantEnv(model, render_mode=render_mode, **options)  # the template: plant, spaces, limits, frames
        env, plant = self.env, self.env.plant
        self.plant, self.num_envs, self.render_mode = plant, num_envs, render_mode
        self.frame_skip, self.dt = env.frame_skip, env.dt
        self.max_episode_steps = max_episode_steps
        self.metadata = {**self.metadata, "render_fps": env.metadata["render_fps"]}
        self.single_observation_space, self.single_action_space = env.observation_space, env.action_space
        self.observation_space = batch_space(env.observation_space, num_envs)
        self.action_space = batch_space(env.action_space, num_envs)
        self.batch = batch.Batch(plant.model, nsim=num_envs, nthread=nthread or os.cpu_count() or 1)
        self._qpos, self._qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self._ctrl, self._time = self.batch.bind("ctrl"), self.batch.bind("time")
        self._warned = self.batch.warning[:, :, 1]  # each copy's MuJoCo warning counters (a live view)
        self._scratch = mujoco.MjData(plant.model)  # a copy's data, for its warnings as text
        self._read = plant.reader()
        self._loop: observer.EstimatorLoop | None = None  # with measure=: the channels of every copy at once
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._elapsed = np.zeros(num_envs, dtype=np.int64)
        self._ended = np.zeros(num_envs, dtype=bool)
        self._slide = plant.slide
        sgn, thr = np.array(plant.theta_signs), np.array(plant.theta_refs)
        self._angles = lambda q: sgn * (q[:, list(plant.qpos_thetas)] - thr)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, (int, np.integer)):
            seeds: list[int | None] = [int(seed) + i for i in range(self.num_envs)]
        elif seed is None:
            seeds = [None] * self.num_envs
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise InputError(f"reset(seed=...): {len(seeds)} seeds for {self.num_envs} copies")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        unknown = set(options or {}) - {"reset_mask"}
        if unknown:  # a single env's "initial" would set every copy alike: not what a vector of seeds is for
            raise InputError(f"reset(options={sorted(unknown)}): a vector env takes only 'reset_mask'")
        ids = np.arange(self.num_envs)
        if options and "reset_mask" in options:
            ids = np.flatnonzero(options["reset_mask"])
        self._reset(ids)
        return self._observe(), {}

    def _reset(self, ids: np.ndarray) -> None:
        """Reset copies ``ids`` as ``PlantEnv.reset`` does a single env (its noise from each copy's generator)."""
        plant, env = self.plant, self.env
        names, scale = plant.state_names, env.reset_noise_scale
        key = -1 if plant.key is None else plant.key
        self.batch.reset(ids, keyframe=key, stage=mujoco.mjtStage.mjSTAGE_NONE)
        for i in map(int, ids):
            rng = self._rngs[i]
            assert rng is not None
            drawn = rng.uniform(-scale, scale, len(names))
            plant.set_state(self._qpos[i], self._qvel[i], drawn)  # the one state writer, as a single env's reset
        self._elapsed[ids] = 0
        self._ended[ids] = False
        if self.env.sensors is not None:
            self._restart_channels(ids)

    def _state(self) -> tuple[np.ndarray, ...]:
        """Each state as an array over the copies (copies: the rows move as the batch steps)."""
        return tuple(np.array(v) for v in self._read(self._qpos.T, self._qvel.T))

    def _restart_channels(self, ids: np.ndarray) -> None:
        """Start copies ``ids``' readings afresh from their state now, as a single env's reset starts its own."""
        if self._loop is None:
            h, lo, hi = self.plant.model.opt.timestep, *self.plant.force_range
            force_range = (np.full(self.num_envs, lo), np.full(self.num_envs, hi))
            self._loop = self.env.estimator().loop(self.plant.state_names, force_range, h)
            self._loop.push(self._state())
            return
        now = self._state()
        for reading in self._loop.history:
            for past, present in zip(reading, now):
                past[ids] = present[ids]

    def step(self, actions):
        actions = checked_action(actions, (self.num_envs, 1), action_range(self.plant))
        restart = self._ended.copy()
        going = ~restart
        self._ctrl[going, self.plant.actuator] = actions[going, 0]
        ids = None if going.all() else np.flatnonzero(going)
        t0 = self._time.copy()
        if self._loop is not None and not self._loop.direct and going.any():  # a delay: every step's reading
            for _ in range(self.frame_skip):
                self.batch.step(ids)
                self._loop.push(self._state())
        elif going.any():
            self.batch.step(ids, nstep=self.frame_skip)
        terminated, info = self.ends(t0, going)
        if restart.any():
            self._reset(np.flatnonzero(restart))
        self._elapsed[going] += 1
        truncated = going & (
            self._elapsed >= self.max_episode_steps if self.max_episode_steps is not None else np.zeros_like(going)
        )
        self._ended = terminated | truncated
        reward = np.where(going & ~terminated, 1.0, 0.0)
        return self._observe(), reward, terminated, truncated, info

    def ends(self, t0: np.ndarray, going: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Return (terminated, info) of the copies ``going`` after a step from their times ``t0``: each copy's
        ``PlantEnv.stop`` (info: "stop" and "message" with their masks "_stop", "_message", Gymnasium's vector
        info). The rules on every copy's arrays find the copies that ended; each one's reason is then its single
        env's (``PlantEnv.stop_rules``)."""
        plant, env = self.plant, self.env
        qpos, qvel = self._qpos, self._qvel
        h = plant.model.opt.timestep
        angles = self._angles(qpos)
        theta = np.abs(angles[:, 0]) if angles.shape[1] == 1 else np.abs(angles).max(axis=1)  # max keeps a nan
        theta[~np.isfinite(qvel).all(axis=1)] = np.nan
        x = qpos[:, plant.qpos_x]
        reset = self._time < t0 + (self.frame_skip - 0.5) * h
        warned = self._warned.any(axis=1)
        slide = self._slide
        out = ~(theta < env.theta_limit) | ~np.isfinite(x) | ~(np.abs(x - slide.ref) < env.x_limit) | reset | warned
        if slide.limited:
            out |= slide.reached(x)
        out &= going
        if not out.any():
            return out, {}
        stops, messages = np.full(self.num_envs, "", dtype=object), np.full(self.num_envs, "", dtype=object)
        for i in map(int, np.flatnonzero(out)):
            text = ""
            if warned[i]:
                self.batch.get_data(i, self._scratch)
                text = warnings(self._scratch)
            stops[i], messages[i] = env.stop_rules(float(theta[i]), float(x[i]), float(t0[i]) + self.frame_skip * h,
                                                   bool(reset[i]), text)  # fmt: skip
        return out, {"stop": stops, "_stop": out.copy(), "message": messages, "_message": out.copy()}

    def _observe(self) -> np.ndarray:
        if self._loop is None:
            return np.column_stack(self._read(self._qpos.T, self._qvel.T)).astype(np.float64, copy=True)
        noise = None
        std = self.env.noise_std
        if std.any():  # each copy's draw from its own generator, as its single env draws
            rows = np.array([rng.normal(size=len(std)) * std for rng in self._rngs])  # type: ignore[union-attr]
            noise = tuple(rows.T)
        state = self._state() if self._loop.direct else None
        return np.column_stack(self._loop.measure(noise, state)).astype(np.float64, copy=True)

    def reference_policy(self, name: str, *, reference: float = 0.0, **options):
        """The single env's reference policy (``PlantEnv.reference_policy``); it takes a (num_envs, n) observation."""
        return self.env.reference_policy(name, reference=reference, **options)

    def render(self):
        """Return a tuple with each copy's frame (render_mode "rgb_array"), or None."""
        if self.render_mode is None:
            return None
        frames = []
        for i in range(self.num_envs):
            self.env.data.qpos[:] = self._qpos[i]
            frames.append(self.env.render())
        return tuple(frames)

    def close_extras(self, **kwargs):
        self.env.close()
