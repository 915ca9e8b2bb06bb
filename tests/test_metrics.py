"""A run's summary, streamed and read back in chunks, against python-control's step_info and numpy on the
whole record."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from invpend_mj import metrics, scenario
from invpend_mj.signals import Disturbance, Reference
from invpend_mj.simulate import RunConfig

STEP_INFO = {"rise_time_s": "RiseTime", "settling_time_s": "SettlingTime", "overshoot_pct": "Overshoot",
             "time_to_peak_s": "PeakTime"}


@pytest.mark.parametrize("gain", [4.0, -2.5])
def test_step_figures_read_back_in_chunks_are_python_controls_step_info(monkeypatch, gain):
    monkeypatch.setattr(metrics, "CHUNK", 37)  # the spool read back 37 samples at a time
    t = np.linspace(0, 12, 3001)
    y = control.step_response(control.tf([gain * 4], [1, 1.1, 4]), T=t).outputs
    info = control.step_info(y, t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
    f = metrics.response_figures(t, y, step=True)
    assert {k: f[k] for k in STEP_INFO} == {k: info[v] for k, v in STEP_INFO.items()}
    assert abs(f["peak"]) == info["Peak"] and f["steady_state"] == y[-1]


def test_regulation_figures_read_back_in_chunks_are_the_last_sample_outside_two_percent(monkeypatch):
    monkeypatch.setattr(metrics, "CHUNK", 50)
    t = np.arange(4000) * 1e-3
    y = -0.3 * np.exp(-1.5 * t) * np.cos(9 * t)
    f = metrics.response_figures(t, y, step=False)
    outside = np.nonzero(np.abs(y) > 0.02 * np.abs(y).max())[0]
    assert f["settling_time_s"] == t[outside[-1] + 1] and f["peak"] == y[np.argmax(np.abs(y))] == -0.3
    assert f["time_to_peak_s"] == 0.0 and "rise_time_s" not in f


def summaries(sc):
    kept, streamed = scenario.execute(sc), scenario.execute(sc, keep=False)
    assert streamed.result.data is None and streamed.twin is None and streamed.result.rows == kept.result.rows
    return kept, streamed


def test_a_streamed_set_point_run_is_summarised_as_step_info_summarises_its_whole_record(monkeypatch):
    monkeypatch.setattr(metrics, "CHUNK", 101)
    sc = scenario.Scenario("cartpole_katupitiya", "pole-placement-integral", config=RunConfig(
        duration=8, initial={"theta": math.radians(2)}, reference=Reference(0.5), control_period=0.002,
        disturbances=(Disturbance("impulse", "cart", 0.2, 3.0),)))
    kept, streamed = summaries(sc)
    assert streamed.summary == kept.summary
    s, t, x = kept.summary, kept.result["t_s"], kept.result["x_m"]
    info = control.step_info(x, t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
    assert s.output == "x" and {k: getattr(s, k) for k in STEP_INFO} == {k: info[v] for k, v in STEP_INFO.items()}
    assert s.max_force_N == np.abs(kept.result["u_applied_N"]).max() and s.duration_s == t[-1] == 8
    nc = kept.result.control_steps
    assert s.linear_max_abs_diff_x_m == np.abs(kept.twin["x"] - x[::nc]).max() > 0
    assert s.linear_max_abs_diff_theta_rad == np.abs(kept.twin["theta"] - kept.result["theta_rad"][::nc]).max() > 0


def test_a_streamed_nozzle_run_counts_saturated_and_rate_limited_time_as_its_whole_record_does():
    sc = scenario.Scenario("vectored_nozzle_aircraft", "pd-aircraft",
                           config=RunConfig(duration=6, initial={"theta": math.radians(12)}))
    kept, streamed = summaries(sc)
    assert streamed.summary == kept.summary
    h, r = kept.result.h, kept.result
    assert kept.summary.rate_limited_time_s == r["rate_limited"].sum() * h > 0
    assert kept.summary.saturated_time_s == r["saturated"].sum() * h
    outside = np.nonzero(np.abs(r["theta_rad"]) > 0.02 * np.abs(r["theta_rad"]).max())[0]
    assert kept.summary.output == "theta" and kept.summary.settling_time_s == r["t_s"][outside[-1] + 1]
