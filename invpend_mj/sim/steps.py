"""What a closed-loop step loop means, one definition for single runs (``simulate.run``) and batched
runs (``batch.run_batch``): how many physics steps a duration and a control period are, the law's
force (one expression summed in one order, so that both compute the same bits), the stop rules
(fell, the slide's end, non-finite, MuJoCo's warnings) and how often MuJoCo's warning counters are read.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from invpend_mj.controllers import StateFeedback
from invpend_mj.conventions import STATES
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Slide

WARNING_CHECK = 10
"""Physics steps between looks at MuJoCo's warning counters (a reset is seen at once, by its time)."""


def control_steps(period: float | None, h: float) -> int:
    """Return the number of physics steps per control period, or raise InputError."""
    if period is None:
        return 1
    n = period / h
    if not math.isfinite(n) or n < 0.5 or abs(n - round(n)) > 1e-9 * max(1.0, n):
        raise InputError(f"--control-period-s {period:g}: expected a whole multiple of the physics timestep {h:g} s")
    return round(n)


def physics_steps(duration: float, h: float) -> int:
    """Return the number of physics steps of ``h`` s in ``duration`` s, or raise InputError unless
    that is a finite number of at least one."""
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration-s {duration}: expected a positive finite time in s")
    steps = duration / h
    if not math.isfinite(steps):
        raise InputError(f"--duration-s {duration:g}: {steps:g} physics steps of {h:g} s; expected a countable number")
    n = round(steps)
    if n < 1:
        raise InputError(f"--duration-s {duration:g}: expected at least one physics step ({h:g} s)")
    return n


def stop_reason(
    theta: float, t: float, fall: float, *, reset: bool, warnings: str = "", q: float = 0.0, slide: Slide = Slide()
) -> tuple[str, str]:
    """Return (stop, message) for a simulation at time ``t`` (s) with ``theta`` (rad) and the slide at qpos ``q``,
    or ("finished", "").

    The one set of stop rules of single and batched runs, in this order: a non-finite state
    ("non-finite"), |theta| not below ``fall`` ("fell"), the slide's limit acting at ``q`` ("end-stop"),
    MuJoCo's reset of an unstable simulation (its time went back; "warning"), another MuJoCo warning
    (``warnings``, its counters as text; "warning").
    """
    if not (math.isfinite(theta) and math.isfinite(q)):
        return "non-finite", f"non-finite state at t = {t:g} s"
    if not abs(theta) < fall:
        return "fell", (
            f"fell at t = {t:g} s: |theta| = {math.degrees(abs(theta)):.2f} deg past the limit "
            f"{math.degrees(fall):.2f} deg"
        )
    if slide.reached(q):
        within = f", less its margin {slide.margin:g} m" if slide.margin else ""
        return "end-stop", (
            f"end-stop at t = {t:g} s: x = {q - slide.ref:.4g} m at the end of the slide's range "
            f"{slide.lo - slide.ref:g} .. {slide.hi - slide.ref:g} m{within}, where MuJoCo's joint limit acts "
            f"(the analytic model has none)"
        )
    if reset:
        return "warning", f"MuJoCo reset the simulation at t = {t:g} s: {warnings or 'unstable state'}"
    if warnings:
        return "warning", f"MuJoCo warning by t = {t:g} s: {warnings}"
    return "finished", ""


def law_gains(law: StateFeedback, names: tuple[str, ...] = STATES) -> tuple[float, ...]:
    """Return the gains of u = -K x in the plant's state order ``names`` (0 for a state the law does not read)."""
    unknown = set(law.states) - set(names)
    if unknown:
        raise InputError(
            f"law {law.name} reads states {sorted(unknown)} that a run does not measure (states: {', '.join(names)})"
        )
    return tuple(float(law.K[law.states.index(s)]) if s in law.states else 0.0 for s in names)


def law_force(gains, k_r, k_i) -> Callable:
    """Return force(s, r, xi) = k_r r + k_i xi - (((k_0 s_0 + k_1 s_1) + k_2 s_2) + ...), floats or arrays.

    One expression, summed left to right in the state order, so that a batch (arrays) and a single run
    (floats) compute the same bits; written out for four states (the single pendulum's loop is timed). A
    gain of 0 (for every simulation) and k_i xi with k_i = 0 add an exact 0 and are left out.
    """
    live = tuple((i, k) for i, k in enumerate(gains) if np.any(k))
    if len(gains) == 4 and len(live) == 4:
        k0, k1, k2, k3 = gains
        return lambda s, r, xi: k_r * r + k_i * xi - (((k0 * s[0] + k1 * s[1]) + k2 * s[2]) + k3 * s[3])
    integral = bool(np.any(k_i))
    (i0, k0), rest = (live[0], live[1:]) if live else ((0, 0.0), ())

    def force(s, r, xi):
        total = k0 * s[i0]
        for i, k in rest:
            total = total + k * s[i]
        return k_r * r + k_i * xi - total if integral else k_r * r - total

    return force


def delay_steps(delay: float, h: float, drive: str) -> int:
    """Return the steps of an actuation delay of ``delay`` s at step ``h`` (a whole number of steps; a force drive
    only: the aircraft's nozzle has its servo and rate limit as its actuation dynamics)."""
    steps = delay / h
    if not (math.isfinite(delay) and delay >= 0 and abs(steps - round(steps)) < 1e-9 * max(1.0, steps)):
        raise InputError(f"--actuation-delay-s {delay:g}: expected a whole number of {h:g} s steps, >= 0")
    if steps and drive != "force":
        raise InputError(
            "--actuation-delay-s: a delay of a force on the cart; the aircraft's nozzle has its servo and rate limit "
            "as its actuation dynamics"
        )
    return round(steps)


def warnings(data: mujoco.MjData) -> str:
    """Return the MuJoCo warnings raised so far, as text ("" if none)."""
    return ", ".join(f"{mujoco.mjtWarning(i).name} x{w.number}" for i, w in enumerate(data.warning) if w.number > 0)
