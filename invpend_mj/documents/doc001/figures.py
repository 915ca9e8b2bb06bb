"""Document 001's figures in the report (``claims`` computes what they show)."""

from __future__ import annotations

import control
import numpy as np

from ... import units
from ...metrics import response_figures
from ...plots import design_charts, time_panels
from . import DOC, PRINTED_TABLE1, SPEC


def _charts() -> tuple[dict, dict]:
    charts: dict[float, dict] = {}
    for z in (100, 10, 5, 1, 0.5, 0.1):
        t = np.linspace(0, 12 + 10 / z, 4001)  # the slow pole -z must settle inside the window
        charts[z] = {}
        for xi in (0.2, 0.4, 0.6, 0.8, 1.0):
            w = np.array([2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30], dtype=float)
            peak, settle = [], []
            for wn in w:
                tf = control.tf([1, 0], np.polymul([1, z], [1, 2 * xi * wn, wn * wn]))
                y = control.step_response(tf, T=t).outputs
                f = response_figures(t, y, step=False)
                peak.append(abs(f["peak"]))
                settle.append(f["settling_time_s"])
            charts[z][xi] = (w, np.array(peak), np.array(settle))
    t = np.linspace(0, 12, 4001)
    tf = control.tf([1, 0], np.polymul([1, SPEC["z"]], [1, 2 * SPEC["xi"] * SPEC["omega_n"], SPEC["omega_n"] ** 2]))
    f = response_figures(t, control.step_response(tf, T=t).outputs, step=False)
    return charts, dict(SPEC, peak=abs(f["peak"]), settling=f["settling_time_s"])


def draw(ctx, law, lin, t, runs, linear, figs, zero, zl, pushes) -> None:
    charts, chosen = _charts()
    ctx.figure(
        DOC,
        "001_fig6_design_charts",
        "Figure 6: peak and 2 % settling time of theta's unit-step response "
        "for T = s/((s+z)(s^2+2 xi omega_n s+omega_n^2)), against omega_n for five xi and six z; the "
        "chosen design (z = 5, omega_n = 10, xi = 0.6: eq (35)) marked.",
        lambda p: design_charts(p, charts, chosen, "Doc 001 Figure 6: design charts (python-control)"),
    )
    r = runs["exact"].result
    pr = PRINTED_TABLE1
    ctx.figure(
        DOC,
        "001_fig7a_8_unit_step",
        "Figures 7a and 8 / Table 1: theta for a unit step of r, linear "
        "(python-control) and MuJoCo (nonlinear), exact and printed gains; markers: Table 1's printed "
        "peaks at its printed 'rise time'.",
        lambda p: time_panels(
            p,
            "Doc 001 Figures 7a, 8: unit-step response of θ",
            [
                {
                    "ylabel": "θ (rad)",
                    "lines": [
                        (t, r["theta_rad"], "MuJoCo (nonlinear), exact gains", "mujoco"),
                        (t, linear["exact"], "analytic (linear), exact gains", "linear"),
                        (t, runs["printed"].result["theta_rad"], "MuJoCo, printed gains", "other"),
                        (t, linear["printed"], "linear, printed gains", "other3"),
                    ],
                    "marks": [
                        (
                            float(pr["nonlinear"]["rise_s"]),
                            float(pr["nonlinear"]["peak_rad"]),
                            "Table 1 nonlinear (printed)",
                        ),
                        (
                            float(pr["linear"]["rise_s"]) + 0.01,
                            float(pr["linear"]["peak_rad"]),
                            "Table 1 linear (printed)",
                        ),
                    ],
                }
            ],
        ),
    )
    theta_of_r = law.closed_loop(lin)[lin.states.index("theta"), 0]  # no feedthrough to theta
    impulse = control.impulse_response(theta_of_r, T=t).outputs
    ctx.figure(
        DOC,
        "001_fig7b_impulse",
        "Figure 7b: theta for a unit impulse of r (linear closed loop, python-control).",
        lambda p: time_panels(
            p,
            "Doc 001 Figure 7b: impulse response of θ",
            [{"ylabel": "θ (rad per unit impulse)", "lines": [(t, impulse, "analytic (linear)", "linear")]}],
        ),
    )
    tz, zr = zero.result["t_s"], zero.result
    ctx.figure(
        DOC,
        "001_fig9_zero_input",
        "Figure 9: zero-input response from theta0 = 0.2 rad: theta, cart "
        "velocity and cart position (ft, as the thesis plots), MuJoCo and linear.",
        lambda p: time_panels(
            p,
            "Doc 001 Figure 9: zero-input response from 0.2 rad",
            [
                {
                    "ylabel": "θ (rad)",
                    "lines": [
                        (tz, zr["theta_rad"], "MuJoCo (nonlinear)", "mujoco"),
                        (tz, zl["theta"], "analytic (linear)", "linear"),
                    ],
                },
                {
                    "ylabel": "cart velocity (ft/s)",
                    "lines": [
                        (tz, zr["x_dot_mps"] / units.FOOT_M, "MuJoCo", "mujoco"),
                        (tz, zl["x_dot"] / units.FOOT_M, "linear", "linear"),
                    ],
                },
                {
                    "ylabel": "cart position (ft)",
                    "lines": [
                        (tz, zr["x_m"] / units.FOOT_M, "MuJoCo", "mujoco"),
                        (tz, zl["x"] / units.FOOT_M, "linear", "linear"),
                    ],
                },
            ],
        ),
    )
    pc, pp = pushes["cart"], pushes["pendulum"]
    ctx.figure(
        DOC,
        "001_push_test",
        "The rig's push test: a 0.05 N s impulse on the cart and a 0.01 N s impulse "
        "on the bob at 0.5 s (over 10 ms), recovered by the three-state law (MuJoCo; linear twin dashed). "
        "The law does not feed back x, so the cart keeps an offset.",
        lambda p: time_panels(
            p,
            "Doc 001: push test",
            [
                {
                    "ylabel": "θ (rad)",
                    "lines": [
                        (pc.result["t_s"], pc.result["theta_rad"], "push on cart, MuJoCo", "mujoco"),
                        (pc.twin["t"], pc.twin["theta"], "push on cart, linear", "linear"),
                        (pp.result["t_s"], pp.result["theta_rad"], "push on bob, MuJoCo", "other"),
                        (pp.twin["t"], pp.twin["theta"], "push on bob, linear", "other3"),
                    ],
                },
                {
                    "ylabel": "cart position (m)",
                    "lines": [
                        (pc.result["t_s"], pc.result["x_m"], "push on cart", "mujoco"),
                        (pp.result["t_s"], pp.result["x_m"], "push on bob", "other"),
                    ],
                },
            ],
        ),
    )
