"""Document 001's figures in the report (``claims`` computes what they show)."""

from __future__ import annotations

import control
import numpy as np

from invpend_mj import units
from invpend_mj.documents.doc001 import DOC, PRINTED_TABLE1, SPEC
from invpend_mj.io.plots import design_charts, time_panels
from invpend_mj.sim.metrics import response_figures


def _charts() -> tuple[dict, dict]:
    """Return Figure 6's curves, charts[z][xi] = (omega_n, peak, settling), and the chosen design's point: each
    (z, xi) one python-control simulation of its twelve omega_n's transfer functions side by side (decoupled)."""
    charts: dict[float, dict] = {}
    w = np.array([2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30], dtype=float)
    for z in (100, 10, 5, 1, 0.5, 0.1):
        t = np.linspace(0, 12 + 10 / z, 4001)  # the slow pole -z must settle inside the window
        charts[z] = {}
        for xi in (0.2, 0.4, 0.6, 0.8, 1.0):
            side_by_side = control.append(*(control.tf2ss(_design_tf(z, xi, wn)) for wn in w))
            ys = control.forced_response(side_by_side, T=t, U=np.ones((len(w), len(t)))).outputs
            each = [response_figures(t, y, step=False) for y in ys]
            charts[z][xi] = (w, np.array([abs(x.peak) for x in each]), np.array([x.settling_time_s for x in each]))
    t = np.linspace(0, 12, 4001)
    tf = _design_tf(SPEC["z"], SPEC["xi"], SPEC["omega_n"])
    f = response_figures(t, control.step_response(tf, T=t).outputs, step=False)
    return charts, dict(SPEC, peak=abs(f.peak), settling=f.settling_time_s)


def _design_tf(z: float, xi: float, wn: float):
    """Return eq (35)'s form T = s / ((s + z)(s^2 + 2 xi wn s + wn^2))."""
    return control.tf([1, 0], np.polymul([1, z], [1, 2 * xi * wn, wn * wn]))


def _feet(label: str) -> dict:
    """Return a panel's right axis in metres for a left axis in feet (the thesis's unit, with SI beside it)."""
    return {"right": (label, lambda ft: ft * units.FOOT_M, lambda m: m / units.FOOT_M)}


def draw(ctx, law, lin, t, runs, linear, figs, zero, zl, pushes) -> None:
    charts, chosen = _charts()
    for quantity, what in (("peak", "peak"), ("settling", "2 % settling time")):
        ctx.figure(
            DOC,
            f"001_fig6_design_charts_{quantity}",
            f"Figure 6 ({what}): the {what} of theta's unit-step response for T = s/((s+z)(s^2+2 xi omega_n s+"
            "omega_n^2)), against omega_n for five xi, one panel per z; the chosen design (z = 5, omega_n = 10, "
            "xi = 0.6: eq (35)) marked.",
            lambda q=quantity, w=what: design_charts(
                charts, chosen, f"Doc 001 Figure 6: design chart, {w} (python-control)", q
            ),
        )
    r = runs["exact"].result
    pr = PRINTED_TABLE1
    peaks = [float(np.max(y)) for y in (r["theta_rad"], linear["exact"], runs["printed"].result["theta_rad"])]
    peaks += [float(pr[m]["peak_rad"]) for m in ("linear", "nonlinear")]
    low, high, peak_t = min(peaks), max(peaks), float(t[np.argmax(r["theta_rad"])])
    ctx.figure(
        DOC,
        "001_fig7a_8_unit_step",
        "Figures 7a and 8 / Table 1: theta for a unit step of r, linear "
        "(python-control) and MuJoCo (nonlinear), exact and printed gains; markers: Table 1's printed "
        "peaks at its printed 'rise time'; the inset magnifies the peaks, where the four curves and Table 1's "
        "two values part.",
        lambda: time_panels(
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
                        (float(pr["nonlinear"]["rise_s"]), float(pr["nonlinear"]["peak_rad"]), "Table 1, nonlinear"),
                        (float(pr["linear"]["rise_s"]), float(pr["linear"]["peak_rad"]), "Table 1, linear"),
                    ],
                    "inset": ((peak_t - 0.08, peak_t + 0.08), (0.97 * low, 1.01 * high)),
                    "legend": "upper right",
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
        lambda: time_panels(
            "Doc 001 Figure 7b: impulse response of θ",
            [{"ylabel": "θ (rad per unit impulse)", "lines": [(t, impulse, "analytic (linear)", "linear")]}],
        ),
    )
    tz, zr = zero.result["t_s"], zero.result
    ctx.figure(
        DOC,
        "001_fig9_zero_input",
        "Figure 9: zero-input response from theta0 = 0.2 rad: theta, cart "
        "velocity and cart position (ft, as the thesis plots; m on the right axis), MuJoCo and linear.",
        lambda: time_panels(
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
                    **_feet("cart velocity (m/s)"),
                },
                {
                    "ylabel": "cart position (ft)",
                    "lines": [
                        (tz, zr["x_m"] / units.FOOT_M, "MuJoCo", "mujoco"),
                        (tz, zl["x"] / units.FOOT_M, "linear", "linear"),
                    ],
                    **_feet("cart position (m)"),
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
        "The law does not feed back x, so the cart keeps an offset (ft, the thesis's unit; m on the right axis).",
        lambda: time_panels(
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
                    "ylabel": "cart position (ft)",
                    "lines": [
                        (pc.result["t_s"], pc.result["x_m"] / units.FOOT_M, "push on cart", "mujoco"),
                        (pp.result["t_s"], pp.result["x_m"] / units.FOOT_M, "push on bob", "other"),
                    ],
                    **_feet("cart position (m)"),
                },
            ],
        ),
    )


def rig(ctx, run, noise: dict[str, float]) -> None:
    """The law fed by the rig's noisy sensors (chapter VII), from rest."""
    t, deg = run.result["t_s"], np.degrees
    ctx.figure(
        DOC,
        "001_rig_sensors",
        "Chapter VII: the law fed by the rig's potentiometer and tachometers with white noise at 1 kHz "
        f"(std {deg(noise['theta']):.2f} deg, {noise['theta_dot']:g} rad/s, {noise['x_dot']:g} m/s), from rest: "
        "the pendulum stays up within a fraction of a degree.",
        lambda: time_panels(
            "Doc 001: the rig's sensors, with noise, feeding the law",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(run.result["meas_theta_rad"]), "θ as the potentiometer reads it", "other"),
                        (t, deg(run.result["theta_rad"]), "θ, MuJoCo", "mujoco"),
                    ],
                },
                {
                    "ylabel": "cart x (m)",
                    "lines": [(t, run.result["x_m"], "cart, MuJoCo (x is not fed back)", "mujoco")],
                },
            ],
        ),
    )
