"""What the rig measures and the estimator that supplies the rest (doc 002 section 2.3.1: only the cart and
pendulum positions are measured, "a state estimator" gives the others).

Sensors (:class:`Sensors`): the measured states (``--measure x,theta``), read through the model's MuJoCo sensors
(a ``jointpos`` on the slide or hinge for a position or angle, a ``jointvel`` for a rate; the bundled models have
them); the package adds the seeded noise (``--noise``, std per state), quantises to ``--counts`` (counts per
revolution for an angle, per SI unit otherwise; a reading is rounded to the nearest count) and delays the reading
by ``--measure-delay-s`` (whole physics steps). The law runs at the control period Tc (``--control-period-s``,
default one step).

Estimators, designed on the law's own linear model (A, B), discretised for Tc with a zero-order hold
(Ad = e^{A Tc}, Bd = integral of e^{A s} B over Tc), y = C x the measured states:

* ``luenberger``: the prediction observer x̂[k+1] = Ad x̂[k] + Bd u[k] + L (y[k] - C x̂[k]), L placed by
  python-control's ``place`` on the dual system (Ad', C') at z = e^{s Tc} of the observer poles s
  (``--observer-poles``; default OBSERVER_SPEEDUP times the law's continuous closed-loop poles);
* ``kalman``: the same form with the steady-state discrete Kalman gain of python-control's ``dlqe``: the
  measurement noise covariance from the sensor settings (std^2, plus a count's width^2 / 12 where quantised; a
  measured state with neither is refused: a perfect sensor has no Kalman gain), the process noise a force on
  the cart (G = Bd) of std ``--process-std-N``, or, unset, the force the law puts out for PROCESS_THETA of theta.

* ``none``: no estimator: the law reads the measurements as they are (doc 001's rig measures every state its
  law feeds back); refused if the law feeds back a state that is not measured.

The law is fed the estimate: u[k] = -K x̂[k] + k_r r + k_i xi. The force in the update is the one the actuator can
apply (the command clipped to the force range). Observability of (Ad, C) is checked; an unobservable set of
measured states is refused by name. The loop of the linear model with the observer has the eigenvalues
eig(Ad - Bd K) and eig(Ad - L C) (the separation principle; :meth:`Observer.closed_loop`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.inputs.checks import poles_of
from invpend_mj.linear.analytic import LinearModel
from invpend_mj.linear.pbh import pbh
from invpend_mj.sim.kalman import kalman_gain, noise_covariance, process_variance
from invpend_mj.sim.measurement import Sensors, find_sensors, sensors

OBSERVER_SPEEDUP = 3.0
"""Default observer poles: this many times the law's continuous closed-loop poles (faster, so that the estimate
settles before the loop does)."""


KINDS = ("luenberger", "kalman", "none")


DISTINCT_Z = 1e-9
"""Least distance between two discrete observer poles: python-control's ``place`` cannot place one pole twice
on one measurement (two poles far left of 1/Tc both land on z = 0)."""


def discretise(lin: LinearModel, tc: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (Ad, Bd) of the force input with a zero-order hold over ``tc`` s (one matrix exponential)."""
    n = len(lin.states)
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n] = lin.A, lin.B[:, 0]
    e = scipy.linalg.expm(block * tc)
    return e[:n, :n], e[:n, n:]


def output_matrix(states: tuple[str, ...], measured: tuple[str, ...]) -> np.ndarray:
    C = np.zeros((len(measured), len(states)))
    for row, name in enumerate(measured):
        C[row, states.index(name)] = 1.0
    return C


@dataclass(frozen=True)
class Observer:
    """A discrete prediction observer x̂[k+1] = Ad x̂ + Bd u + L (y - C x̂) at period ``tc``."""

    kind: str
    states: tuple[str, ...]
    measured: tuple[str, ...]
    tc: float
    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    L: np.ndarray

    @property
    def poles_z(self) -> np.ndarray:
        """The estimation error's eigenvalues, eig(Ad - L C)."""
        return np.linalg.eigvals(self.Ad - self.L @ self.C)

    @property
    def poles_s(self) -> np.ndarray:
        """Their continuous equivalents, log(z) / Tc, 1/s."""
        return np.log(self.poles_z.astype(complex)) / self.tc

    def closed_loop(self, K: np.ndarray) -> np.ndarray:
        """Return the linear loop's matrix in (x, x̂) with u = -K x̂: [[Ad, -Bd K], [L C, Ad - Bd K - L C]]."""
        K = np.atleast_2d(K)
        top = np.hstack([self.Ad, -self.Bd @ K])
        bottom = np.hstack([self.L @ self.C, self.Ad - self.Bd @ K - self.L @ self.C])
        return np.vstack([top, bottom])


def check_observable(Ad: np.ndarray, C: np.ndarray, measured: tuple[str, ...]) -> None:
    """Raise InputError if (Ad, C) is not observable: the PBH test of its dual (Ad', C'), ``linear.pbh``."""
    weakest = pbh(Ad.T, C.T)
    if not weakest.holds:
        raise InputError(
            f"--measure {','.join(measured)}: the states are not observable from these measurements "
            f"({weakest.describe(' of the discrete transition')}); measure a position: x or theta"
        )


def design(
    kind: str,
    lin: LinearModel,
    law: StateFeedback,
    sensors: Sensors,
    tc: float,
    *,
    poles: str | None = None,
    process_std: float | None = None,
) -> Observer:
    """Design the ``kind`` observer of the law's linear model ``lin`` for ``sensors`` at period ``tc``."""
    if kind not in KINDS:
        raise InputError(f"--observer {kind}: expected one of {', '.join(KINDS)}")
    states = lin.states
    Ad, Bd = discretise(lin, tc)
    C = output_matrix(states, sensors.measured)
    if kind == "none":
        if poles is not None or process_std is not None:
            raise InputError("--observer none: the law reads the measurements; no observer poles or process noise")
        blind = [s for s, k in zip(states, np.ravel(law.K)) if k != 0 and s not in sensors.measured]
        if blind:
            raise InputError(
                f"--observer none: the law feeds back {', '.join(blind)}, not measured; measure "
                f"{'them' if len(blind) > 1 else 'it'} or estimate {'them' if len(blind) > 1 else 'it'} "
                f"(--observer luenberger or kalman)"
            )
        return Observer(kind, states, sensors.measured, tc, Ad, Bd, C, np.zeros((len(states), len(C))))
    check_observable(Ad, C, sensors.measured)
    if kind == "luenberger":
        if process_std is not None:
            raise InputError("--process-std-N: the Kalman filter's process noise; not for --observer luenberger")
        s = _observer_poles(poles, law, lin, tc)
        z = np.exp(s * tc)
        L = np.asarray(control.place(Ad.T, C.T, z)).T
    else:
        if poles is not None:
            raise InputError("--observer-poles: the Luenberger observer's; the Kalman gain comes from the noise")
        L = kalman_gain(Ad, Bd, C, noise_covariance(sensors), process_variance(law, lin, process_std))
    return Observer(kind, states, sensors.measured, tc, Ad, Bd, C, L)


def _observer_poles(text: str | None, law: StateFeedback, lin: LinearModel, tc: float) -> np.ndarray:
    """Return the observer's continuous poles: ``--observer-poles`` (finite, distinct, complex ones with their
    conjugates: the table of inputs), or the default; refuse poles that are not stable or that the control period
    ``tc`` maps onto one discrete pole (z = e^{s Tc}: -1e6 and -2e6 1/s are both z = 0 at 1 ms)."""
    n = len(lin.states)
    if text is None:
        return OBSERVER_SPEEDUP * np.asarray(law.closed_loop_poles(lin), dtype=complex)
    poles = np.asarray(poles_of("--observer-poles", text), dtype=complex)
    if len(poles) != n:
        raise InputError(f"--observer-poles {text}: {len(poles)} poles given; the observer has {n} states")
    if np.any(poles.real >= 0):
        raise InputError(f"--observer-poles {text}: expected every pole in the left half-plane (Re < 0)")
    z = np.exp(poles * tc)
    for i in range(n):
        for j in range(i):
            if abs(z[i] - z[j]) < DISTINCT_Z:
                raise InputError(
                    f"--observer-poles {text}: {poles[j]:g} and {poles[i]:g} 1/s give one discrete pole z = "
                    f"{z[i]:.3g} at the {tc:g} s control period; expected poles whose e^(s Tc) differ by at least "
                    f"{DISTINCT_Z:g} (|Re s| below about {-math.log(DISTINCT_Z) / tc:.3g} 1/s)"
                )
    return poles


@dataclass(frozen=True)
class Estimator:
    """What a run needs to feed its law an estimate: the sensors and the observer, and where the estimate starts
    ("measured": the measured states from the first reading, the others 0, as a rig knows them; "true": the
    true state)."""

    sensors: Sensors
    observer: Observer
    start: str = "measured"

    def loop(self, states: tuple[str, ...], force_range: tuple, h: float) -> EstimatorLoop:
        """Return the estimator at work in a run (``force_range``: (lo, hi), floats or a batch's arrays)."""
        return EstimatorLoop(self, states, force_range, h)


class EstimatorLoop:
    """A run's estimator at work: the readings of the last steps (the delay), the measurement at a control
    instant, the estimate and its update. The states are floats (a run's loop) or arrays with one entry per
    simulation (a batch, invpend_mj.sim.batch), with the same operations in the same order, so that a batch's estimates
    equal the one-by-one runs' bit for bit."""

    def __init__(self, est: Estimator, states: tuple[str, ...], force_range, h: float):
        from collections import deque

        obs, sens = est.observer, est.sensors
        if obs.states != states:
            raise InputError(f"the observer's states {obs.states} are not the run's {states}")
        self.channels = tuple((states.index(m), sens.quantum(m)) for m in sens.measured)  # (state, count)
        self.history: deque = deque(maxlen=round(sens.delay / h) + 1)
        # x̂+ = G (x̂, sat(u), y), G = [Ad - L C, Bd, L], as floats: each row's (x̂ and u part, y part)
        n = len(states)
        G = np.hstack([obs.Ad - obs.L @ obs.C, obs.Bd, obs.L])
        self.G = tuple((tuple(map(float, row[: n + 1])), tuple(map(float, row[n + 1 :]))) for row in G)
        self.lo, self.hi = force_range  # floats, or arrays of the batch's plants
        floats = not isinstance(self.lo, np.ndarray)
        pendulum = floats and n == 4 and len(self.channels) == 2
        self.rounding = round if floats else np.round  # both round half to even
        self.direct = self.history.maxlen == 1  # no delay: the reading is the state at the instant
        self.advance = _pendulum_advance(self.G, *force_range) if pendulum else self._advance
        self.start = "direct" if obs.kind == "none" else est.start
        self.xhat: tuple = ()

    def push(self, state: tuple) -> None:
        """Take the state of this step (its reading is used ``delay`` later)."""
        self.history.append(state)

    def measure(self, noise, state: tuple | None = None) -> tuple:
        """Return the measurement at this control instant: the reading ``delay`` ago (the first one before
        that; without a delay, ``state`` if given, else the one pushed last), with this instant's noise (a
        state-vector row, or None), rounded to whole counts."""
        if state is None or not self.direct:
            state = self.history[0]
        rounding = self.rounding
        y = []
        for i, q in self.channels:
            v = state[i] if noise is None else state[i] + noise[i]
            y.append(q * rounding(v / q) if q else v)
        return tuple(y)

    def estimate(self, y: tuple, state: tuple) -> tuple:
        """Return the estimate the law reads now (at the first instant: where it starts)."""
        if not self.xhat or self.start == "direct":
            if self.start == "true":
                self.xhat = tuple(np.array(v) if isinstance(v, np.ndarray) else v for v in state)
            else:
                zero = np.zeros(np.shape(state[0])) if isinstance(state[0], np.ndarray) else 0.0
                x = [zero] * len(state)
                for (i, _), reading in zip(self.channels, y):
                    x[i] = reading
                self.xhat = tuple(x)
        return self.xhat

    def update(self, u, y: tuple) -> None:
        """Advance the estimate one control period: x̂ <- (Ad - L C) x̂ + Bd sat(u) + L y, each entry summed left to
        right (none: the next measurement is the estimate)."""
        if self.start != "direct":
            self.xhat = self.advance(self.xhat, u, y)

    def _advance(self, xhat: tuple, u, y: tuple) -> tuple:
        sat = (
            np.minimum(np.maximum(u, self.lo), self.hi) if isinstance(u, np.ndarray) else min(max(u, self.lo), self.hi)
        )
        z = (*xhat, sat, *y)
        out = []
        for gx, gy in self.G:
            row = gx + gy
            total = row[0] * z[0]
            for gk, v in zip(row[1:], z[1:]):
                total = total + gk * v
            out.append(total)
        return tuple(out)


def _pendulum_advance(G: tuple, lo: float, hi: float):
    """:meth:`EstimatorLoop._advance` for the pendulum from its two encoders (four states, two readings) on floats,
    written out with its 28 gains bound once, the same products summed in the same order: a run's loop is timed."""
    (a0, a1, a2, a3, au), (al0, al1) = G[0]
    (b0, b1, b2, b3, bu), (bl0, bl1) = G[1]
    (c0, c1, c2, c3, cu), (cl0, cl1) = G[2]
    (d0, d1, d2, d3, du), (dl0, dl1) = G[3]

    def advance(xhat: tuple, u: float, y: tuple) -> tuple:
        x0, x1, x2, x3 = xhat
        y0, y1 = y
        s = min(max(u, lo), hi)
        return (
            a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + au * s + al0 * y0 + al1 * y1,
            b0 * x0 + b1 * x1 + b2 * x2 + b3 * x3 + bu * s + bl0 * y0 + bl1 * y1,
            c0 * x0 + c1 * x1 + c2 * x2 + c3 * x3 + cu * s + cl0 * y0 + cl1 * y1,
            d0 * x0 + d1 * x1 + d2 * x2 + d3 * x3 + du * s + dl0 * y0 + dl1 * y1,
        )

    return advance


def from_options(
    plant,
    law: StateFeedback,
    lin: LinearModel,
    *,
    measure: str,
    kind: str,
    poles: str | None,
    counts: str | None,
    delay: float,
    noise: dict[str, float],
    process_std: float | None,
    start: str,
    tc: float,
) -> Estimator:
    """Return the estimator of the command line's options (``--measure`` and the rest) for a run of ``law`` on
    ``plant``, designed on ``lin`` at the control period ``tc``."""
    if lin.states != plant.state_names:
        raise InputError(f"--measure: the law's model has states {lin.states}, the plant {plant.state_names}")
    sens = sensors(measure, plant.state_names, noise=noise, counts=counts, delay=delay, h=plant.model.opt.timestep)
    find_sensors(plant, sens.measured)
    return Estimator(sens, design(kind, lin, law, sens, tc, poles=poles, process_std=process_std), start)


def describe(obs: Observer) -> list[str]:
    """Return the observer's gain and poles as lines of text (``invpend design``, ``invpend run``)."""
    lines = [f"observer: {obs.kind}, measuring {', '.join(obs.measured)}, period {obs.tc:g} s"]
    for s, row in zip(obs.states, obs.L):
        lines.append(f"  L[{s}] = " + ", ".join(f"{v:.6g}" for v in row))
    poles = ", ".join(f"{complex(p).real:.4g}{complex(p).imag:+.4g}j" for p in obs.poles_s)
    lines.append(f"observer poles (continuous equivalents, 1/s): {poles}")
    return lines


def to_json(obs: Observer) -> dict:
    return {
        "kind": obs.kind,
        "measured": list(obs.measured),
        "period_s": obs.tc,
        "L": obs.L.tolist(),
        "poles_z": [[complex(p).real, complex(p).imag] for p in obs.poles_z],
        "poles_s": [[complex(p).real, complex(p).imag] for p in obs.poles_s],
    }
