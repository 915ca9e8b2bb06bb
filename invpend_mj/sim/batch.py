"""Many closed-loop runs at once on ``mujoco.batch`` (MuJoCo's thread pool), the law in numpy.

Each simulation starts from its own initial state (and may run its own model variant, through
``Batch.set_models``); every control period the law is evaluated for all simulations at once
with the same operations, in the same order, as :func:`invpend_mj.sim.simulate.run`
(``steps.law_force``, ``Plant.ctrl``), so a batched run equals the one-by-one runs bit for
bit. Every ``FALL_CHECK`` s (and every step of the final window, and every step at which a cart is
where MuJoCo's limit on its slide acts) the stop rules of single runs (``steps.stop_reason``) are
applied to each simulation: one that falls (|theta| within 1 deg of the hinge's range), reaches the
slide's end ("end-stop", at the step it does, as a single run), turns non-finite, or that MuJoCo
reset as unstable stops stepping and says so; a caller's ``decide`` may end a run earlier still with
a proven answer (invpend_mj.analysis.certify: "back", "lost"); MuJoCo's warning counters, which are not among
``mujoco.batch``'s bound fields, are read once at the end, and a simulation whose counters rose ends as
"warning" too.
Each simulation may carry measurement noise of its own seed (the numbers ``signals.Noise.stream`` gives a single
run of that seed), and the law may read an estimator's estimate (invpend_mj.sim.observer), as single runs do. With
``summarise`` the batch also keeps each run's theta at every step and its force use, checks the stop rules every
step, as a single run does, and ends with each run's summary (``metrics.RunSummary``'s figures, the same numbers
``invpend run`` reports). No pushes here: a batch sweeps initial states, models, gains and noise seeds.
"""

from __future__ import annotations

import math
import os
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch

from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant, allocate
from invpend_mj.sim import metrics
from invpend_mj.sim.observer import Estimator
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.steps import control_steps, delay_steps, law_force, law_gains, physics_steps, stop_reason

FALL_CHECK = 0.01
"""How often a batch applies the stop rules, s (a stop is timed to within this; every step with ``summarise``)."""
DECIDE_EVERY = 5
"""A batch's ``decide`` is asked every DECIDE_EVERY x FALL_CHECK s (a decision is a proof: asking less often only
ends a run a little later)."""
NOISE_BLOCK = 1024
"""Control instants of noise drawn at a time for each simulation."""
SUMMARY = (
    "stop",
    "fell",
    "peak_rad",
    "time_to_peak_s",
    "settling_time_s",
    "steady_state_rad",
    "max_force_N",
    "force_limit_N",
    "max_force_ratio",
    "saturated_time_s",
    "rate_limited_time_s",
    "duration_s",
)
"""The figures of a run's summary a batch gives (``summarise``): ``invpend run``'s JSON keys of a regulation."""


@dataclass
class BatchResult:
    """Outcome of each simulation of a batch.

    Attributes
    ----------
    final : numpy.ndarray
        (nsim x n) state in the plant's ``state_names`` at the end (or when it stopped).
    stop : numpy.ndarray
        (nsim,) str: "finished", "fell", "end-stop", "non-finite" or "warning" (``steps.stop_reason``), or a decision of
        ``decide``: "back" (proven brought back) or "lost" (proven not).
    stop_time : numpy.ndarray
        (nsim,) time the stop was seen, s, within FALL_CHECK of it (nan if it finished).
    tail_max_abs_theta : numpy.ndarray
        (nsim,) max |theta| (a chain's: of every link's angle) over the last ``tail`` s of the run, rad (inf
        if it stopped).
    steps : int
        Physics steps per simulation.
    summaries : list of dict or None
        With ``summarise``: each run's summary (SUMMARY's keys), else None.
    """

    final: np.ndarray
    stop: np.ndarray
    stop_time: np.ndarray
    tail_max_abs_theta: np.ndarray
    steps: int
    summaries: list[dict] | None = None

    @property
    def fell(self) -> np.ndarray:
        """(nsim,) bool: stopped because |theta| reached the fall limit."""
        return self.stop == "fell"


def run_batch(
    plant: Plant | Sequence[Plant],
    law: StateFeedback | Sequence[StateFeedback],
    initial: np.ndarray,
    *,
    duration: float,
    reference: Reference = Reference(),
    control_period: float | None = None,
    tail: float = 1.0,
    nthread: int | None = None,
    decide: Callable[..., np.ndarray] | None = None,
    noise: np.ndarray | None = None,
    seeds: Sequence[int] | None = None,
    estimator: Estimator | None = None,
    actuation_delay: float = 0.0,
    summarise: bool = False,
    progress: Callable[[float], None] | None = None,
) -> BatchResult:
    """Run ``law`` from each row of ``initial`` and return every simulation's outcome.

    Parameters
    ----------
    plant
        One Plant for all simulations, or one per simulation (model variants of the same
        sizes and addresses, e.g. the nozzle-limit cases; run through ``Batch.set_models``).
    law
        One law for all simulations, or one per simulation (a grid of gains; each law's
        integral state, if any, must be the same state).
    initial
        (nsim x n) initial states in the plant's ``state_names`` order, SI units, added to the keyframe's.
    duration, reference, control_period
        As for :class:`invpend_mj.sim.simulate.RunConfig`.
    tail
        Length of the final window over which ``tail_max_abs_theta`` is taken, s.
    nthread
        Threads of the batch (default: the CPUs of this machine).
    decide
        decide(state, qpos, qvel, act, ctrl, t, active) -> (nsim,) int, called every DECIDE_EVERY x FALL_CHECK s with
        the states (``state_names``), the batch's arrays and which runs go on: 1 ends the run as "back", -1 as
        "lost" (a certificate's decisions, analysis.certify.Decider; the verdicts of ended runs are not read).
    noise, seeds
        Measurement noise on the states the law reads: its std per state (``state_names``, SI units), and each
        simulation's seed (``signals.Noise``; None: no noise).
    estimator
        The sensors and observer that feed the law an estimate (invpend_mj.sim.observer; the noise on the measured
        states), the same for every simulation.
    actuation_delay
        As for :class:`invpend_mj.sim.simulate.RunConfig`.
    summarise
        Keep each run's summary (``BatchResult.summaries``).
    """
    plants = list(plant) if isinstance(plant, Sequence) else [plant]
    p0 = plants[0]
    initial = np.atleast_2d(np.asarray(initial, dtype=float))
    nsim = len(initial)
    states = p0.state_names
    if nsim == 0 or initial.shape[1] != len(states):
        raise InputError(
            f"initial states of shape {initial.shape}: expected (nsim >= 1) x {len(states)} ({', '.join(states)})"
        )
    model = p0.model
    h = model.opt.timestep
    nc = control_steps(control_period, h)
    n = physics_steps(duration, h)
    b = batch.Batch(model, nsim=nsim, nthread=nthread or os.cpu_count() or 1)
    if len(plants) > 1:
        b.set_models([p.model for p in plants])
    b.reset(keyframe=p0.key) if p0.key is not None else b.reset()
    qpos, qvel, ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
    read, qT, vT = p0.reader(), qpos.T, qvel.T  # the states, as arrays over the simulations
    act = b.bind("act") if model.na else None
    nh = len(p0.hinges)
    ith, sgn, thr = list(p0.qpos_thetas), np.array(p0.theta_signs), np.array(p0.theta_refs)
    qpos[:] = p0.upright_qpos  # as Plant.reset: the pendulum upright, wherever qpos0 puts it
    qpos[:, p0.qpos_x] += initial[:, 0]
    qvel[:, p0.dof_x] += initial[:, nh + 1]
    for k, (iq, iv) in enumerate(zip(p0.qpos_thetas, p0.dof_thetas)):
        qpos[:, iq] += sgn[k] * initial[:, 1 + k]
        qvel[:, iv] += sgn[k] * initial[:, nh + 2 + k]
    if len({p.drive for p in plants}) > 1 or len({(p.actuator, p.qpos_x, p.qpos_thetas) for p in plants}) > 1:
        raise InputError("a batch's model variants must share their drive and addresses")
    # each simulation allocates its force with its own plant's numbers (thrust, gear, nozzle limit)
    per_ctrl, thrust, limit = (
        np.array([getattr(p, f) for p in plants]) if len(plants) > 1 else getattr(p0, f)
        for f in ("force_per_ctrl", "thrust", "nozzle_limit")
    )
    laws = list(law) if isinstance(law, Sequence) else [law]
    gains: tuple[float, ...] | tuple[np.ndarray, ...]
    k_r: float | np.ndarray
    k_i: float | np.ndarray
    if len(laws) > 1:  # per-simulation gains: the same expression, elementwise
        gains = tuple(np.array(k) for k in zip(*(law_gains(lw, states) for lw in laws)))
        k_r, k_i = np.array([lw.k_r for lw in laws], dtype=float), np.array([lw.k_i for lw in laws], dtype=float)
    else:
        gains, k_r, k_i = law_gains(laws[0], states), float(laws[0].k_r), float(laws[0].k_i)
    force = law_force(gains, k_r, k_i)
    integral = {lw.integral_of for lw in laws}
    if len(integral) > 1:
        raise ValueError(f"laws integrate different states {sorted(map(str, integral))}; one batch needs one")
    integral_of = integral.pop()
    i_int = states.index(integral_of) if integral_of else 0
    integrates = integral_of is not None or bool(np.any(k_i))
    tc = nc * h
    r_control = reference(np.arange(n // nc + 1) * tc)
    if noise is not None and (seeds is None or len(seeds) != nsim):
        raise ValueError("noise needs one seed per simulation")
    loop = None
    if estimator is not None:
        loop = estimator.loop(states, tuple(np.array(r) for r in zip(*(p.force_range for p in plants))), h)
        if len(plants) == 1:
            loop.lo, loop.hi = p0.force_range
    delayed = loop is not None and not loop.direct
    lag = delay_steps(actuation_delay, h, p0.drive)
    pending = deque([np.zeros(nsim)] * lag, maxlen=lag + 1)  # the controls on their way to the actuator
    measured = Measured(noise, seeds, loop)
    trace = Trace(plants, nsim, n, force_range=[p.force_range for p in plants]) if summarise else None
    qfrc = b.bind("qfrc_actuator") if summarise else None
    xi = np.zeros(nsim)
    active = np.ones(nsim, dtype=bool)
    stop = np.full(nsim, "finished", dtype=object)
    stop_time = np.full(nsim, math.nan)
    sim_time = b.bind("time")
    tail_max = np.zeros(nsim)
    tail_start = n - round(tail / h)
    fall, slide, ix = p0.fall_limit, p0.slide, p0.qpos_x
    limited = slide.limited
    check_every = 1 if summarise else max(1, round(FALL_CHECK / h))
    decide_every = DECIDE_EVERY * max(1, round(FALL_CHECK / h))
    all_active = True
    j = 0
    for k in range(n):
        if loop is not None and (delayed or k % nc == 0):
            loop.push(tuple(np.array(v) for v in read(qT, vT)))  # a copy: the rows move as it steps
        if k % nc == 0:
            state = measured(read(qT, vT), j)
            r = r_control[j]
            u = force(state, r, xi)
            measured.update(u)
            if integrates:  # else xi is never read
                xi += tc * (r - state[i_int])
            c = allocate(u, p0.drive, per_ctrl, thrust, limit)
            ctrl[:, p0.actuator] = c
            j += 1
        if lag:
            pending.append(c)
            ctrl[:, p0.actuator] = pending[0]
        if trace is not None:
            trace.before(k, sgn[0] * (qpos[:, ith[0]] - thr[0]), u, active)
            if k == 0:
                trace.before_first(b)
        if all_active:
            b.step()
        else:
            b.step(active)
        if trace is not None:
            trace.after(qfrc, ctrl, act)
        in_tail = k + 1 >= tail_start
        at_end = slide.reached(qpos[:, ix]) & active if limited else None  # every step: a touch is brief
        if in_tail or (k + 1) % check_every == 0 or (at_end is not None and at_end.any()):
            angles = sgn * (qpos[:, ith] - thr)  # (nsim x links)
            th_abs = np.abs(angles[:, 0]) if nh == 1 else np.abs(angles).max(axis=1)  # max keeps a nan
            reset = sim_time < (k + 0.5) * h
            newly = active & (~(th_abs < fall) | reset)
            if at_end is not None:
                newly |= at_end
            if newly.any():
                for i in np.flatnonzero(newly):
                    worst = angles[i, int(np.argmax(np.where(np.isnan(angles[i]), np.inf, np.abs(angles[i]))))]
                    q = float(qpos[i, ix])
                    stop[i] = stop_reason(worst, (k + 1) * h, fall, reset=bool(reset[i]), q=q, slide=slide)[0]
                stop_time[newly] = (k + 1) * h
                if trace is not None:
                    trace.count[newly] = k + 1
                active &= ~newly
                all_active = False
                if not active.any():
                    break
            if decide is not None and (k + 1) % decide_every == 0 and active.any():
                verdict = decide(read(qT, vT), qpos, qvel, act, ctrl, (k + 1) * h, active)
                for label, newly in (("back", active & (verdict > 0)), ("lost", active & (verdict < 0))):
                    stop[newly], stop_time[newly] = label, (k + 1) * h
                    active &= ~newly
                all_active = bool(active.all())
                if not active.any():
                    break
            if in_tail:
                np.maximum(tail_max, th_abs, out=tail_max)
        if progress is not None and (k + 1) % 1000 == 0:
            progress((k + 1) / n)
    data = mujoco.MjData(model)  # MuJoCo's warning counters, looked at once at the end: those that rose stop it
    for i in np.flatnonzero((stop == "finished") | (stop == "back")):
        b.get_data(int(i), data)
        if data.warning.number.any():
            stop[i], stop_time[i] = "warning", n * h
    summaries = None
    if trace is not None:  # the last sample, as a single run records it: the law at t = n h, then mj_forward
        if loop is not None:
            loop.push(tuple(np.array(v) for v in read(qT, vT)))
        if n % nc == 0:
            u = force(measured(read(qT, vT), j), r_control[j], xi)
            c = allocate(u, p0.drive, per_ctrl, thrust, limit)
            ctrl[:, p0.actuator] = c
        if lag:
            pending.append(c)
            ctrl[:, p0.actuator] = pending[0]
        summaries = trace.finish(b, sgn[0] * (qpos[:, ith[0]] - thr[0]), u, ctrl, act, stop, h)
    tail_max[stop != "finished"] = math.inf
    final = np.column_stack(read(qT, vT))
    return BatchResult(final, stop.astype(str), stop_time, tail_max, n, summaries)


class Measured:
    """What the law reads at control instant j: the states plus each simulation's noise (drawn NOISE_BLOCK
    instants at a time from its seed's generator: the numbers a single run of that seed draws), or, with an
    estimator (invpend_mj.sim.observer), its estimate from the noisy measurements, updated by :meth:`update`."""

    def __init__(self, std: np.ndarray | None, seeds: Sequence[int] | None, estimator=None):
        self.std = None if std is None else np.asarray(std, dtype=float)
        self.streams = [np.random.default_rng(int(seed)) for seed in seeds or ()]
        self.draws = np.empty((0, 0, 0))
        self.estimator, self.y = estimator, ()

    def noise(self, j: int) -> tuple | None:
        """Return each state's noise at control instant j (arrays over the simulations), or None."""
        if self.std is None:
            return None
        if j % NOISE_BLOCK == 0:
            self.draws = np.stack([s.normal(size=(NOISE_BLOCK, len(self.std))) * self.std for s in self.streams])
        return tuple(self.draws[:, j % NOISE_BLOCK, m] for m in range(len(self.std)))

    def __call__(self, state: tuple, j: int) -> tuple:
        noise = self.noise(j)
        if self.estimator is None:
            return state if noise is None else tuple(v + w for v, w in zip(state, noise))
        self.y = self.estimator.measure(noise)
        return self.estimator.estimate(self.y, state)

    def update(self, u: np.ndarray) -> None:
        """Advance the estimate with the force the law put out (nothing without an estimator)."""
        if self.estimator is not None:
            self.estimator.update(u, self.y)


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
                    "peak_rad": fig["peak"],
                    "time_to_peak_s": fig["time_to_peak_s"],
                    "settling_time_s": fig["settling_time_s"],
                    "steady_state_rad": fig["steady_state"],
                    "max_force_N": float(self.max_force[i]),
                    "force_limit_N": limit,
                    "max_force_ratio": float(self.max_force[i]) / limit if math.isfinite(limit) else 0.0,
                    "saturated_time_s": float(self.saturated[i] * h),
                    "rate_limited_time_s": float(self.rate_limited[i] * h),
                    "duration_s": float((m - 1) * h),
                }
            )
        return out
