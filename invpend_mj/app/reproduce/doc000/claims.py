"""Document 000 (Lazar & Pástor): eq (22), the PD of eq (20), Figures 1 and 4-6, the region of attraction."""

from __future__ import annotations

import math
from dataclasses import replace

import control
import numpy as np

from invpend_mj.analysis import roa_sweep
from invpend_mj.analysis.convergence import corner_peak
from invpend_mj.app.reproduce.doc000 import figures, regions, slips
from invpend_mj.app.scenario import Scenario
from invpend_mj.controllers.pd_aircraft import pd_aircraft
from invpend_mj.design import laws
from invpend_mj.documents.doc000 import (
    DOC,
    FREE_MODEL,
    MODEL,
    NOZZLE_LIMIT_RAD,
    NOZZLE_TF,
    OMEGA_Z,
    PARAMS,
    PRINTED,
    QUOTES,
    SOURCE,
    THRUST_N,
)
from invpend_mj.linear import analytic
from invpend_mj.sim.metrics import response_figures
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig

SCALE = 1e-3
"""The scale of m, I and the force of the smaller model with the same ratios (section 2)."""
U_STEP = float(PRINTED["u_max"])  # section 4: the largest lateral force, N, applied as the step
DURATION = 10.0
"""The resolution of the regions of attraction along theta0, rad: fine enough that the converged value's estimate
is within 1e-4 of it (its brackets add 5.5 times this)."""


def _settling(o) -> float:
    """Return the 2 % settling time of theta's step in a run, between the samples (invpend_mj.sim.metrics)."""
    return response_figures(o.result["t_s"], o.result["theta_rad"], step=True, between=True).settling_time_s


def _theta_dot_row(lin: analytic.LinearModel) -> tuple[float, float]:
    i, j = lin.states.index("theta_dot"), lin.states.index("theta")
    return float(lin.B[i, 0]), float(-lin.A[i, j])


def reproduce(ctx) -> None:
    """Add doc 000's claims, scenarios and figures to ``ctx``."""
    lin = analytic.state_space(PARAMS)
    K_a, w0_a = analytic.pendulum_gain_and_frequency(PARAMS)
    mj = laws.design(MODEL, "pd-aircraft", plant="mujoco")
    K_m, w0_m = _theta_dot_row(mj.design_model)
    law = laws.design_law(MODEL, "pd-aircraft", {})
    g, gm = law.gains, mj.law.gains
    c = ctx.claimer(DOC, SOURCE, QUOTES)
    c(
        id="doc000.K",
        label="Pendulum gain K",
        quantity="gain K of theta/U = K/(s^2 + omega0^2), eq (22) (= -l/I, eq (15))",
        unit="rad/(N s^2)",
        where="eq (22)",
        printed=repr(PRINTED["K"]),
        analytic=K_a,
        mujoco=K_m,
    )
    c(
        id="doc000.omega0_sq",
        label="Open-loop ω0²",
        quantity="omega0^2 of eq (22) (= -g m l/I, eq (15))",
        unit="1/s^2",
        where="eq (22)",
        printed=repr(PRINTED["omega0_sq"]),
        analytic=w0_a,
        mujoco=w0_m,
    )
    c(
        id="doc000.P",
        label="PD gain P",
        quantity="proportional gain P of eq (20), omega_z = 2 rad/s",
        unit="N/rad",
        where="eq (20), section 4",
        printed=repr(PRINTED["P"]),
        analytic=g["P_N_per_rad"],
        mujoco=gm["P_N_per_rad"],
    )
    c(
        id="doc000.D",
        label="PD gain D",
        quantity="derivative gain D of eq (20), omega_z = 2 rad/s",
        unit="N s/rad",
        where="eq (20), section 4",
        printed=repr(PRINTED["D"]),
        analytic=g["D_Ns_per_rad"],
        mujoco=gm["D_Ns_per_rad"],
    )
    cases = roa_sweep.sweep_plants(MODEL)
    limit_plant = cases["position_rate_limit"]
    c(
        id="doc000.u_max_N",
        label="Largest lateral force",
        quantity="largest lateral force, T sin(20 deg) with T = 148916 N",
        unit="N",
        where="section 4",
        printed=repr(PRINTED["u_max"]),
        analytic=THRUST_N * math.sin(NOZZLE_LIMIT_RAD),
        mujoco=limit_plant.force_limit,
        note="mujoco: the model's thrust times the sine of its nozzle ctrlrange",
    )

    c(
        id="doc000.thrust_N",
        label="Engine thrust: the aircraft's weight",
        quantity="the engines' thrust of section 4 against the weight m g of the hovering aircraft (m = 15180 kg, "
        "g = 9.81 m/s^2): at hover the thrust carries the weight",
        unit="N",
        where="section 4",
        printed=f"{THRUST_N:.0f}",
        analytic=PARAMS.m * PARAMS.g,
        note="so the 50932 N of lateral force is the weight times sin 20 deg; with g0 = 9.80665 m/s^2 m g is "
        f"{PARAMS.m * 9.80665:.6g} N",
    )
    step = RunConfig(duration=DURATION, reference=Reference(U_STEP))
    ctx.progress(0.05)
    paper = ctx.run(
        DOC,
        "000_step_paper",
        Scenario(MODEL, "pd-aircraft", nozzle="ideal", config=step),
        video="Doc 000, U = 50932 N step, the paper's setting (ideal nozzle, +-20 deg, 60 deg/s)",
    )
    unlimited = ctx.run(
        DOC, "000_step_no_limits", Scenario(MODEL, "pd-aircraft", nozzle="ideal", limits="none", config=step)
    )
    servo = ctx.run(DOC, "000_step_nozzle_servo", Scenario(MODEL, "pd-aircraft", config=step))
    free = ctx.run(
        DOC, "000_step_free_airframe", Scenario(FREE_MODEL, "pd-aircraft", nozzle="ideal", config=step), with_twin=False
    )
    ctx.progress(0.3)
    t = paper.result["t_s"]
    linear = control.forced_response(law.closed_loop(lin), T=t, U=np.full(len(t), U_STEP))
    theta_lin = linear.outputs[lin.states.index("theta")]
    lin_fig = response_figures(t, theta_lin, step=True, between=True)
    theta_inf = g["theta_ss_rad_per_N"] * U_STEP
    c(
        id="doc000.theta_ss_deg",
        label="Final angle θ(∞) of the step",
        figure="000_fig4_theta",
        quantity="theta(inf) for the step U = 50932 N, eq (21)",
        unit="deg",
        where="eq (21), section 4",
        printed="9.35",
        atol=1 / 120 - 0.005,
        analytic=math.degrees(theta_inf),
        **ctx.mujoco(paper, lambda o: math.degrees(o.result["theta_rad"][-1])),
        note="printed as 9 deg 21 min without its sign: eq (21) gives -l U/(I omega_z^2) < 0 "
        f"({math.degrees(theta_inf):.4f} deg = -9 deg {60 * (abs(math.degrees(theta_inf)) - 9):.1f} min); "
        "the magnitude agrees. mujoco: theta at 10 s, the paper's setting (sin theta makes it larger)",
    )
    t_r = float(PRINTED["t_r"])
    band = (1 + OMEGA_Z * t_r) * math.exp(-OMEGA_Z * t_r)  # the double pole's envelope at t_r
    c(
        id="doc000.t_r_s",
        label="Time of regulation t_r",
        figure="000_fig4_theta",
        quantity="time of regulation of theta for the step (analytic and mujoco: the 2 % settling time, which is "
        f"not the band 7/omega_z implies: at t_r = 7/omega_z the loop is within {100 * band:.2f} %, "
        "doc000.t_r_band)",
        unit="s",
        where="formula after eq (21), section 4",
        printed=repr(PRINTED["t_r"]),
        analytic=lin_fig.settling_time_s,
        **ctx.mujoco(paper, lambda o: _settling(o)),
        atol=1e-3,
        excuse="the document's t_r = 7/omega_z is its own approximate formula ('for approximate calculation of "
        "time of regulation'); the double pole at -2 settles to 2 % at (1 + 2 t) exp(-2 t) = 0.02, to "
        f"{100 * band:.2f} % at 3.5 s",
    )
    c(
        id="doc000.t_r_band",
        label="The band t_r = 7/ω_z implies",
        figure="000_fig4_theta",
        quantity="the band the step is within from t_r = 7/omega_z = 3.5 s on: max over t >= 3.5 s of "
        "|theta(t) / theta_final - 1| (analytic: the critically damped envelope (1 + omega_z t) exp(-omega_z t) "
        "at 3.5 s)",
        unit="1",
        where="formula after eq (21), section 4",
        analytic=band,
        **ctx.mujoco(paper, lambda o: _band_after(o, t_r)),
        note=f"so 7/omega_z is a {100 * band:.2f} % settling time, not a 2 % one; mujoco: the paper's setting, "
        "whose limits and sin theta make it slower",
    )
    c(
        id="doc000.settling_2pct_s",
        label="2 % settling time of the step",
        figure="000_fig4_theta",
        quantity="2 % settling time of theta for the step: last time |theta - theta_inf| > 0.02 |theta_inf|",
        unit="s",
        where="Figure 4",
        analytic=lin_fig.settling_time_s,
        **ctx.mujoco(paper, lambda o: _settling(o)),
    )
    c(
        id="doc000.linear_vs_nonlinear.max_abs_diff_deg",
        label="Linear vs nonlinear model, no limits",
        figure="000_fig6_linear_vs_nonlinear",
        quantity="largest |theta_nonlinear - theta_linear| for the step, both without nozzle limits (ideal "
        "nozzle): the rigid body's nonlinearity alone ('the differences between linear and nonlinear model are "
        "small')",
        unit="deg",
        where="section 5 (linear vs nonlinear)",
        **ctx.mujoco(unlimited, lambda o: float(np.degrees(np.abs(o.result["theta_rad"] - _linear_theta(o))).max())),
        note="small against theta(inf) (9.35 deg): the sentence holds for the model; what the limits add is "
        "doc000.limits_effect.max_abs_diff_deg",
    )
    c(
        id="doc000.limits_effect.max_abs_diff_deg",
        label="What the nozzle limits change",
        figure="000_limits_effect",
        quantity="largest |theta_limited - theta_unlimited| for the step on MuJoCo: the +-20 deg and 60 deg/s "
        "limits' own effect (the paper's setting against no limits, ideal nozzle both)",
        unit="deg",
        where="Figure 6",
        **ctx.mujoco(
            (paper, unlimited),
            lambda a, b: float(np.degrees(np.abs(a.result["theta_rad"] - b.result["theta_rad"])).max()),
        ),
        note="most of the 0.8 deg that Figure 6 shows between the paper's limited run and the linear model",
    )
    peak_lin = float(np.abs(linear.outputs[-1]).max())
    c(
        id="doc000.force_limit_respected",
        label="Force limit respected",
        figure="000_fig5_force_nozzle",
        quantity="largest |lateral force| in the step, against the 50932 N limit "
        "(Figure 5: 'limited value has not been exceeded'); mujoco: the corner where the rate-limited ramp "
        "meets the falling command",
        unit="N",
        where="Figure 5",
        analytic=peak_lin,
        **ctx.mujoco(paper, lambda o: corner_peak(o.result["u_applied_N"])),
        note=f"limit {limit_plant.force_limit:.6g} N; MuJoCo respects it: "
        f"{paper.summary.max_force_N <= limit_plant.force_limit * (1 + 1e-3)} (within the nozzle "
        f"joint limit's softness, 1e-3); the linear loop asks exactly U = 50932 N at t = 0",
    )

    servo_lin = _servo_theta(law, t)
    c(
        id="doc000.servo_effect.max_abs_diff_deg",
        label="What replacing the nozzle servo by a step changes",
        figure="000_fig4_theta",
        quantity="largest |theta_servo - theta_ideal| for the step U = 50932 N: the 400/(s^2+40s+400) servo in "
        "the loop against the ideal nozzle ('nozzle dynamic will be replaced by step function'); analytic: the "
        "linear loops without limits; mujoco: both with the +-20 deg, 60 deg/s limits",
        unit="deg",
        where="section 1 (servo replaced)",
        analytic=float(np.degrees(np.abs(servo_lin - theta_lin)).max()),
        **ctx.mujoco(
            (servo, paper), lambda a, b: float(np.degrees(np.abs(a.result["theta_rad"] - b.result["theta_rad"])).max())
        ),
        note="small against theta(inf) = 9.35 deg: the servo (a double pole at -20) is ten times faster than the "
        "loop's double pole at -2, so the paper's replacement holds for this step",
    )

    # Figure 1: the pendulum analog against the free airframe (whose pitch has no gravity term: K / s^2)
    P, D = g["P_N_per_rad"], g["D_Ns_per_rad"]
    airframe = control.forced_response(
        control.tf([K_a], [1.0, K_a * D, K_a * P]), T=t, U=np.full(len(t), U_STEP)
    ).outputs
    end = lambda o: math.degrees(o.result["theta_rad"][-1])
    c(
        id="doc000.fig1.airframe_final_deg",
        label="Figure 1: the free airframe's final pitch",
        figure="000_fig1_free_airframe",
        quantity="final pitch of the free-flying airframe (same m, I, l, nozzle and PD) for the step U = 50932 N "
        "(analytic: its pitch is K/s^2, so the PD holds it at U/P; mujoco: at 10 s)",
        unit="deg",
        where="Figure 1",
        analytic=math.degrees(U_STEP / P),
        **ctx.mujoco(free, end),
        note=f"against the pendulum analog's {math.degrees(theta_inf):.3f} deg (eq (21)): the analog with the same "
        f"m, I, l ends {100 * (theta_inf / (U_STEP / P) - 1):.0f} % further over, since gravity's m g l sin theta "
        "acts on the pendulum and not on the airframe at hover",
    )
    c(
        id="doc000.fig1.max_abs_diff_deg",
        label="Figure 1: pendulum analog vs free airframe",
        figure="000_fig1_free_airframe",
        quantity="largest |theta_pendulum - pitch_airframe| over the 10 s step U = 50932 N (analytic: the two "
        "linear loops; mujoco: the paper's setting, ideal nozzle with its limits, both)",
        unit="deg",
        where="Figure 1",
        analytic=float(np.degrees(np.abs(theta_lin - airframe)).max()),
        **ctx.mujoco(
            (paper, free), lambda a, b: float(np.degrees(np.abs(a.result["theta_rad"] - b.result["theta_rad"])).max())
        ),
        note="at the end of the run: the two settle to different angles (doc000.fig1.airframe_final_deg), so the "
        "pendulum analog reproduces the aircraft's response only in shape, not in its final value",
    )
    small = replace(PARAMS, m=PARAMS.m * SCALE, I=PARAMS.I * SCALE)
    small_lin = analytic.state_space(small)
    small_law = pd_aircraft(small_lin)
    theta_small = control.forced_response(
        small_law.closed_loop(small_lin), T=t, U=np.full(len(t), U_STEP * SCALE)
    ).outputs[small_lin.states.index("theta")]
    c(
        id="doc000.scaled_model.max_abs_diff_deg",
        label="A smaller model with the same ratios",
        figure="000_fig4_theta",
        quantity=f"m and I scaled by {SCALE:g} (l kept, so K = -l/I and omega0^2 = -g m l/I keep their ratios to the "
        "force), its own PD by eq (20), the step scaled alike: the largest |theta - theta_aircraft| of the linear "
        "loops",
        unit="deg",
        where="section 2 (same ratios)",
        analytic=float(np.degrees(np.abs(theta_small - theta_lin)).max()),
        note="the same theta to rounding: 'the outputs parameter of this system will be same, only value of mass, "
        "inertia, arm and input force will be much smaller' holds for theta (with l kept; scaling l as well "
        "changes omega0^2 unless g m l/I is kept)",
    )
    c(
        id="doc000.eq5.slip_max_abs_diff_deg",
        label="Eq (5): the θ̇² term printed without sin θ",
        figure="000_fig4_theta",
        quantity="eq (5) prints -m l theta_dot^2 where eqs (3)-(4) give -m l theta_dot^2 sin theta: the largest "
        "|theta| difference the slip makes for the step U = 50932 N, eqs (5)-(6) as printed against as derived "
        "(massless cart, b = 0, no limits; scipy, rtol 1e-10)",
        unit="deg",
        where="eq (5)",
        analytic=slips.eq5_slip_deg(P, D, t, U_STEP),
        note="eq (7) drops the term (theta_dot^2 = 0) so the design is unchanged; the slip would change the "
        "nonlinear model of Figure 6 by this much. Eq (5) also drops eq (1)'s b dx/dt, which eq (7) restores: "
        "b = 0 for the aircraft, so that one changes nothing here",
    )
    ctx.progress(0.35)
    along, bounds, certified = regions.reproduce(c, cases, law)
    ctx.progress(0.8)
    figures.draw(
        ctx,
        t,
        paper,
        unlimited,
        servo,
        free,
        theta_lin,
        linear.outputs[-1],
        theta_inf,
        along,
        bounds,
        limit_plant.force_limit,
        certified,
    )


def _servo_theta(law, t: np.ndarray) -> np.ndarray:
    """Return theta of the linear loop (eq (22), the PD) with the nozzle servo 400/(s^2+40s+400) between the PD's
    command Z = U - (P theta + D theta_dot) and the lateral force, for the step U, at the instants t."""
    K, w0 = analytic.pendulum_gain_and_frequency(PARAMS)
    P, D = law.gains["P_N_per_rad"], law.gains["D_Ns_per_rad"]
    forward = control.tf(*NOZZLE_TF) * control.tf([K], [1.0, 0.0, w0])
    loop = control.feedback(forward, control.tf([D, P], [1.0]))
    return control.forced_response(loop, T=t, U=np.full(len(t), U_STEP)).outputs


def _band_after(o, t0: float) -> float:
    """Return max |theta / theta_final - 1| over t >= t0 of a run's step (theta_final: its last sample)."""
    t, theta = o.result["t_s"], o.result["theta_rad"]
    return float(np.abs(theta[t >= t0] / theta[-1] - 1).max())


def _linear_theta(run) -> np.ndarray:
    """Return theta of the linear loop (the analytic model, eq (22) with the PD) for the step, at a run's instants."""
    law, lin = run.law, analytic.state_space(PARAMS)
    t = run.result["t_s"]
    response = control.forced_response(law.closed_loop(lin), T=t, U=np.full(len(t), U_STEP))
    return response.outputs[lin.states.index("theta")]
