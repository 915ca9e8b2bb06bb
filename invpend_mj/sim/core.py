"""The stepping core of the closed loop, one for a single run (``simulate.run``) and for a batch
(``batch.run_batch``): they differ only in how many states they hold. A single run's states are floats and its
rows MjData's (1-D); a batch's are arrays with one entry per simulation and its rows ``mujoco.batch``'s (2-D,
a row per simulation). The same operations, in the same order, run on either, so a batched run equals the
one-by-one runs bit for bit:

* the state written into qpos and qvel: ``Plant.set_state``;
* the law at a control instant (the measurement, an estimator's estimate, the force, the integral, the
  allocation) and the control the actuator gets at every step, through the one actuation delay buffer
  (:func:`actuation`, :class:`Delay`);
* the stop rules after each step (:class:`Stops`, the rules of ``steps.stop_reason``).

What each loop adds is its own: a single run records every row and takes pushes (invpend_mj.sim.record); a
batch stops each simulation on its own, asks a caller's ``decide`` and keeps its summaries' samples.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from operator import add
from typing import NamedTuple

import numpy as np

from invpend_mj.controllers import StateFeedback
from invpend_mj.model.plant import Plant
from invpend_mj.sim.steps import law_force, law_gains, stop_reason


class Delay:
    """The actuation delay buffer: the control that reaches the actuator at a step is the one commanded ``steps``
    steps before (``zero`` before the first; a float, or an array per step)."""

    def __init__(self, steps: int, zero) -> None:
        self.pending: deque = deque([zero] * steps, maxlen=steps + 1)

    def __call__(self, c):
        """Take this step's command ``c``; return the one the actuator gets in this step."""
        self.pending.append(c)
        return self.pending[0]


def law_of(laws: Sequence[StateFeedback], states: tuple[str, ...]) -> tuple[Callable, int]:
    """Return (force(s, r, xi), index of the integrated state) for one law, or one law per simulation (their gains
    as arrays, the same expression elementwise: ``steps.law_force``); each law's integral must be the same state."""
    k_r: float | np.ndarray
    k_i: float | np.ndarray
    if len(laws) > 1:
        gains: tuple = tuple(np.array(k) for k in zip(*(law_gains(lw, states) for lw in laws)))
        k_r = np.array([lw.k_r for lw in laws], dtype=float)
        k_i = np.array([lw.k_i for lw in laws], dtype=float)
    else:
        gains, k_r, k_i = law_gains(laws[0], states), float(laws[0].k_r), float(laws[0].k_i)
    integral = {lw.integral_of for lw in laws}
    if len(integral) > 1:
        raise ValueError(f"laws integrate different states {sorted(map(str, integral))}; one batch needs one")
    integral_of = integral.pop()
    return law_force(gains, k_r, k_i), states.index(integral_of) if integral_of else 0


class Actuation(NamedTuple):
    """The law at work (:func:`actuation`): ``control(state, r, noise) -> (u, c, xi)`` at each control
    instant, ``actuate()`` at every step, ``delayed``: whether the estimator reads the states of earlier steps."""

    control: Callable
    actuate: Callable[[], None]
    delayed: bool


def actuation(
    force: Callable,
    allocate: Callable,
    *,
    ctrl: np.ndarray,
    actuator: int,
    nc: int,
    h: float,
    integral: int,
    estimator=None,
    lag: int = 0,
    zero=0.0,
    seen: list | None = None,
) -> Actuation:
    """Return the law at work on the data's ``ctrl`` (1-D, or a batch's rows; ``zero``: a float 0 or a batch's
    zeros). ``control(state, r, noise)``, at a control instant, on the state read now, the reference ``r`` and this
    instant's noise (a state-vector row, or None): the measurement (the state plus its noise, or an estimator's
    estimate from its readings, appended with the estimate to ``seen`` if given), the force u, the integral xi
    advanced, the actuator's control c, written unless delayed; it returns (u, c, the xi the law read).
    ``actuate()``, at every step with a delay of ``lag`` steps: the control the delay buffer (:class:`Delay`)
    hands the actuator. Closures over locals: a single run's loop calls them every step."""
    est, tc, at = estimator, nc * h, actuator if ctrl.ndim == 1 else (slice(None), actuator)
    delay = Delay(lag, zero) if lag else None
    xi = c = zero

    def control(state: tuple, r, noise) -> tuple:
        nonlocal xi, c
        if est is None:
            meas = state if noise is None else tuple(map(add, state, noise))
            u = force(meas, r, xi)
        else:
            y = est.measure(noise, state)
            meas = est.estimate(y, state)
            if seen is not None:
                seen.append(y + meas)
            u = force(meas, r, xi)
            est.update(u, y)
        used = xi
        xi = xi + tc * (r - meas[integral])
        c = allocate(u)
        if delay is None:
            ctrl[at] = c
        return u, c, used

    def actuate() -> None:
        if delay is not None:
            ctrl[at] = delay(c)

    return Actuation(control, actuate, est is not None and not est.direct)


class Stops:
    """The stop rules after a step (``steps.stop_reason``), on one MjData's qpos (1-D) or a batch's (a row per
    simulation, elementwise): a non-finite state or |theta| not below the fall limit (a chain: any link's),
    MuJoCo's reset of an unstable simulation (its time went back), the slide's end. MuJoCo's warning counters are
    the caller's to read (a batch's are not among ``mujoco.batch``'s bound fields)."""

    def __init__(self, plant: Plant, h: float) -> None:
        fall = self.fall = plant.fall_limit
        self.slide, self.ix, self.h = plant.slide, plant.qpos_x, h
        at_end = self.at_end = self.slide.reached if self.slide.limited else None
        self.angle = plant.angles_after()  # one row's tested angle: the pendulum's, a chain's largest (nan kept)
        self.hinges = list(plant.qpos_thetas)
        self.signs, self.refs = np.array(plant.theta_signs), np.array(plant.theta_refs)

        def tripped(theta, q, time, k: int):
            hit = ((abs(theta) < fall) ^ True) | (time < (k + 0.5) * h)
            return hit | at_end(q) if at_end is not None else hit

        self.tripped = tripped
        """tripped(theta, q, time, k): whether a rule holds after step ``k`` with the tested angle ``theta``
        (:meth:`theta`), the slide at qpos ``q`` and the data's ``time``: floats (a bool) or a batch's arrays
        (elementwise). A closure: a single run's loop calls it every step."""

    def theta(self, qpos: np.ndarray):
        """Return the angle the rules test: a row's (``Plant.angles_after``), or for a batch's rows each row's
        largest |angle| (a nan kept), rad."""
        if qpos.ndim == 1:
            return self.angle(qpos)
        angles = self.signs * (qpos[:, self.hinges] - self.refs)
        return np.abs(angles[:, 0]) if len(self.hinges) == 1 else np.abs(angles).max(axis=1)

    def reason(self, qpos: np.ndarray, time: float, k: int, warnings: str = "") -> tuple[str, str]:
        """Return (stop, message) of one row (a run's qpos, or a batch's row) after step ``k`` at the data's
        ``time``; ``warnings``: MuJoCo's warnings as text (``steps.warnings``)."""
        reset = bool(time < (k + 0.5) * self.h)
        q = qpos.item(self.ix)
        return stop_reason(
            self.angle(qpos), (k + 1) * self.h, self.fall, reset=reset, warnings=warnings, q=q, slide=self.slide
        )
