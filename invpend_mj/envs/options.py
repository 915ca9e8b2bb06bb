"""The environments' options checked at the boundary (the package's table of inputs where the option is the command
line's too, named by the env's keyword), and what they make: the frame skip, the termination angle, the reset
noise's scale, the action's range and shape, the measured channels.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Mapping
from contextlib import contextmanager

import numpy as np

from invpend_mj.errors import InputError
from invpend_mj.inputs.checks import check_value, whole_steps
from invpend_mj.inputs.table import OPTIONS, Option
from invpend_mj.model.plant import Plant
from invpend_mj.sim import measurement, observer

CONTROL_PERIOD = 0.01
"""The default control period, s: an env step is the whole number of physics steps nearest it (10 of 1 ms)."""


FASTEST_CART = 1e6
"""Largest |x_dot| of an initial state, m/s: the number of ``--x0-m``'s range, 1e6 (``invpend run`` starts no cart
moving). An angle's rate has ``--theta-dot0-degps``'s range; MuJoCo itself resets a simulation past 1e10."""


FLAG = re.compile(r"--([a-z][a-z0-9-]*)")
"""A flag of ``invpend`` in the package's messages (``--measure-delay-s``): the env's keyword is its name with _."""


@contextmanager
def env_keywords(call: str = ""):
    """Re-raise the package's InputError naming this env's keywords where it names ``invpend``'s flags (the same
    checks serve both): ``--measure-delay-s`` -> ``measure_delay_s``, ``--controller NAME`` ->
    ``reference_policy('NAME')``; ``call``: the env's call to name first (a design's own message names none)."""
    try:
        yield
    except InputError as exc:
        text = re.sub(r"--controller (\S+?):", lambda m: f"reference_policy({m[1]!r}):", str(exc))
        raise InputError(call + FLAG.sub(lambda m: m[1].replace("-", "_"), text)) from None


def option(name: str) -> Option:
    """The table of inputs' option ``name`` as the env takes it: without a bound by the run's length (an episode
    has none)."""
    return dataclasses.replace(OPTIONS[name], below=None)


def real(name: str, value, expected: str) -> float:
    """Return ``value`` as a float, or refuse one that is not a finite real number (text, a bool, None, nan)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}={value!r}: expected {expected}")
    if not math.isfinite(value):
        raise InputError(f"{name}={value!r}: expected {expected}")
    return float(value)


def whole(name: str, value, expected: str) -> int:
    """Return ``value`` as an int, or refuse one that is not a whole number (a float, text, a bool)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name}={value!r}: expected {expected}")
    return int(value)


def model_of(model, bundled: str | None) -> str:
    """Return the model an env runs: a fixed id's ``bundled`` model, or ``model=PATH`` (CartPole-v0's only)."""
    if bundled is not None:
        if model is not None:
            raise InputError(
                f"model={model!r}: this id runs the bundled {bundled}; only invpend_mj/CartPole-v0 takes model="
            )
        return bundled
    if not isinstance(model, (str, os.PathLike)) or not os.fspath(model):
        raise InputError(f"model={model!r}: expected the path of an MJCF file (or a bundled model's name) as text")
    return os.fspath(model)


def checked_action(action, shape: tuple[int, ...], ctrl_range: tuple[float, float]) -> np.ndarray:
    """Return ``action`` as float64 of ``shape`` (what Gymnasium's ``Box.contains`` takes in shape), or refuse one
    of another shape or with an entry that is not a finite number (None, nan, inf, text)."""
    expected = (
        f"expected shape {shape} of finite numbers: the actuator's ctrl in {ctrl_range[0]:g} .. {ctrl_range[1]:g} "
        f"(MuJoCo clamps one outside it)"
    )
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    if action is None or a is None:
        raise InputError(f"action {type(action).__name__}: {expected}")
    if a.shape != shape:
        raise InputError(f"action of shape {a.shape}: {expected}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise InputError(f"action {a.flat[bad[0]]} (entry {bad[0]}): {expected}")
    return a


def noise_scale(plant: Plant, scale, theta_limit: float, x_limit: float) -> float:
    """Return ``reset_noise_scale``, or refuse one whose largest reset (+-scale on every state) could start an
    episode already ended: an angle at ``theta_limit`` (rad), the cart at ``x_limit`` or its slide's end."""
    s = real("reset_noise_scale", scale, "a finite number >= 0 (SI units)")
    slide = plant.slide
    if not 0 <= s < theta_limit:
        raise InputError(
            f"reset_noise_scale={s:g}: a reset angle can reach {s:g} rad, at or past the end at |theta| = "
            f"{theta_limit:g} rad ({math.degrees(theta_limit):g} deg); expected 0 <= scale < {theta_limit:g}"
        )
    if not s < x_limit or bool(slide.reached(slide.ref - s) | slide.reached(slide.ref + s)):
        raise InputError(
            f"reset_noise_scale={s:g}: a reset cart position can reach +-{s:g} m, at or past x_limit_m or the end "
            f"of the slide, where the episode ends"
        )
    return s


def frame_skip_of(plant: Plant, frame_skip: int | None, control_period_s: float | None) -> int:
    """Return the physics steps per env step from ``frame_skip`` or ``control_period_s`` (neither: the whole number
    of steps nearest CONTROL_PERIOD, at least 1)."""
    h = plant.model.opt.timestep
    if control_period_s is not None:
        o = option("control_period_s")
        check_value(
            o, real("control_period_s", control_period_s, f"a time, s, {o.range_text()}"), name="control_period_s"
        )
        n = whole_steps("control_period_s", control_period_s, h)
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
    limit = math.radians(real("theta_limit_deg", theta_limit_deg, "a number of degrees"))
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
    """Return the sensors of ``measure`` as ``run --measure`` reads them (None: the env observes the state), the
    values checked as the table of inputs checks ``--noise``, ``--counts``, ``--measure-delay-s``."""
    for name, value in (("measure", measure), ("counts", counts)):
        if value is not None and not isinstance(value, str):
            raise InputError(
                f"{name}={value!r}: expected text, like 'x,theta'" + (" or 'theta=4096'" * (name == "counts"))
            )
    if noise is not None and not isinstance(noise, Mapping):
        raise InputError(
            f"noise={noise!r}: expected a dict of measured state -> std (SI units), like {{'theta': 1e-3}}"
        )
    for name, std in (noise or {}).items():
        check_value(
            OPTIONS["noise"], f"{name}={real(f'noise {name}', std, 'a std, a number (SI units)')!r}", name="noise"
        )
    o = option("measure_delay_s")
    check_value(o, real("measure_delay_s", delay, f"a time, s, {o.range_text()}"), name="measure_delay_s")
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
