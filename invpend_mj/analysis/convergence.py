"""Discretisation error estimates (Richardson): how far a MuJoCo number is from its h -> 0 limit.

A run's error depends on its physics step h through the integrator (first order for Euler,
implicit and implicitfast; fourth for RK4: :func:`order`) and, where the law is applied at every
physics step as a stand-in for a continuous law, through its sample-and-hold (first order).

* A run (``invpend run --error-estimate``, ``scenario.execute(error_estimate=True)``) is what it
  says: its law held over its control period (``--control-period-s``, default the model's step,
  a digital controller at that rate). The run is repeated at h/4 with that control period, and
  ``error_est_theta_rad`` = max over the run's instants of |theta_h - theta_h/4| 4^p / (4^p - 1),
  p the integrator's order: the Richardson estimate of the run's own error in theta.
* A document's number (``invpend reproduce``) is about the document's continuous law: the
  scenario is run at h, 2h and 4h with the law at every step, so the hold is refined too (first
  order); :func:`extrapolate` removes the first-order term twice (v1 = 2 v_2h - v_4h,
  v2 = 2 v_h - v_2h, v = (4 v2 - v1) / 3) and estimates what is left as |v2 - v1|, three times
  the formal |v2 - v1| / 3. What reading a number off the samples adds is not smooth in h, and is
  avoided or bounded: a time is read between the samples (invpend_mj.sim.metrics: a crossing on the line
  between two samples, a peak's time at a parabola's vertex; errors of order h^2); a sampled peak
  (:func:`sampled_peak`) is low by at most y'' h^2 / 8, which is at most a quarter of its larger drop
  to a neighbouring sample, b, so the extrapolation's share is at most max(2 b_2h, (8 b_h + b_4h) / 3).
* A search's result (a region of attraction's boundary, the largest push survived) is found at steps h, 2h, 4h
  to a resolution r, each the midpoint of its last bracket (within r / 2 of its own step's boundary), and
  extrapolated as a number is (:func:`extrapolate_search`): the brackets add at most 2.5 r to the value
  (the coefficients 8/3, 2, 1/3 of v = (8 v_h - 6 v_2h + v_4h) / 3) and 3 r to |v2 - v1| (2, 3, 1).
* A number of a loop whose law reads quantised measurements does not converge as h -> 0: its limit
  cycle is not smooth in h (a count flips a step earlier or later). :func:`spread` gives it as
  measured at h, its error estimate the largest difference from the runs at 2h and 4h.
"""

from __future__ import annotations

import mujoco
import numpy as np

from invpend_mj.inputs.table import FINER


def order(model: mujoco.MjModel) -> int:
    """Return the order p in h of the model's integrator: 4 for RK4, 1 for the Euler family."""
    return 4 if model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 else 1


class Trace:
    """A run's sink (``record.Sink``) that keeps one column every ``stride`` rows (the finer run of an estimate)."""

    def __init__(self, column: int, stride: int):
        self.column, self.stride, self.seen = column, stride, 0
        self.values: list[np.ndarray] = []

    def write(self, block: np.ndarray) -> None:
        first = (-self.seen) % self.stride
        self.values.append(block[first :: self.stride, self.column].copy())
        self.seen += len(block)

    def array(self) -> np.ndarray:
        return np.concatenate(self.values) if self.values else np.zeros(0)


class Difference:
    """A run's sink that keeps max |column - reference| over the rows both have (the coarser run of an estimate)."""

    def __init__(self, column: int, reference: np.ndarray):
        self.column, self.reference, self.seen, self.max = column, reference, 0, 0.0

    def write(self, block: np.ndarray) -> None:
        ref = self.reference[self.seen : self.seen + len(block)]
        if len(ref):  # np.maximum: a non-finite difference stays
            self.max = float(np.maximum(self.max, np.abs(block[: len(ref), self.column] - ref).max()))
        self.seen += len(block)


def run_estimate(difference: float, p: int) -> float:
    """Return the Richardson estimate of the coarser run's error from its max difference to the run at h/FINER."""
    return difference * FINER**p / (FINER**p - 1)


def sampled_peak(y: np.ndarray) -> tuple[float, float]:
    """Return the sample of largest |y| (signed) and the bound b on how much the true peak exceeds it
    (module docstring): a quarter of its larger drop to a neighbouring sample."""
    i = int(np.argmax(np.abs(y)))
    drops = [abs(y[i]) - abs(y[j]) for j in (i - 1, i + 1) if 0 <= j < len(y)]
    return float(y[i]), max(drops, default=0.0) / 4


def corner_peak(y: np.ndarray) -> float:
    """Return max |y| of samples whose peak is a corner (a slope that changes sign at once, as where a
    rate-limited ramp meets a falling command): where the line through the two samples before the largest
    |y| meets the line through the two after it (an error of order h^2, where the sampled peak's is h)."""
    a = np.abs(y)
    i = int(np.argmax(a))
    if not 2 <= i < len(a) - 2:
        return float(a[i])
    left, right = a[i - 1] - a[i - 2], a[i + 2] - a[i + 1]  # the slopes, per sample
    if left == right:
        return float(a[i])
    x = (a[i + 1] - right * (i + 1) - a[i - 1] + left * (i - 1)) / (left - right)  # where the lines meet
    return float(a[i - 1] + left * (x - (i - 1)))


def sampled_abs_peak(y: np.ndarray) -> tuple[float, float]:
    """Return max |y| and its sampling bound (:func:`sampled_peak`)."""
    value, bound = sampled_peak(y)
    return abs(value), bound


def spread(v_h: float, v_2h: float, v_4h: float) -> tuple[float, float]:
    """Return (v_h, its spread max |v_h - v_2h|, |v_h - v_4h|): a number that does not converge with h."""
    return float(v_h), float(max(abs(v_h - v_2h), abs(v_h - v_4h)))


def extrapolate(v_h, v_2h, v_4h) -> tuple[float, float]:
    """Return (the h -> 0 value, its error estimate) of a number computed at steps h, 2h, 4h (module docstring).

    Each value is a number, or a sampled peak's (value, bound) (:func:`sampled_peak`).
    """
    (a, qa), (b, qb), (c, qc) = (v if isinstance(v, tuple) else (v, 0.0) for v in (v_h, v_2h, v_4h))
    v1, v2 = 2 * b - c, 2 * a - b
    value, est = (4 * v2 - v1) / 3, max(abs(v2 - v1), 2 * qb, (8 * qa + qc) / 3)
    return float(value), float(est)


def extrapolate_search(v_h: float, v_2h: float, v_4h: float, resolution: float) -> tuple[float, float]:
    """Return (the h -> 0 value, its error estimate) of a search's result at steps h, 2h, 4h, each the midpoint of a
    last bracket at most ``resolution`` wide (module docstring): :func:`extrapolate`, plus 5.5 ``resolution``."""
    value, est = extrapolate(v_h, v_2h, v_4h)
    return value, est + 5.5 * resolution
