"""Document 000's figures in the report (``claims`` computes what they show)."""

from __future__ import annotations

import math

import numpy as np

from invpend_mj.analysis import roa
from invpend_mj.documents.doc000 import DOC, MODEL, NOZZLE_RATE_RADPS
from invpend_mj.io.plots import roa_figure, time_panels


def draw(
    ctx, t, paper, unlimited, servo, free, theta_lin, force_lin, theta_inf, along, bounds, force_limit, certified
) -> None:
    deg = np.degrees
    r = paper.result
    ctx.figure(
        DOC,
        "000_fig4_theta",
        "Figure 4: theta for the step U = 50932 N. MuJoCo (nonlinear) in the paper's "
        "setting (ideal nozzle, +-20 deg, 60 deg/s) and with the nozzle servo, the analytic linear loop "
        "(eq (19)); dashed: theta(inf) of eq (21); marker: the printed 9 deg 21 min, sign restored.",
        lambda: time_panels(
            "Doc 000 Figure 4: θ for U = 50932 N",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(r["theta_rad"]), "MuJoCo (nonlinear), paper's setting", "mujoco"),
                        (servo.result["t_s"], deg(servo.result["theta_rad"]), "MuJoCo, with nozzle servo", "other"),
                        (t, deg(theta_lin), "analytic (linear), eq (19)", "linear"),
                    ],
                    "hlines": [(math.degrees(theta_inf), f"θ(∞) eq (21) = {math.degrees(theta_inf):.3f}°")],
                    "marks": [(t[-1], -(9 + 21 / 60), "printed 9°21′ (sign restored)")],
                }
            ],
        ),
    )
    rate = np.gradient(r["nozzle_angle_rad"], t)
    ctx.figure(
        DOC,
        "000_fig5_force_nozzle",
        "Figure 5: the lateral force T sin(phi) on the pendulum with its "
        "+-50932 N limit, the nozzle angle against +-20 deg and its rate against +-60 deg/s (MuJoCo, the "
        "paper's setting); dashed: the linear loop's force, which has no nozzle limits.",
        lambda: time_panels(
            "Doc 000 Figure 5: force and nozzle",
            [
                {
                    "ylabel": "lateral force (N)",
                    "lines": [
                        (t, r["u_applied_N"], "MuJoCo: T sin φ", "mujoco"),
                        (t, r["u_cmd_N"], "law's command Z", "other2"),
                        (t, force_lin, "analytic (linear) Z, no limits", "linear"),
                    ],
                    "hlines": [(force_limit, "±50932 N limit"), (-force_limit, "")],
                },
                {
                    "ylabel": "nozzle angle (deg)",
                    "lines": [
                        (t, deg(r["nozzle_angle_rad"]), "nozzle angle φ", "mujoco"),
                        (t, deg(r["nozzle_cmd_rad"]), "setpoint asin(Z/T), clipped", "other2"),
                    ],
                    "hlines": [(20, "±20° limit"), (-20, "")],
                },
                {
                    "ylabel": "nozzle rate (deg/s)",
                    "lines": [(t, deg(rate), "dφ/dt", "mujoco")],
                    "hlines": [
                        (math.degrees(NOZZLE_RATE_RADPS), "±60°/s limit"),
                        (-math.degrees(NOZZLE_RATE_RADPS), ""),
                    ],
                },
            ],
        ),
    )
    n = unlimited.result
    ctx.figure(
        DOC,
        "000_fig6_linear_vs_nonlinear",
        "Figure 6, like with like: the linear model (eq (22) with the PD) against MuJoCo's nonlinear rigid-body "
        "model (eqs (5)-(6)) with no nozzle limits either (ideal nozzle), and their difference: the rigid body's "
        "nonlinearity alone.",
        lambda: time_panels(
            "Doc 000 Figure 6: linear vs nonlinear, neither limited",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(n["theta_rad"]), "MuJoCo, no limits (nonlinear)", "mujoco"),
                        (t, deg(theta_lin), "analytic (linear)", "linear"),
                    ],
                },
                {
                    "ylabel": "difference (deg)",
                    "lines": [(t, deg(n["theta_rad"] - theta_lin), "MuJoCo (no limits) − linear", "other")],
                },
            ],
        ),
    )
    ctx.figure(
        DOC,
        "000_limits_effect",
        "The nozzle limits' own effect: MuJoCo in the paper's setting (ideal nozzle, ±20°, 60°/s) against MuJoCo "
        "with no limits, for the same step; the difference is what the limits add to Figure 6's.",
        lambda: time_panels(
            "Doc 000: the effect of the nozzle limits",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(r["theta_rad"]), "MuJoCo, ±20° and 60°/s", "mujoco"),
                        (t, deg(n["theta_rad"]), "MuJoCo, no limits", "other"),
                    ],
                },
                {
                    "ylabel": "difference (deg)",
                    "lines": [(t, deg(r["theta_rad"] - n["theta_rad"]), "limited − unlimited", "other2")],
                },
            ],
        ),
    )
    ctx.figure(
        DOC,
        "000_fig1_free_airframe",
        "Figure 1: the pendulum analog (airframe on a massless carriage) "
        "against the free-flying airframe with the same m, I, l, nozzle and PD, for the same step: the "
        "free airframe's pitch has no gravity term (a double integrator about hover, see README).",
        lambda: time_panels(
            "Doc 000 Figure 1: pendulum analog vs free-flying airframe",
            [
                {
                    "ylabel": "θ / pitch (deg)",
                    "lines": [
                        (t, deg(r["theta_rad"]), "pendulum analog (MuJoCo)", "mujoco"),
                        (
                            free.result["t_s"],
                            deg(free.result["theta_rad"]),
                            "free-flying airframe pitch (MuJoCo)",
                            "other",
                        ),
                    ],
                }
            ],
        ),
    )
    report = {
        "model": MODEL,
        "controller": "pd-aircraft",
        "duration_s": 20.0,
        "resolution_deg": math.degrees(along.resolution),
        "roa_deg": {k: math.degrees(v) for k, v in along.roa.items()},
        "bounds_deg": {k: math.degrees(v) for k, v in bounds.items()},
        "certificate": certified,
    }
    ctx.figure(
        DOC,
        "000_roa",
        "Region of attraction along theta0 (theta_dot0 = 0) for the four limit cases: the "
        "conclusion's 'relatively small range of regulated angles', quantified (batched MuJoCo runs); diamonds: "
        "the static bound atan(Z_max/(m g)) of the first two cases, the largest angle the largest lateral "
        "force can hold; dark inner bars: the certified reach (docs/certificate.md).",
        lambda: roa_figure(report, roa.CASE_LABELS),
    )
