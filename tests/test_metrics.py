"""A run's summary, streamed and read back in chunks, against python-control's step_info and numpy on the
whole record."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from invpend_mj.app import scenario
from invpend_mj.sim import metrics
from invpend_mj.sim.signals import Disturbance, Reference
from invpend_mj.sim.simulate import RunConfig

STEP_INFO = {"rise_time_s": "RiseTime", "settling_time_s": "SettlingTime", "overshoot_pct": "Overshoot",
             "time_to_peak_s": "PeakTime"}


@pytest.mark.parametrize("gain", [4.0, -2.5])
def test_step_figures_read_back_in_chunks_are_python_controls_step_info(monkeypatch, gain):
    monkeypatch.setattr(metrics, "CHUNK", 37)  # the spool read back 37 samples at a time
    t = np.linspace(0, 12, 3001)
    y = control.step_response(control.tf([gain * 4], [1, 1.1, 4]), T=t).outputs
    info = control.step_info(y, t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
    f = metrics.response_figures(t, y, step=True)
    assert {k: getattr(f, k) for k in STEP_INFO} == {k: info[v] for k, v in STEP_INFO.items()}
    assert abs(f.peak) == info["Peak"] and f.steady_state == y[-1]


def test_times_between_the_samples_are_the_formulas_to_second_order(monkeypatch):
    """Between the samples (the documents' numbers): a second-order step's 10-90 % rise, its peak time pi / w_d and
    its 2 % settling time (the last crossing of the band, found here by root finding on the formula), from samples
    5 ms apart, within 1e-4 s where the samples' own times are only within 5 ms."""
    from scipy.optimize import brentq

    monkeypatch.setattr(metrics, "CHUNK", 37)
    zeta, w = 0.3, 4.0
    wd = w * math.sqrt(1 - zeta**2)
    y_of = lambda t: 1 - np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
    t = np.arange(0.0, 12.0, 0.005) + 0.0037  # no sample on a crossing
    f = metrics.response_figures(t, y_of(t), step=True, between=True)
    last = brentq(lambda s: abs(y_of(s) - y_of(t[-1])) / abs(y_of(t[-1])) - 0.02, 2.6, 2.9)
    outside = np.abs(y_of(t) / y_of(t[-1]) - 1) >= 0.02
    assert t[np.nonzero(outside)[0][-1]] < last < t[np.nonzero(outside)[0][-1] + 1]  # the crossing bracketed
    final = y_of(t[-1])
    rise = brentq(lambda s: y_of(s) - 0.9 * final, 0.1, 0.8) - brentq(lambda s: y_of(s) - 0.1 * final, 0.0, 0.3)
    assert f.settling_time_s == pytest.approx(last, abs=1e-4)
    assert f.rise_time_s == pytest.approx(rise, abs=1e-4)
    assert f.time_to_peak_s == pytest.approx(math.pi / wd, abs=1e-4)


def test_a_corner_peak_is_where_its_two_sides_meet():
    from invpend_mj.analysis.convergence import corner_peak, sampled_peak

    t = np.arange(0.0, 1.0, 0.01) + 0.0037
    y = -np.minimum(3 * t, 3 - 2 * t)  # a ramp meeting a falling line at t = 0.6: |y| = 1.8
    assert corner_peak(y) == pytest.approx(1.8, abs=1e-12)
    assert abs(sampled_peak(y)[0]) < 1.8 - 0.005  # the sampled peak misses it by up to a slope x h


def test_regulation_figures_read_back_in_chunks_are_the_last_sample_outside_two_percent(monkeypatch):
    monkeypatch.setattr(metrics, "CHUNK", 50)
    t = np.arange(4000) * 1e-3
    y = -0.3 * np.exp(-1.5 * t) * np.cos(9 * t)
    f = metrics.response_figures(t, y, step=False)
    outside = np.nonzero(np.abs(y) > 0.02 * np.abs(y).max())[0]
    assert f.settling_time_s == t[outside[-1] + 1] and f.peak == y[np.argmax(np.abs(y))] == -0.3
    assert f.time_to_peak_s == 0.0 and f.rise_time_s is None and f.overshoot_pct is None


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
