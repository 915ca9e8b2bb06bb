"""Document 002's figures in the report (``claims`` computes what they show)."""

from __future__ import annotations

import numpy as np

from invpend_mj.controllers.root_locus import root_locus_figure
from invpend_mj.documents.doc002 import DOC
from invpend_mj.io.plots import time_panels


def draw(ctx, lin, t, pd, pid, t2, sc, t3, lin_rl, lin2, lin_sc, lin3, rl) -> None:
    deg = np.degrees
    ctx.figure(
        DOC,
        "002_task1_root_locus",
        "Task 1 (b)-(c): root locus of theta/u with the PD and PID designs' "
        "chosen poles (a PI cannot stabilise theta: its closed loop s^3 + (Kp - a) s + Ki lacks s^2).",
        lambda: root_locus_figure(lin, [rl["pd"], rl["pid"]]),
    )
    ctx.figure(
        DOC,
        "002_task1_responses",
        "Task 1 (d)-(e): theta and cart position from theta0 = 2 deg under the "
        "root-locus PD and PID (in place of the PI, which cannot stabilise), MuJoCo and linear. Neither "
        "law feeds back x, so the cart runs away.",
        lambda: time_panels(
            "Doc 002 Task 1: PD and PID from θ0 = 2°",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(pd.result["theta_rad"]), "PD, MuJoCo (nonlinear)", "mujoco"),
                        (t, deg(lin_rl["pd"]["theta"]), "PD, analytic (linear)", "linear"),
                        (t, deg(pid.result["theta_rad"]), "PID, MuJoCo", "other"),
                        (t, deg(lin_rl["pid"]["theta"]), "PID, linear", "other3"),
                    ],
                },
                {
                    "ylabel": "cart x (m)",
                    "lines": [
                        (t, pd.result["x_m"], "PD, MuJoCo", "mujoco"),
                        (t, lin_rl["pd"]["x"], "PD, linear", "linear"),
                        (t, pid.result["x_m"], "PID, MuJoCo", "other"),
                    ],
                },
            ],
        ),
    )
    ctx.figure(
        DOC,
        "002_task2_vs_task1",
        "Task 2 (c)-(d): pole placement from theta0 = 2 deg against Task 1's PD: "
        "the full state feedback brings the cart back too.",
        lambda: time_panels(
            "Doc 002 Task 2 vs Task 1, from θ0 = 2°",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(t2.result["theta_rad"]), "Task 2, MuJoCo (nonlinear)", "mujoco"),
                        (t, deg(lin2["theta"]), "Task 2, analytic (linear)", "linear"),
                        (t, deg(pd.result["theta_rad"]), "Task 1 PD, MuJoCo", "other"),
                    ],
                },
                {
                    "ylabel": "cart x (m)",
                    "lines": [
                        (t, t2.result["x_m"], "Task 2, MuJoCo", "mujoco"),
                        (t, lin2["x"], "Task 2, linear", "linear"),
                        (t, pd.result["x_m"], "Task 1 PD, MuJoCo", "other"),
                    ],
                },
            ],
        ),
    )
    big = {k: float(np.abs(deg(run.result["theta_rad"])).max()) for k, run in (("task3", t3), ("scaling", sc))}
    ctx.figure(
        DOC,
        "002_task3_vs_scaling",
        "Task 3 (c)-(d) and section 2.3.2: the cart to a 1.0 m set point from "
        "theta0 = 2 deg by integral action (Task 3) and by reference scaling (eq (2.26)), MuJoCo and linear. "
        f"The 1 m move swings theta to {big['task3']:.0f} deg (Task 3) and {big['scaling']:.0f} deg (scaling): "
        f"outside the small angles of eqs (2.8)-(2.9), where sin theta = theta is {_off(big['scaling'])}; "
        "this is why MuJoCo's nonlinear cart parts from the linear one.",
        lambda: time_panels(
            "Doc 002: cart to 1.0 m, integral action vs reference scaling",
            [
                {
                    "ylabel": "cart x (m)",
                    "lines": [
                        (t, t3.result["x_m"], "Task 3 integral, MuJoCo (nonlinear)", "mujoco"),
                        (t, lin3["x"], "Task 3 integral, analytic (linear)", "linear"),
                        (t, sc.result["x_m"], "reference scaling, MuJoCo", "other"),
                        (t, lin_sc["x"], "reference scaling, linear", "other3"),
                    ],
                    "hlines": [(1.0, "set point 1.0 m")],
                },
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(t3.result["theta_rad"]), "Task 3, MuJoCo", "mujoco"),
                        (t, deg(sc.result["theta_rad"]), "scaling, MuJoCo", "other"),
                    ],
                },
                {
                    "ylabel": "force u (N)",
                    "lines": [
                        (t, t3.result["u_applied_N"], "Task 3, MuJoCo", "mujoco"),
                        (t, sc.result["u_applied_N"], "scaling, MuJoCo", "other"),
                    ],
                },
            ],
        ),
    )


def _off(angle_deg: float) -> str:
    """Return how far the small-angle forms are off at ``angle_deg``: sin(theta)/theta and cos(theta) against 1."""
    th = np.radians(angle_deg)
    return f"{100 * (1 - np.sin(th) / th):.1f} % off and cos theta = 1 is {100 * (1 - np.cos(th)):.0f} % off"


def encoders(ctx, t, t2, enc, linear) -> None:
    """Task 2 fed from the encoders through the observer, against the exact state (section 2.3.1)."""
    deg = np.degrees
    ctx.figure(
        DOC,
        "002_task2_encoders",
        "Section 2.3.1: Task 2 (c) with only the cart and pendulum encoders measured (x at 10000 counts/m, theta "
        "at 4096 counts/rev) and the velocities estimated by a Luenberger observer at 1 kHz, against the exact "
        "state; below, the observer's error in the pendulum's velocity.",
        lambda: time_panels(
            "Doc 002 Task 2 from the encoders, θ0 = 2°",
            [
                {
                    "ylabel": "θ (deg)",
                    "lines": [
                        (t, deg(t2.result["theta_rad"]), "exact state, MuJoCo", "mujoco"),
                        (t, deg(enc.result["theta_rad"]), "encoders and observer, MuJoCo", "other"),
                        (linear[0], deg(linear[1]), "encoders and observer, linear (unquantised)", "linear"),
                    ],
                },
                {
                    "ylabel": "error in θ̇ estimate (deg/s)",
                    "lines": [(t, deg(enc.result["err_theta_dot_radps"]), "estimate less the true θ̇", "other")],
                },
            ],
        ),
    )
