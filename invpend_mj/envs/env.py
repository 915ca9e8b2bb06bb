"""One of the package's plants as a Gymnasium environment (:class:`PlantEnv`).

The plant is the package's ``Plant`` (invpend_mj.model.plant: a bundled model or any MJCF it accepts, chains included),
reset to its upright equilibrium (``simulate.initial_data``), stepped by ``mujoco.mj_step`` ``frame_skip`` times a
control period with the action held: the same steps ``invpend run`` takes for the same controls, so that a law run
here gives its record bit for bit. Observations are the plant's states (``Plant.reader``: the canonical order and SI
units of invpend_mj.conventions), or, with ``measure``, the measured channels as ``run --measure`` reads them
(invpend_mj.sim.observer: seeded noise, counts, delay). Frames come from the package's off-screen renderer
(invpend_mj.io.frames).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from invpend_mj.envs import policies
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant, load_plant
from invpend_mj.sim import measurement, observer, simulate
from invpend_mj.sim.signals import Noise
from invpend_mj.sim.steps import control_steps

CONTROL_PERIOD = 0.01
"""The default control period, s: an env step is the whole number of physics steps nearest it (10 of 1 ms)."""
HUMAN_REFUSED = (
    'render_mode="human": this package renders off-screen only (EGL, invpend_mj.io.frames) and opens no window; '
    'use render_mode="rgb_array" and show or encode the frames yourself'
)


class PlantEnv(gymnasium.Env):
    """A plant of the package as an environment; the action is the actuator's own command.

    ========================  =========================================================================
    observation               the plant's states in ``state_names`` order (x, theta, x_dot, theta_dot: m,
                              rad, m/s, rad/s; a chain's theta1..thetaN), float64; with ``measure`` the
                              measured channels in the order named (noise, counts, delay as ``--measure``)
    action                    (1,) the actuator's ctrl in its own units within its ``ctrlrange``: the cart
                              motor's ctrl (its gear gives N), the aircraft's nozzle setpoint (rad), which
                              MuJoCo's rate limit and servo then act on
    step                      the action held over ``frame_skip`` physics steps (``mj_step``); dt =
                              ``frame_skip`` x the model's timestep, or ``control_period_s`` (a whole
                              multiple of it); default the steps nearest 10 ms (10 on the bundled models)
    reward                    1 for each step after which the episode goes on (alive reward), else 0
    terminated                \\|theta\\| (a chain's largest link angle) not below ``theta_limit_deg``
                              (default: the run's fall limit, the hinge's range less its margin and 1 deg;
                              89 deg on the bundled models), the cart where MuJoCo's limit on its slide acts
                              (the slide's range, none on the bundled models) or past \\|x\\| >=
                              ``x_limit_m`` (default none), or a state that is not finite
    truncated                 after ``max_episode_steps`` steps (registration: 1000), by Gymnasium's
                              TimeLimit wrapper
    render                    ``render_mode="rgb_array"``: the package's off-screen frames (invpend_mj.io.frames),
                              ``width`` x ``height``, the videos' text overlay with ``overlay=True``
    reset                     the plant's upright equilibrium (its keyframe) plus, on each state, noise
                              uniform in +-``reset_noise_scale`` (SI units) drawn from the generator that
                              ``reset(seed=)`` seeds; ``options={"initial": {name: value}}`` starts from
                              that state exactly (no noise)
    ========================  =========================================================================
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 50}
    """The class's: "human" is listed so that ``gym.make`` hands it to ``__init__``, which refuses it with the reason
    (else Gymnasium would wrap the env in its pygame window); an env's own metadata lists "rgb_array" alone."""

    def __init__(
        self,
        model: str | None = None,
        *,
        frame_skip: int | None = None,
        control_period_s: float | None = None,
        reset_noise_scale: float = 0.01,
        theta_limit_deg: float | None = None,
        x_limit_m: float | None = None,
        measure: str | None = None,
        noise: dict[str, float] | None = None,
        counts: str | None = None,
        measure_delay_s: float = 0.0,
        nozzle: str = "servo",
        limits: str = "position_rate",
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
        overlay: bool = False,
    ):
        if render_mode == "human":
            raise InputError(HUMAN_REFUSED)
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode={render_mode!r}: expected None or 'rgb_array'")
        if model is None:
            raise InputError("model=PATH: the MJCF file (or bundled model name) of the plant; expected a model")
        self.plant: Plant = load_plant(model, nozzle=nozzle, limits=limits)
        self.model_name = model
        self.frame_skip = frame_skip_of(self.plant, frame_skip, control_period_s)
        self.dt = self.frame_skip * self.plant.model.opt.timestep
        if not (math.isfinite(reset_noise_scale) and reset_noise_scale >= 0):
            raise InputError(f"reset_noise_scale={reset_noise_scale!r}: expected a finite number >= 0")
        self.reset_noise_scale = float(reset_noise_scale)
        self.theta_limit = termination_angle(self.plant, theta_limit_deg)
        if x_limit_m is not None and not x_limit_m > 0:
            raise InputError(f"x_limit_m={x_limit_m!r}: expected a distance > 0, m")
        self.x_limit = math.inf if x_limit_m is None else float(x_limit_m)
        self.sensors = channels(self.plant, measure, noise, counts, measure_delay_s, self.dt)
        self.noise_std = Noise(dict(noise or {})).vector(self.plant.state_names)
        names = self.plant.state_names if self.sensors is None else self.sensors.measured
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(names),), np.float64)
        lo, hi = action_range(self.plant)
        self.action_space = spaces.Box(lo, hi, (1,), np.float64)
        self.render_mode, self.width, self.height, self.overlay = render_mode, width, height, bool(overlay)
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": 1.0 / self.dt}
        self.data = mujoco.MjData(self.plant.model)
        self.plant.reset(self.data)
        self._read, self._angle, self._slide = self.plant.reader(), self.plant.angles_after(), self.plant.slide
        self._loop: observer.EstimatorLoop | None = None
        self._renderer = None

    @property
    def observation_names(self) -> tuple[str, ...]:
        """What each entry of an observation is: the plant's state names, or the measured channels."""
        return self.plant.state_names if self.sensors is None else self.sensors.measured

    def state(self) -> tuple[float, ...]:
        """The plant's states now (``state_names``), as ``invpend run`` reads them."""
        return self._read(self.data.qpos.tolist(), self.data.qvel.tolist())

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        unknown = set(options or {}) - {"initial"}
        if unknown:
            raise InputError(f"reset(options={sorted(unknown)}): the env takes only 'initial' (state names -> SI)")
        initial = (options or {}).get("initial")
        if initial is None:
            names = self.plant.state_names
            drawn = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, len(names))
            initial = dict(zip(names, drawn.tolist()))
        self.data = simulate.initial_data(self.plant, self.plant.model, initial)
        if self.sensors is not None:
            self._loop = self.estimator().loop(
                self.plant.state_names, self.plant.force_range, self.plant.model.opt.timestep
            )
            self._loop.push(self.state())
        return self._observe(), {}

    def step(self, action):
        self.data.ctrl[self.plant.actuator] = float(np.asarray(action, dtype=np.float64).reshape(-1)[0])
        if self._loop is None:
            mujoco.mj_step(self.plant.model, self.data, nstep=self.frame_skip)
        else:  # the delayed reading needs every step's state
            for _ in range(self.frame_skip):
                mujoco.mj_step(self.plant.model, self.data)
                self._loop.push(self.state())
        terminated = self.ended()
        return self._observe(), 0.0 if terminated else 1.0, terminated, False, {}

    def ended(self) -> bool:
        """Whether the episode ends here (the table's ``terminated``)."""
        qpos = self.data.qpos
        x = qpos.item(self.plant.qpos_x)
        theta = self._angle(qpos)
        if not (math.isfinite(theta) and math.isfinite(x) and np.isfinite(self.data.qvel).all()):
            return True
        slide = self._slide
        return not abs(theta) < self.theta_limit or abs(x - slide.ref) >= self.x_limit or bool(slide.reached(x))

    def _observe(self) -> np.ndarray:
        state = self.state()
        if self._loop is None:
            return np.array(state, dtype=np.float64)
        noise = (self.np_random.normal(size=len(state)) * self.noise_std).tolist() if self.noise_std.any() else None
        return np.array(self._loop.measure(noise), dtype=np.float64)

    def estimator(self) -> observer.Estimator:
        """The measurement channels as an estimator with no observer (the readings are what the policy gets)."""
        assert self.sensors is not None
        return bare_estimator(self.plant, self.sensors, self.dt)

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn('render() needs render_mode="rgb_array" when the env is made')
            return None
        if self._renderer is None:
            from invpend_mj.io.frames import FrameRenderer

            self._renderer = FrameRenderer(self.plant, width=self.width, height=self.height)
        self._renderer.set_qpos(self.data.qpos)
        return self._renderer.render(overlay=self._overlay_text() if self.overlay else ("", ""))

    def _overlay_text(self) -> tuple[str, str]:
        """The videos' text overlay (``video.overlay_text``) of the present state: time, angles, cart, force."""
        from invpend_mj.io.video import overlay_text

        p, d, state = self.plant, self.data, self.state()
        n = len(p.hinges)
        lo, hi = action_range(p)
        c = d.ctrl.item(p.actuator)
        track = {"t_s": d.time, **{f"{a}_rad": v for a, v in zip(p.state_names[1 : n + 1], state[1 : n + 1])}}
        track |= {"x_m": state[0], "u_applied_N": d.qfrc_actuator.item(p.dof_x), "saturated": not lo <= c <= hi}
        iact = p.model.actuator_actadr[p.actuator]
        track["rate_limited"] = (
            p.drive == "nozzle" and iact >= 0 and abs(d.act.item(iact) - min(max(c, lo), hi)) > 1e-12
        )
        if p.drive == "nozzle":
            track["nozzle_angle_rad"] = d.qpos.item(p.nozzle_qpos)
        return overlay_text(p, {k: np.array([v]) for k, v in track.items()}, 0, None)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def reference_policy(self, name: str, *, reference: float = 0.0, **options) -> policies.ReferencePolicy:
        """Return the package's analytic law ``name`` (``controllers.DESIGNS``, its design options as keywords)
        as a policy obs -> action on this env's observations, ``reference`` its constant r (the law's unit)."""
        return policies.reference_policy(self.plant, self.model_name, self.observation_names, name, reference, options)


def frame_skip_of(plant: Plant, frame_skip: int | None, control_period_s: float | None) -> int:
    """Return the physics steps per env step from ``frame_skip`` or ``control_period_s`` (neither: the whole number
    of steps nearest CONTROL_PERIOD, at least 1)."""
    h = plant.model.opt.timestep
    if control_period_s is not None:
        n = control_steps(control_period_s, h)
        if frame_skip is not None and frame_skip != n:
            raise InputError(
                f"frame_skip={frame_skip} and control_period_s={control_period_s:g}: they disagree "
                f"({n} steps of {h:g} s)"
            )
        return n
    if frame_skip is None:
        return max(1, round(CONTROL_PERIOD / h))
    if isinstance(frame_skip, bool) or not isinstance(frame_skip, int) or frame_skip < 1:
        raise InputError(f"frame_skip={frame_skip!r}: expected a whole number of physics steps >= 1")
    return frame_skip


def termination_angle(plant: Plant, theta_limit_deg: float | None) -> float:
    """Return the |theta| at which an episode ends, rad: ``theta_limit_deg``, at most the run's fall limit."""
    if theta_limit_deg is None:
        return plant.fall_limit
    limit = math.radians(theta_limit_deg)
    if not 0 < limit <= plant.fall_limit:
        raise InputError(
            f"theta_limit_deg={theta_limit_deg!r}: expected 0 < limit <= {math.degrees(plant.fall_limit):g} deg "
            f"(the hinge's range less its margin and 1 deg)"
        )
    return limit


def action_range(plant: Plant) -> tuple[float, float]:
    """Return the actuator's ctrlrange ((-inf, inf) where it has none)."""
    m, ia = plant.model, plant.actuator
    if not m.actuator_ctrllimited[ia]:
        return -math.inf, math.inf
    lo, hi = m.actuator_ctrlrange[ia]
    return float(lo), float(hi)


def channels(
    plant: Plant, measure: str | None, noise: dict[str, float] | None, counts: str | None, delay: float, dt: float
) -> measurement.Sensors | None:
    """Return the sensors of ``measure`` as ``run --measure`` reads them (None: the env observes the state)."""
    if measure is None:
        if noise or counts or delay:
            raise InputError("noise, counts and measure_delay_s need measure= (the measured states, e.g. 'x,theta')")
        return None
    h = plant.model.opt.timestep
    sens = measurement.sensors(measure, plant.state_names, noise=dict(noise or {}), counts=counts, delay=delay, h=h)
    measurement.find_sensors(plant, sens.measured)
    return sens


def bare_estimator(plant: Plant, sensors: measurement.Sensors, tc: float) -> observer.Estimator:
    """Return an Estimator whose observer is "none": its loop gives the readings and estimates nothing."""
    states = plant.state_names
    n, m = len(states), len(sensors.measured)
    zero = np.zeros((n, n))
    C = observer.output_matrix(states, sensors.measured)
    return observer.Estimator(
        sensors, observer.Observer("none", states, sensors.measured, tc, zero, zero[:, :1], C, np.zeros((n, m)))
    )
