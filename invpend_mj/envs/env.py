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

import inspect
import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from invpend_mj.controllers import DESIGNS
from invpend_mj.envs import policies
from invpend_mj.envs.options import (
    FASTEST_CART,
    action_range,
    bare_estimator,
    channels,
    checked_action,
    env_keywords,
    frame_skip_of,
    model_of,
    noise_scale,
    real,
    termination_angle,
    whole,
)
from invpend_mj.errors import InputError
from invpend_mj.inputs.checks import check_value
from invpend_mj.inputs.table import OPTIONS
from invpend_mj.model.plant import Plant, load_plant
from invpend_mj.sim import observer, simulate
from invpend_mj.sim.signals import Noise
from invpend_mj.sim.steps import stop_reason, warnings

HUMAN_REFUSED = (
    'render_mode="human": this package renders off-screen only (EGL, invpend_mj.io.frames) and opens no window; '
    'use render_mode="rgb_array" and show or encode the frames yourself'
)


class PlantEnv(gymnasium.Env):
    """A plant of the package as an environment; the action is the actuator's own command.

    ``model``: the MJCF (``invpend_mj/CartPole-v0``); ``bundled``: a fixed id's model, from its registration (a
    ``model=`` given with it is refused). Every option is checked when the env is made (InputError naming it).

    ========================  =========================================================================
    observation               the plant's states in ``state_names`` order (x, theta, x_dot, theta_dot: m,
                              rad, m/s, rad/s; a chain's theta1..thetaN), float64; with ``measure`` the
                              measured channels in the order named (noise, counts, delay as ``--measure``)
    action                    (1,) exactly, finite: the actuator's ctrl in its own units within its
                              ``ctrlrange``: the cart motor's ctrl (its gear gives N), the aircraft's nozzle
                              setpoint (rad), which MuJoCo's rate limit and servo then act on
    step                      the action held over ``frame_skip`` physics steps (``mj_step``); dt =
                              ``frame_skip`` x the model's timestep, or ``control_period_s`` (a whole
                              multiple of it); default the steps nearest 10 ms (10 on the bundled models)
    reward                    1 for each step after which the episode goes on (alive reward) or that
                              truncation ends; 0 for the step that terminates it
    terminated                ``invpend run``'s stop rules (``steps.stop_reason``): a state that is not
                              finite, \\|theta\\| (a chain's largest link angle) not below ``theta_limit_deg``
                              (default: the run's fall limit, the hinge's range less its margin and 1 deg;
                              89 deg on the bundled models), the cart where MuJoCo's limit on its slide acts
                              (the slide's range, none on the bundled models), MuJoCo's reset of an unstable
                              simulation (its time went back) or a MuJoCo warning; then \\|x\\| >=
                              ``x_limit_m`` (default none); ``info["stop"]``, ``info["message"]`` say which
    truncated                 after ``max_episode_steps`` steps (registration: 1000), by Gymnasium's
                              TimeLimit wrapper
    render                    ``render_mode="rgb_array"``: the package's off-screen frames (invpend_mj.io.frames),
                              ``width`` x ``height``, the videos' text overlay with ``overlay=True``
    reset                     the plant's upright equilibrium (its keyframe) plus, on each state, noise
                              uniform in +-``reset_noise_scale`` (SI units) drawn from the generator that
                              ``reset(seed=)`` seeds; ``options={"initial": {name: value}}`` starts from
                              that state exactly (no noise; checked as ``invpend run`` checks it)
    ========================  =========================================================================
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 50}
    """The class's: "human" is listed so that ``gym.make`` hands it to ``__init__``, which refuses it with the reason
    (else Gymnasium would wrap the env in its pygame window); an env's own metadata lists "rgb_array" alone."""

    def __init__(
        self,
        model: str | None = None,
        *,
        bundled: str | None = None,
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
        model = model_of(model, bundled)
        for name, value in (("nozzle", nozzle), ("limits", limits)):
            if value not in OPTIONS[name].choices:
                raise InputError(f"{name}={value!r}: expected one of {', '.join(OPTIONS[name].choices)}")
        for name, size in (("width", width), ("height", height)):
            pixels = whole(name, size, f"a whole number of pixels, {OPTIONS[name].range_text()}")
            check_value(OPTIONS[name], pixels, name=name)
        if not isinstance(overlay, (bool, np.bool_)):
            raise InputError(f"overlay={overlay!r}: expected True or False")
        with env_keywords():
            self.plant: Plant = load_plant(model, nozzle=nozzle, limits=limits)
            self.model_name = model
            self.frame_skip = frame_skip_of(self.plant, frame_skip, control_period_s)
            self.dt = self.frame_skip * self.plant.model.opt.timestep
            self.theta_limit = termination_angle(self.plant, theta_limit_deg)
            if x_limit_m is not None and not real("x_limit_m", x_limit_m, "a distance > 0, m") > 0:
                raise InputError(f"x_limit_m={x_limit_m!r}: expected a distance > 0, m")
            self.x_limit = math.inf if x_limit_m is None else float(x_limit_m)
            self.reset_noise_scale = noise_scale(self.plant, reset_noise_scale, self.theta_limit, self.x_limit)
            self.sensors = channels(self.plant, measure, noise, counts, measure_delay_s, self.dt)
        self.noise_std = Noise(dict(noise or {})).vector(self.plant.state_names)
        names = self.plant.state_names if self.sensors is None else self.sensors.measured
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(names),), np.float64)
        lo, hi = action_range(self.plant)
        self.action_space = spaces.Box(lo, hi, (1,), np.float64)
        self.render_mode, self.width, self.height, self.overlay = render_mode, width, height, bool(overlay)
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": 1.0 / self.dt}
        self.data = mujoco.MjData(self.plant.model)
        self._warned = self.data.warning.number  # MuJoCo's warning counters, a live view (read after every step)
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
        if options is not None and not isinstance(options, Mapping):
            raise InputError(f"reset(options={options!r}): expected a dict, {{'initial': {{state name: value}}}}")
        unknown = set(options or {}) - {"initial"}
        if unknown:
            raise InputError(f"reset(options={sorted(unknown)}): the env takes only 'initial' (state names -> SI)")
        initial = (options or {}).get("initial")
        if initial is None:
            names = self.plant.state_names
            drawn = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, len(names))
            initial = dict(zip(names, drawn.tolist()))
        else:
            self.check_initial(initial)
        self.data = simulate.initial_data(self.plant, self.plant.model, initial)
        self._warned = self.data.warning.number
        if self.sensors is not None:
            self._loop = self.estimator().loop(
                self.plant.state_names, self.plant.force_range, self.plant.model.opt.timestep
            )
            self._loop.push(self.state())
        return self._observe(), {}

    def check_initial(self, initial) -> None:
        """Refuse an initial state (``reset(options={"initial": ...})``) that is not numbers, or that a run refuses
        (an angle at the fall limit, the cart outside its slide: ``simulate.initial_data``), or already past this
        env's ends (``theta_limit_deg``, ``x_limit_m``), or absurd (a rate past ``--theta-dot0-degps``'s range,
        |x_dot| > FASTEST_CART, |x| > ``--x0-m``'s range)."""
        if not isinstance(initial, Mapping):
            raise InputError(f"reset(options={{'initial': {initial!r}}}): expected a dict of state name -> value (SI)")
        p, n = self.plant, len(self.plant.hinges)
        spin_deg, far = OPTIONS["theta_dot0_degps"].high, OPTIONS["x0_m"].high
        assert spin_deg is not None and far is not None
        spin = math.radians(spin_deg)
        bounds = {
            p.state_names[0]: (far, "m (invpend run's initial cart position's range)"),
            p.state_names[n + 1]: (FASTEST_CART, "m/s"),
            **{
                r: (spin, f"rad/s ({spin_deg:g} deg/s, invpend run's initial rate's range)")
                for r in p.state_names[n + 2 :]
            },
        }
        for name, value in initial.items():
            v = real(f"initial {name}", value, "a finite number, SI units")
            if name in bounds and not abs(v) <= bounds[name][0]:
                raise InputError(f"initial {name}={v:g}: expected |{name}| <= {bounds[name][0]:g} {bounds[name][1]}")
            angle = name in p.state_names[1 : n + 1]
            if angle and self.theta_limit < p.fall_limit and not abs(v) < self.theta_limit:
                raise InputError(
                    f"initial {name}={v:g} rad: at or past theta_limit_deg={math.degrees(self.theta_limit):g}, where "
                    f"the episode ends; expected |{name}| < {self.theta_limit:g} rad"
                )
            if name == p.state_names[0] and not (
                abs(v) < self.x_limit and not self._slide.reached(self._slide.ref + v)
            ):
                raise InputError(
                    f"initial x={v:g} m: at or past x_limit_m={self.x_limit:g} or the end of the slide, where the "
                    f"episode ends"
                )

    def step(self, action):
        self.data.ctrl[self.plant.actuator] = checked_action(action, (1,), action_range(self.plant))[0]
        t0 = self.data.time
        if self._loop is None:
            mujoco.mj_step(self.plant.model, self.data, nstep=self.frame_skip)
        else:  # the delayed reading needs every step's state
            for _ in range(self.frame_skip):
                mujoco.mj_step(self.plant.model, self.data)
                self._loop.push(self.state())
        stop, message = self.stop(t0)
        terminated = stop != "finished"
        info = {"stop": stop, "message": message} if terminated else {}
        return self._observe(), 0.0 if terminated else 1.0, terminated, False, info

    def stop(self, t0: float) -> tuple[str, str]:
        """Return (stop, message) after a step from time ``t0``, or ("finished", ""): the table's ``terminated``."""
        d, h = self.data, self.plant.model.opt.timestep
        reset = d.time < t0 + (self.frame_skip - 0.5) * h  # MuJoCo's reset of an unstable simulation: time went back
        text = warnings(d) if self._warned.any() else ""
        theta = self._angle(d.qpos) if np.isfinite(d.qvel).all() else math.nan
        return self.stop_rules(theta, d.qpos.item(self.plant.qpos_x), t0 + self.frame_skip * h, reset, text)

    def stop_rules(self, theta: float, q: float, t: float, reset: bool, text: str) -> tuple[str, str]:
        """``invpend run``'s stop rules (``steps.stop_reason``: non-finite, fell at this env's limit, the slide's
        end, MuJoCo's reset, its warnings ``text``) on the tested angle ``theta``, the slide's qpos ``q`` at time
        ``t``, then ``x_limit_m`` ("x-limit")."""
        stop, message = stop_reason(theta, t, self.theta_limit, reset=reset, warnings=text, q=q, slide=self._slide)
        x = q - self._slide.ref
        if stop == "finished" and not abs(x) < self.x_limit:
            return "x-limit", f"x-limit at t = {t:g} s: |x| = {abs(x):.4g} m, at or past x_limit_m = {self.x_limit:g} m"
        return stop, message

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
        if not isinstance(name, str) or name not in DESIGNS:
            raise InputError(f"reference_policy({name!r}): unknown law; expected one of {', '.join(DESIGNS)}")
        taken = [k for k in inspect.signature(DESIGNS[name]).parameters if k not in ("plant", "name")]
        for key, value in options.items():
            if key not in taken:
                raise InputError(f"reference_policy({name!r}, {key}=...): {name} takes {', '.join(taken) or 'none'}")
            if key in OPTIONS and OPTIONS[key].kind == "number":
                check_value(OPTIONS[key], real(key, value, f"a number, {OPTIONS[key].range_text()}"), name=key)
        ref = real("reference", reference, "a finite number, the law's r")
        given = ", ".join(f"{k}={v!r}" for k, v in options.items())
        with env_keywords(f"reference_policy({name!r}{', ' * bool(given)}{given}): "):
            return policies.reference_policy(self.plant, self.model_name, self.observation_names, name, ref, options)
