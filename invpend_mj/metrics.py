"""The summary of a run: step-response figures (python-control's ``step_info``), force use, outcome.

Definitions (JSON keys carry their units; ``<u>`` is rad for theta, m for x):

* ``output``: the signal the response figures describe: x for a cart set point (a non-zero
  reference in m), theta otherwise (a regulation from an initial state, a force step).
* A step (a non-zero reference, and y settles away from 0): ``peak_<u>``, ``time_to_peak_s``, ``overshoot_pct``,
  ``rise_time_s`` (10 % to 90 % of the final value), ``settling_time_s`` (2 %: the last time
  |y - y_final| > 0.02 |y_final|), ``steady_state_<u>`` (the last sample), all from
  ``control.step_info`` on the recorded samples.
* A regulation (zero reference, or a response that returns to 0, such as theta after doc
  001's step, whose transfer function has a zero at s = 0): ``peak_<u>`` = max |y|,
  ``time_to_peak_s`` its time, ``settling_time_s`` the last time |y| > 0.02 max |y|,
  ``steady_state_<u>`` the last sample; no rise time.
* ``max_force_N`` = max |applied force|, ``force_limit_N``, ``max_force_ratio``,
  ``saturated_time_s`` / ``rate_limited_time_s`` (time with the flag set),
  ``fell``, ``stop``, ``stop_message``, ``duration_s`` (simulated time reached).
"""

from __future__ import annotations

import math

import control
import numpy as np

from .simulate import RunResult

UNITS = {"theta": ("theta_rad", "rad"), "x": ("x_m", "m")}


def response_figures(t: np.ndarray, y: np.ndarray, *, step: bool, unit: str) -> dict:
    """Return the step or regulation figures of ``y`` (see the module docstring)."""
    if step and abs(y[-1]) > 1e-3 * np.max(np.abs(y)):
        info = control.step_info(y, t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
        i_peak = int(np.argmax(np.abs(y)))
        return {
            f"peak_{unit}": float(y[i_peak]),
            "time_to_peak_s": float(info["PeakTime"]),
            "overshoot_pct": float(info["Overshoot"]),
            "rise_time_s": float(info["RiseTime"]),
            "settling_time_s": float(info["SettlingTime"]),
            f"steady_state_{unit}": float(y[-1]),
        }
    a = np.abs(y)
    i_peak = int(np.argmax(a))
    outside = np.nonzero(a > 0.02 * a[i_peak])[0]
    settle = (
        float(t[outside[-1] + 1])
        if len(outside) and outside[-1] + 1 < len(t)
        else (float(t[0]) if not len(outside) else math.nan)
    )
    return {
        f"peak_{unit}": float(y[i_peak]),
        "time_to_peak_s": float(t[i_peak]),
        "settling_time_s": settle,
        f"steady_state_{unit}": float(y[-1]),
    }


def summary(
    result: RunResult, *, force_limit: float, reference_unit: str, twin: dict[str, np.ndarray] | None = None
) -> dict:
    """Return the run's summary dict (module docstring); ``twin`` adds the linear-vs-MuJoCo differences."""
    t = result["t_s"]
    stepped = bool(np.any(result.reference != 0))
    output = "x" if reference_unit == "m" and stepped else "theta"
    column, unit = UNITS[output]
    out: dict[str, object] = {"output": output}
    out.update(response_figures(t, result[column], step=stepped, unit=unit))
    force = np.abs(result["u_applied_N"])
    out["max_force_N"] = float(force.max())
    out["force_limit_N"] = force_limit
    out["max_force_ratio"] = float(force.max() / force_limit) if math.isfinite(force_limit) else 0.0
    out["saturated_time_s"] = float(result["saturated"].sum() * result.h)
    out["rate_limited_time_s"] = float(result["rate_limited"].sum() * result.h)
    out["fell"] = result.stop == "fell"
    out["stop"] = result.stop
    out["stop_message"] = result.message
    out["duration_s"] = float(t[-1])
    if twin is not None:
        nc = result.control_steps
        n = min(len(twin["t"]), len(t[::nc]))
        out["linear_max_abs_diff_theta_rad"] = float(np.max(np.abs(twin["theta"][:n] - result["theta_rad"][::nc][:n])))
        out["linear_max_abs_diff_x_m"] = float(np.max(np.abs(twin["x"][:n] - result["x_m"][::nc][:n])))
    return out
