"""The summary of a run: step-response figures (as python-control's ``step_info`` defines them), force use, outcome.

Definitions (JSON keys carry their units; ``<u>`` is rad for theta, m for x):

* ``output``: the signal the response figures describe: x for a cart set point (a non-zero
  reference in m), theta otherwise (a regulation from an initial state, a force step).
* A step (a non-zero reference, and y settles away from 0): ``peak_<u>``, ``time_to_peak_s``, ``overshoot_pct``,
  ``rise_time_s`` (10 % to 90 % of the final value), ``settling_time_s`` (2 %: the last time
  |y - y_final| > 0.02 |y_final|), ``steady_state_<u>`` (the last sample), defined as
  ``control.step_info`` defines them on the recorded samples (a test compares the two).
* A regulation (zero reference, or a response that returns to 0, such as theta after doc
  001's step, whose transfer function has a zero at s = 0): ``peak_<u>`` = max |y|,
  ``time_to_peak_s`` its time, ``settling_time_s`` the last time |y| > 0.02 max |y|,
  ``steady_state_<u>`` the last sample; no rise time.
* Between the samples (``response_figures(between=True)``, the documents' numbers in ``invpend reproduce``):
  a time read off the samples moves in steps of h as h shrinks, which no extrapolation in h can remove; so
  each crossing (10 %, 90 %, the 2 % band) is taken where the line between the two samples around it
  crosses, and the time to the peak at the vertex of the parabola through the peak and its neighbours:
  errors of order h^2, smooth in h.
* ``max_force_N`` = max |applied force|, ``force_limit_N``, ``max_force_ratio``,
  ``saturated_time_s`` / ``rate_limited_time_s`` (time with the flag set),
  ``fell``, ``stop``, ``stop_message``, ``duration_s`` (simulated time reached),
  ``equilibrium_offset_deg`` (the upright equilibrium's hinge angle less qpos0's, ``chain.Chain``; per
  hinge for a chain), ``integrator`` and ``timestep_s`` (the model's, as the run used them),
  ``error_est_theta_rad`` when asked (``--error-estimate``: theta's discretisation error, analysis.convergence).

:class:`Summary` is a run's sink (``invpend_mj.sim.record.Sink``): it keeps running figures and
spools the output's samples (8 bytes each) to an unnamed temporary file, which the figures that
need the final value (rise and settling times) read back in chunks once the run has ended; so a
run's summary needs no more memory for four hours than for ten seconds.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from invpend_mj.sim import record
from invpend_mj.sim.simulate import RunResult

CHUNK = 1 << 16
"""Samples read back from the spool at a time."""


@dataclass(frozen=True)
class Figures:
    """One output's step or regulation figures (module docstring), in the output's SI unit and s; a step's overshoot
    and rise time, None for a regulation."""

    peak: float
    time_to_peak_s: float
    settling_time_s: float
    steady_state: float
    overshoot_pct: float | None = None
    rise_time_s: float | None = None


def force_ratio(max_force: float, limit: float) -> float:
    """Return the largest applied force over the actuator's limit (0 for an unlimited actuator)."""
    return max_force / limit if math.isfinite(limit) else 0.0


@dataclass(frozen=True)
class RunSummary:
    """The summary of one run (module docstring); ``to_json`` gives its JSON object."""

    output: str
    unit: str
    peak: float
    time_to_peak_s: float
    settling_time_s: float
    steady_state: float
    max_force_N: float
    force_limit_N: float
    max_force_ratio: float
    saturated_time_s: float
    rate_limited_time_s: float
    stop: str
    stop_message: str
    duration_s: float
    equilibrium_offset_deg: float | list[float]
    integrator: str
    timestep_s: float
    overshoot_pct: float | None = None
    rise_time_s: float | None = None
    linear_max_abs_diff_theta_rad: float | None = None
    linear_max_abs_diff_x_m: float | None = None
    error_est_theta_rad: float | None = None

    @property
    def fell(self) -> bool:
        return self.stop == "fell"

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {
            "output": self.output,
            f"peak_{self.unit}": self.peak,
            "time_to_peak_s": self.time_to_peak_s,
        }
        if self.rise_time_s is not None:
            out.update(overshoot_pct=self.overshoot_pct, rise_time_s=self.rise_time_s)
        out["settling_time_s"] = self.settling_time_s
        out[f"steady_state_{self.unit}"] = self.steady_state
        for name in ("max_force_N", "force_limit_N", "max_force_ratio", "saturated_time_s", "rate_limited_time_s"):
            out[name] = getattr(self, name)
        out.update(fell=self.fell, stop=self.stop, stop_message=self.stop_message, duration_s=self.duration_s)
        out["equilibrium_offset_deg"] = self.equilibrium_offset_deg
        out.update(integrator=self.integrator, timestep_s=self.timestep_s)
        for name in ("linear_max_abs_diff_theta_rad", "linear_max_abs_diff_x_m", "error_est_theta_rad"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out


class Signal:
    """One output's samples y_i at times ``time(i)``: running extremes, and the samples spooled for a second pass."""

    def __init__(self, time: Callable[[int], float]):
        self.t, self.n = time, 0
        self.peak_abs, self.peak_value, self.i_peak = -1.0, math.nan, 0
        self.y_max, self.y_min, self.last = -math.inf, math.inf, math.nan
        self.spool = tempfile.TemporaryFile()

    def add(self, y: np.ndarray) -> None:
        if not len(y):
            return
        a = np.abs(y)
        i = int(np.argmax(a))
        if a[i] > self.peak_abs:  # strictly: the first of equal peaks, as numpy's argmax
            self.peak_abs, self.peak_value, self.i_peak = float(a[i]), float(y[i]), self.n + i
        self.y_max, self.y_min = max(self.y_max, float(y.max())), min(self.y_min, float(y.min()))
        self.last = float(y[-1])
        np.ascontiguousarray(y, dtype=float).tofile(self.spool)
        self.n += len(y)

    def chunks(self) -> Iterator[tuple[int, np.ndarray]]:
        """Yield (index of the first sample, samples) over the whole signal, in order."""
        self.spool.seek(0)
        i = 0
        while i < self.n:
            y = np.fromfile(self.spool, count=min(CHUNK, self.n - i))
            yield i, y
            i += len(y)

    def first(self, test: Callable[[np.ndarray], np.ndarray]) -> int:
        """Return the index of the first sample where ``test`` holds."""
        for i, y in self.chunks():
            hit = np.nonzero(test(y))[0]
            if len(hit):
                return i + int(hit[0])
        raise ValueError("no sample passes the test")

    def last_index(self, test: Callable[[np.ndarray], np.ndarray]) -> int | None:
        """Return the index of the last sample where ``test`` holds, or None."""
        found = None
        for i, y in self.chunks():
            hit = np.nonzero(test(y))[0]
            if len(hit):
                found = i + int(hit[-1])
        return found

    def value(self, i: int) -> float:
        """Return sample i."""
        self.spool.seek(8 * i)
        return float(np.fromfile(self.spool, count=1)[0])

    def _between(self, i: int, g: Callable[[float], float]) -> float:
        """Return the time between samples i and i + 1 where g(y), taken linear between them, is 0 (g(y_i) and
        g(y_i+1) of opposite signs, or one of them 0)."""
        gi, gj = g(self.value(i)), g(self.value(i + 1))
        t0, t1 = self.t(i), self.t(i + 1)
        return t0 if gi == gj else t0 + (t1 - t0) * gi / (gi - gj)

    def _reached(self, level: float, s: float, between: bool) -> float:
        """Return the time y first reaches ``level`` moving in the direction of sign ``s``."""
        j = self.first(lambda y: s * (y - level) >= 0)
        return self._between(j - 1, lambda y: s * (y - level)) if between and j > 0 else self.t(j)

    def figures(self, *, step: bool, between: bool = False) -> Figures:
        """Return the step or regulation figures (module docstring) of the whole signal; ``between``: the times
        between the samples (module docstring)."""
        yf = self.last
        if step and abs(yf) > 1e-3 * self.peak_abs:
            s = np.sign(yf)
            rise = self._reached(0.9 * yf, s, between) - self._reached(0.1 * yf, s, between)
            outside = self.last_index(lambda y: np.abs(y / yf - 1) >= 0.02)
            band = lambda y: abs(y / yf - 1) - 0.02
            y_os = self.y_max if s > 0 else -self.y_min
            dy = abs(y_os) - abs(yf)
            overshoot: float | None = float(abs(100.0 * dy / yf)) if dy > 0 else 0.0
            rise_time: float | None = float(rise)
        else:
            outside = self.last_index(lambda y: np.abs(y) > 0.02 * self.peak_abs)
            band = lambda y: abs(y) - 0.02 * self.peak_abs
            overshoot = rise_time = None
        settled = 0 if outside is None else outside + 1
        if settled >= self.n:
            settling = math.nan
        elif between and outside is not None:
            settling = self._between(outside, band)
        else:
            settling = self.t(settled)
        i = self.i_peak
        peak_time = self.t(i)
        if between and 0 < i < self.n - 1:  # the vertex of the parabola through the peak and its neighbours
            a, b, c = self.value(i - 1), self.value(i), self.value(i + 1)
            curve = a - 2 * b + c
            if curve != 0:
                peak_time += (self.t(i + 1) - self.t(i)) * (a - c) / (2 * curve)
        return Figures(
            peak=self.peak_value,
            time_to_peak_s=peak_time,
            settling_time_s=settling,
            steady_state=yf,
            overshoot_pct=overshoot,
            rise_time_s=rise_time,
        )


def response_figures(t: np.ndarray, y: np.ndarray, *, step: bool, between: bool = False) -> Figures:
    """Return the step or regulation figures (module docstring) of samples ``y`` at times ``t`` (s); ``between``:
    the times between the samples."""
    signal = Signal(lambda i: float(t[i]))
    with signal.spool:
        signal.add(np.asarray(y, dtype=float).ravel())
        return signal.figures(step=step, between=between)


class Summary:
    """A run's summary, built from its record as the run streams it (``write``), finished by :meth:`finish`;
    a context manager that closes its spools."""

    def __init__(
        self,
        columns: tuple[str, ...],
        h: float,
        *,
        reference_unit: str,
        force_limit: float,
        offset_deg: float | list[float] = 0.0,
        integrator: str = "",
    ):
        self.h, self.force_limit, self.reference_unit, self.offset_deg = h, force_limit, reference_unit, offset_deg
        self.integrator = integrator
        self.at = {name: columns.index(name) for name in ("t_s", "u_applied_N", "saturated", "rate_limited")}
        self.at["r"] = record.reference_index(columns)
        time = lambda i: float(i * h)  # the record's t_s, k h
        self.outputs = {"theta": (2, Signal(time))}  # the pendulum's theta, a chain's first link's: after t_s, x_m
        if reference_unit == "m":  # a cart set point: x is the output if the reference is stepped
            self.outputs["x"] = (columns.index("x_m"), Signal(time))
        self.stepped, self.max_force, self.saturated, self.rate_limited = False, 0.0, 0, 0
        self.t_last = 0.0

    def __enter__(self) -> Summary:
        return self

    def __exit__(self, *exc) -> None:
        """Close the spools (their unnamed files go with them)."""
        for _, signal in self.outputs.values():
            signal.spool.close()

    def write(self, block: np.ndarray) -> None:
        at = self.at
        self.stepped = self.stepped or bool(np.any(block[:, at["r"]] != 0))
        self.max_force = float(np.maximum(self.max_force, np.abs(block[:, at["u_applied_N"]]).max()))  # nan stays
        self.saturated += int(np.count_nonzero(block[:, at["saturated"]]))
        self.rate_limited += int(np.count_nonzero(block[:, at["rate_limited"]]))
        self.t_last = float(block[-1, at["t_s"]])
        for column, signal in self.outputs.values():
            signal.add(block[:, column])

    def finish(
        self, result: RunResult, twin_diff: dict[str, float] | None = None, error_est: float | None = None
    ) -> RunSummary:
        """Return the summary of the run that ended as ``result`` (``twin_diff``: the linear twin's differences;
        ``error_est``: theta's discretisation error estimate, analysis.convergence)."""
        output = "x" if self.reference_unit == "m" and self.stepped else "theta"
        signal = self.outputs[output][1]
        figures = signal.figures(step=self.stepped)
        limit = self.force_limit
        return RunSummary(
            output=output,
            unit="m" if output == "x" else "rad",
            peak=figures.peak,
            time_to_peak_s=figures.time_to_peak_s,
            settling_time_s=figures.settling_time_s,
            steady_state=figures.steady_state,
            overshoot_pct=figures.overshoot_pct,
            rise_time_s=figures.rise_time_s,
            max_force_N=self.max_force,
            force_limit_N=limit,
            max_force_ratio=force_ratio(self.max_force, limit),
            saturated_time_s=float(self.saturated * self.h),
            rate_limited_time_s=float(self.rate_limited * self.h),
            stop=result.stop,
            stop_message=result.message,
            duration_s=self.t_last,
            equilibrium_offset_deg=self.offset_deg,
            integrator=self.integrator,
            timestep_s=self.h,
            linear_max_abs_diff_theta_rad=twin_diff["theta"] if twin_diff else None,
            linear_max_abs_diff_x_m=twin_diff["x"] if twin_diff else None,
            error_est_theta_rad=error_est,
        )
