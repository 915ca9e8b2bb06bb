"""One headless closed-loop run of a law on a MuJoCo plant, recorded as named time series.

The law (``controllers.law.StateFeedback``) is sampled every control period and held
(sample-and-hold) over the physics steps between; the state it reads may carry seeded
Gaussian noise; pushes are ``xfrc_applied`` forces along +x at the cart's or the pendulum's
centre of mass. Units and signs: invpend_mj.conventions.

The record (invpend_mj.sim.record) has a row per physics step, k = 0..N with N h the duration;
the last row's command and force are those the law gives at t_N (no step follows). It goes to
the run's sinks block by block as it is recorded, and is kept whole only if asked (``keep``).

Stop conditions (invpend_mj.sim.steps): |theta| within 1 deg of the hinge's range ("fell"), the cart
where MuJoCo's limit on its slide acts ("end-stop": the analytic model has no such limit), a
non-finite state ("non-finite"), a MuJoCo warning ("warning": its reset on an unstable
acceleration at once, others such as a huge control within ``WARNING_CHECK`` steps); otherwise
"finished". Interrupted by SIGINT or SIGTERM (a KeyboardInterrupt), a run hands every row
recorded so far to its sinks and re-raises with ``sim_time`` (s, the last row's time) set on the exception, so a
log keeps all of it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from invpend_mj import interrupts
from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant, check_initial_angle
from invpend_mj.sim import record
from invpend_mj.sim.core import Stops, actuation, law_of
from invpend_mj.sim.observer import Estimator
from invpend_mj.sim.signals import Disturbance, Inputs, Noise, Reference
from invpend_mj.sim.steps import WARNING_CHECK, control_steps, delay_steps, physics_steps, warnings

BLOCK_ROWS = 4096
"""Most rows in a block (unless one control period is longer): the loop gathers a block's rows as Python
tuples, then the record turns them into an array and hands it to the sinks; so this bounds a run's memory."""


def columns(plant: Plant, law: StateFeedback, estimator: Estimator | None = None) -> tuple[str, ...]:
    """Return the record's column names for this plant and law (and estimator, if any; invpend_mj.sim.record)."""
    return record.columns(
        plant.model,
        nozzle=plant.drive == "nozzle",
        reference_unit=law.reference_unit,
        states=plant.state_names,
        measured=estimator.sensors.measured if estimator is not None else None,
    )


@dataclass(frozen=True)
class RunConfig:
    """What one run does besides the law and the plant.

    Attributes
    ----------
    duration : float
        Simulated time, s.
    initial : Mapping[str, float]
        Initial state by name (the plant's ``state_names``; SI units), the rest 0.
    reference : Reference
        r(t), held over each control period.
    control_period : float or None
        Law sampling period, s, a whole multiple of the plant's timestep (None: one step).
    disturbances : tuple of Disturbance
        Pushes on the cart or at the pendulum's mass.
    noise : Noise or None
        Measurement noise on the states the law reads (with an estimator: on the measured states), seeded by
        ``seed``.
    seed : int
        Seed of the noise generator.
    estimator : Estimator or None
        The sensors and observer that feed the law an estimate (invpend_mj.sim.observer); None: the law reads the
        state.
    actuation_delay : float
        The force reaches the cart this much after the law commands it, s, whole physics steps (a force drive):
        the actuator's control at step k is the law's of step k - delay / h (0 before t = delay), the package's
        own buffer.
    """

    duration: float = 10.0
    initial: Mapping[str, float] = field(default_factory=dict)
    reference: Reference = field(default_factory=Reference)
    control_period: float | None = None
    disturbances: tuple[Disturbance, ...] = ()
    noise: Noise | None = None
    seed: int = 0
    estimator: Estimator | None = None
    actuation_delay: float = 0.0

    def __post_init__(self):
        if self.seed < 0:
            raise InputError(f"--seed {self.seed}: expected an integer >= 0")


@dataclass
class RunResult:
    """The record of a run (if kept) and how it ended.

    Attributes
    ----------
    columns : tuple of str
        Names of the record's columns (see :func:`columns`).
    data : numpy.ndarray or None
        (rows x columns) record, rows up to where the run stopped; None if the run streamed it
        to its sinks without keeping it.
    stop : str
        "finished", "fell", "end-stop", "non-finite" or "warning".
    message : str
        One line saying when and why the run stopped.
    h : float
        Physics timestep, s.
    control_steps : int
        Physics steps per control period.
    rows : int
        Rows recorded.
    """

    columns: tuple[str, ...]
    data: np.ndarray | None
    stop: str
    message: str
    h: float
    control_steps: int
    rows: int

    def __getitem__(self, name: str) -> np.ndarray:
        """Return one column of the record by name."""
        if self.data is None:
            raise ValueError("this run streamed its record to its sinks without keeping it (keep=False)")
        return self.data[:, self.columns.index(name)]

    @property
    def reference(self) -> np.ndarray:
        """Return the reference r the law was given at each row, in the law's reference unit."""
        return self[self.columns[record.reference_index(self.columns)]]


def initial_data(plant: Plant, model: mujoco.MjModel, initial: Mapping[str, float]) -> mujoco.MjData:
    """Return MjData at the plant's keyframe with the named initial state (``plant.state_names``) set
    (``Plant.set_state``, as a batch sets its rows)."""
    names = plant.state_names
    unknown = set(initial) - set(names)
    if unknown:
        raise InputError(f"initial state {sorted(unknown)}: unknown (states: {', '.join(names)})")
    for name, value in initial.items():
        if not math.isfinite(value):
            raise InputError(f"initial {name} = {value}: expected a finite number")
    for k, angle in enumerate(names[1 : len(plant.hinges) + 1]):
        check_initial_angle(plant, initial.get(angle, 0.0), k)
    data = mujoco.MjData(model)
    plant.reset(data)
    plant.set_state(data.qpos, data.qvel, [initial.get(name, 0.0) for name in names])
    return data


def run(
    plant: Plant,
    law: StateFeedback,
    config: RunConfig = RunConfig(),
    *,
    sinks: Sequence[record.Sink] = (),
    keep: bool = True,
    flush_every: float = 1.0,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Run ``law`` on ``plant`` closed loop and return the record.

    Parameters
    ----------
    plant, law
        The MuJoCo plant and the control law u = -K x + k_r r + k_i xi (N).
    config
        Duration, initial state, reference, control period, pushes, noise.
    sinks
        Each given every block of rows as it is recorded (an MCAP writer, a summary, the linear
        twin): ``flush_every`` s of simulated time, at most BLOCK_ROWS rows (but whole control periods).
    keep
        Hold the whole record (``RunResult.data``); if False only a block is held at a time, so
        that memory does not grow with the duration, and the sinks are the record's only readers.
    progress
        Called with the fraction done after each block.
    """
    model = plant.model
    data = initial_data(plant, model, config.initial)
    h = model.opt.timestep
    nc = control_steps(config.control_period, h)
    n = physics_steps(config.duration, h)
    for d in config.disturbances:
        if d.t >= n * h:
            raise InputError(
                f"--disturbance {d.kind}:{d.target}:{d.size:g}:{d.t:g}: at t = {d.t:g} s, "
                f"not before the run ends at {n * h:g} s"
            )
    names = columns(plant, law, config.estimator)
    block = nc * max(1, min(round(flush_every / h), BLOCK_ROWS) // nc)  # whole control periods
    if keep:
        record.check_memory(n + 1, len(names), config.duration)
    states = plant.state_names
    inputs = Inputs(config.reference, config.disturbances, config.noise, config.seed, h, nc, states)
    force, i_int = law_of([law], states)
    qpos, qvel, qfrc, xfrc, act = data.qpos, data.qvel, data.qfrc_actuator, data.xfrc_applied, data.act
    est = config.estimator.loop(states, plant.force_range, h) if config.estimator is not None else None
    lag = delay_steps(config.actuation_delay, h, plant.drive)
    ia = plant.actuator
    seen: list[tuple] = []  # with an estimator: the measurement and the estimate fed to the law, per control instant
    control, actuate, delayed = actuation(force, plant.allocation(), ctrl=data.ctrl, actuator=ia, nc=nc, h=h,
                                          integral=i_int, estimator=est, lag=lag, seen=seen)  # fmt: skip
    stops = Stops(plant, h)
    tested, tripped = stops.angle, stops.tripped
    read, vx, ix = plant.reader(), plant.dof_x, plant.qpos_x
    cart_body, pend_body = plant.cart_body, plant.pendulum_body
    nozzle = plant.drive == "nozzle"
    iact = int(model.actuator_actadr[ia]) if nozzle and model.actuator_actnum[ia] else -1
    inoz = plant.nozzle_qpos if nozzle else 0
    step, forward = mujoco.mj_step, mujoco.mj_forward
    warned = data.warning.number  # live counters of MuJoCo's warnings
    check, last = WARNING_CHECK, WARNING_CHECK - 1
    recorder = record.Recorder(plant, names, h, nc, n + 1 if keep else min(block, n + 1), sinks, keep)
    stop, message = "finished", f"finished at t = {n * h:g} s"
    rows: list[tuple] = []
    try:
        for k0 in range(0, n + 1, block):
            k1 = min(k0 + block, n + 1)
            given = inputs.block(k0, k1)
            recorder.begin(k0, given)
            r_block, noise, push = given.r, given.noise, given.push
            end = k1 - 1
            j = 0
            for k in range(k0, k1):
                q, v = qpos.tolist(), qvel.tolist()
                state = read(q, v)
                if est is not None and delayed:
                    est.push(state)
                if k % nc == 0:
                    u, c, xi_now = control(state, r_block.item(j), None if noise is None else noise[j].tolist())
                    j += 1
                if lag:
                    actuate()
                if push is not None:
                    xfrc[cart_body, 0] = push["cart"].item(k - k0)
                    xfrc[pend_body, 0] = push["pendulum"].item(k - k0)
                if nozzle:
                    setpoint = act.item(iact) if iact >= 0 else c
                    angle = q[inoz]
                if k < n:
                    step(model, data)
                else:
                    forward(model, data)
                rows.append(
                    (*state, u, qfrc.item(vx), xi_now, setpoint, angle, *q)
                    if nozzle
                    else (*state, u, qfrc.item(vx), xi_now, *q)
                )
                if k < n:
                    warn = k % check == last and warned.any()
                    if warn or tripped(tested(qpos), qpos.item(ix), data.time, k):
                        stop, message = stops.reason(qpos, data.time, k, warnings(data))
                if k == end or stop != "finished":
                    with interrupts.deferred():  # a signal lands between blocks, never inside one
                        block_rows, rows = rows, []
                        recorder.add(block_rows, act.item(iact) if iact >= 0 else 0.0, seen)
                        recorder.flush()
                        seen.clear()
                    if stop != "finished":
                        break
            if progress is not None:
                progress(min(1.0, recorder.rows / (n + 1)))
            if stop != "finished":
                break
    except KeyboardInterrupt as exc:  # SIGINT / SIGTERM: keep every row so far, say when
        with interrupts.deferred():
            recorder.add(rows, act.item(iact) if iact >= 0 else 0.0, seen)
            recorder.flush()
        stopped = interrupts.interrupted(exc)
        stopped.sim_time = max(recorder.rows - 1, 0) * h
        raise stopped from None
    return RunResult(names, recorder.result(), stop, message, h, nc, recorder.rows)
