"""Many closed-loop runs at once on ``mujoco.batch`` (MuJoCo's thread pool), the law in numpy.

Each simulation starts from its own initial state (``Plant.set_state``; it may run its own model variant,
through ``Batch.set_models``); the law, the actuation delay and the stop rules are the stepping core of single runs
(invpend_mj.sim.core) holding one state per simulation, the same operations in the same order, so a batched run
equals the one-by-one runs bit for bit. Every ``FALL_CHECK`` s (and every step of the final window, and every step
at which a cart is where MuJoCo's limit on its slide acts) the stop rules (``core.Stops``) are applied to each
simulation: one that falls (|theta| within 1 deg of the hinge's range), reaches the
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
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch

from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant, allocate
from invpend_mj.sim.core import Stops, actuation, law_of
from invpend_mj.sim.observer import Estimator
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.steps import control_steps, delay_steps, physics_steps
from invpend_mj.sim.trace import Trace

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
    qpos, qvel, ctrl, sim_time = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl"), b.bind("time")
    act = b.bind("act") if model.na else None
    p0.set_state(qpos, qvel, initial)
    if len({p.drive for p in plants}) > 1 or len({(p.actuator, p.qpos_x, p.qpos_thetas) for p in plants}) > 1:
        raise InputError("a batch's model variants must share their drive and addresses")
    # each simulation allocates its force with its own plant's numbers (thrust, gear, nozzle limit)
    per_ctrl, thrust, limit = (
        np.array([getattr(p, f) for p in plants]) if len(plants) > 1 else getattr(p0, f)
        for f in ("force_per_ctrl", "thrust", "nozzle_limit")
    )
    force, i_int = law_of(list(law) if isinstance(law, Sequence) else [law], states)
    r_control = reference(np.arange(n // nc + 1) * nc * h)
    if noise is not None and (seeds is None or len(seeds) != nsim):
        raise ValueError("noise needs one seed per simulation")
    est = None
    if estimator is not None:
        est = estimator.loop(states, tuple(np.array(r) for r in zip(*(p.force_range for p in plants))), h)
        if len(plants) == 1:
            est.lo, est.hi = p0.force_range
    law_at = actuation(
        force,
        lambda u: allocate(u, p0.drive, per_ctrl, thrust, limit),
        ctrl=ctrl,
        actuator=p0.actuator,
        nc=nc,
        h=h,
        integral=i_int,
        estimator=est,
        lag=delay_steps(actuation_delay, h, p0.drive),
        zero=np.zeros(nsim),
    )
    read, qT, vT = p0.reader(), qpos.T, qvel.T  # the states, as arrays over the simulations
    noises = Noises(noise, seeds)
    i0, sgn0, thr0 = p0.qpos_thetas[0], p0.theta_signs[0], p0.theta_refs[0]
    trace = Trace(plants, nsim, n, force_range=[p.force_range for p in plants]) if summarise else None
    qfrc = b.bind("qfrc_actuator") if summarise else None
    stops = Stops(p0, h)
    ix, at_end = p0.qpos_x, stops.at_end
    active = np.ones(nsim, dtype=bool)
    stop = np.full(nsim, "finished", dtype=object)
    stop_time = np.full(nsim, math.nan)
    tail_max = np.zeros(nsim)
    tail_start = n - round(tail / h)
    check_every = 1 if summarise else max(1, round(FALL_CHECK / h))
    decide_every = DECIDE_EVERY * max(1, round(FALL_CHECK / h))
    all_active = True

    u = np.zeros(nsim)  # the law's force, held over each control period

    def command(k: int) -> None:  # the law's part of step k, through the one core, as in a single run
        nonlocal u
        if law_at.delayed or k % nc == 0:
            state = read(qT, vT)
            if est is not None:  # copies: the rows move as it steps, and the estimator keeps its readings
                state = tuple(map(np.array, state))
                if law_at.delayed:
                    est.push(state)
            if k % nc == 0:
                u = law_at.control(state, r_control[k // nc], noises(k // nc))[0]
        law_at.actuate()

    for k in range(n):
        command(k)
        if trace is not None:
            trace.before(k, sgn0 * (qpos[:, i0] - thr0), u, active)
            if k == 0:
                trace.before_first(b)
        if all_active:
            b.step()
        else:
            b.step(active)
        if trace is not None:
            trace.after(qfrc, ctrl, act)
        in_tail = k + 1 >= tail_start
        touch = at_end(qpos[:, ix]) & active if at_end is not None else None  # every step: a touch is brief
        if in_tail or (k + 1) % check_every == 0 or (touch is not None and touch.any()):
            th_abs = stops.theta(qpos)
            newly = active & stops.tripped(th_abs, qpos[:, ix], sim_time, k)
            if newly.any():
                for i in np.flatnonzero(newly):
                    stop[i] = stops.reason(qpos[i], sim_time[i], k)[0]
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
        command(n)
        summaries = trace.finish(b, sgn0 * (qpos[:, i0] - thr0), u, ctrl, act, stop, h)
    tail_max[stop != "finished"] = math.inf
    final = np.column_stack(read(qT, vT))
    return BatchResult(final, stop.astype(str), stop_time, tail_max, n, summaries)


class Noises:
    """Each simulation's measurement noise at control instant j: its std per state times normal draws from its
    seed's generator, NOISE_BLOCK instants at a time (the numbers a single run of that seed draws)."""

    def __init__(self, std: np.ndarray | None, seeds: Sequence[int] | None):
        self.std = None if std is None else np.asarray(std, dtype=float)
        self.streams = [np.random.default_rng(int(seed)) for seed in seeds or ()]
        self.draws = np.empty((0, 0, 0))

    def __call__(self, j: int) -> tuple | None:
        """Return each state's noise at control instant j (arrays over the simulations), or None."""
        if self.std is None:
            return None
        if j % NOISE_BLOCK == 0:
            self.draws = np.stack([s.normal(size=(NOISE_BLOCK, len(self.std))) * self.std for s in self.streams])
        return tuple(self.draws[:, j % NOISE_BLOCK, m] for m in range(len(self.std)))
