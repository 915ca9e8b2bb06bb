"""Document 002 (Katupitiya): Task 1 root locus PD/PID, Task 2 pole placement and reference scaling, Task 3
integral action."""

from __future__ import annotations

import math

import control
import numpy as np

from invpend_mj.analysis.convergence import sampled_peak
from invpend_mj.app.reproduce.doc002 import figures, sentences
from invpend_mj.app.scenario import Scenario
from invpend_mj.conventions import reorder
from invpend_mj.design import laws
from invpend_mj.design.laws import design_law
from invpend_mj.documents.doc002 import DOC, ENCODER_COUNTS, MODEL, ORDER, PARAMS, PRINTED_K, QUOTES, RIG_PERIOD, SOURCE
from invpend_mj.linear import analytic
from invpend_mj.sim import measurement, observer
from invpend_mj.sim.metrics import response_figures
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig

THETA0 = math.radians(2.0)  # every task's initial condition
DURATION = 8.0


def _sorted(values) -> list:
    return np.sort_complex(np.asarray(values, dtype=complex)).tolist()


def _linear(law, lin, t, *, r: float = 0.0):
    """Return the linear closed loop's outputs by name from theta0 = 2 deg with a step r."""
    sys = law.closed_loop(lin)
    x0 = np.zeros(sys.nstates)
    x0[lin.states.index("theta")] = THETA0
    resp = control.forced_response(sys, T=t, U=np.full(len(t), r), X0=x0)
    return {s: resp.outputs[i] for i, s in enumerate(list(lin.states) + ["u"])}


def _settling(t: np.ndarray, theta: np.ndarray) -> float:
    """Return the 2 % settling time of a regulation of theta (s): the last |theta| > 0.02 max |theta|, between the
    samples (invpend_mj.sim.metrics)."""
    return response_figures(t, theta, step=False, between=True).settling_time_s


def _cart_settling(o) -> float:
    """Return the 2 % settling time of the cart's step to its set point in a run (s), between the samples."""
    return response_figures(o.result["t_s"], o.result["x_m"], step=True, between=True).settling_time_s


RESIDUAL_S = 4.0
"""The end of a run over which what is left of theta is measured, s."""


def _residual_deg(t: np.ndarray, theta: np.ndarray) -> float:
    """Return the rms of theta over the last RESIDUAL_S s of a run, deg."""
    return float(np.degrees(np.sqrt(np.mean(theta[t >= t[-1] - RESIDUAL_S] ** 2))))


def _observed_linear(law, obs: observer.Observer, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (t, theta) of the linear loop of ``law`` fed by ``obs`` from theta0 (the estimate starting at the
    measured states, the others 0; no quantisation): [x; x̂][k+1] = closed_loop(K) [x; x̂][k]."""
    n = len(obs.states)
    z = np.zeros(2 * n)
    z[obs.states.index("theta")] = THETA0
    z[n:] = obs.C.T @ (obs.C @ z[:n])
    M = obs.closed_loop(law.K)
    steps = round(duration / obs.tc)
    out = np.empty(steps + 1)
    for k in range(steps + 1):
        out[k] = z[obs.states.index("theta")]
        z = M @ z
    return np.arange(steps + 1) * obs.tc, out


def _zeros_at_origin(poly: np.ndarray) -> int:
    """Return how many roots at s = 0 a polynomial has (its trailing coefficients below 1e-9 of its largest)."""
    small = np.abs(poly) <= 1e-9 * np.abs(poly).max()
    return int(np.argmin(small[::-1]))


def reproduce(ctx) -> None:
    """Add doc 002's claims, scenarios and figures to ``ctx``."""
    lin = analytic.state_space(PARAMS)
    c = ctx.claimer(DOC, SOURCE, QUOTES)
    task2 = design_law(MODEL, "pole-placement", {})
    task2_mj = laws.design(MODEL, "pole-placement", plant="mujoco").law
    A, B = reorder(lin.A, lin.states, ORDER), reorder(lin.B, lin.states, ORDER)
    given = np.sort_complex(np.linalg.eigvals(A - B @ np.array(PRINTED_K)[None, :]))
    gives = ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" if abs(p.imag) > 1e-9 else f"{p.real:.4g}" for p in given)
    c(
        id="doc002.K",
        label="Task 2 gains K",
        quantity="state feedback K of Task 2 (b), u = -K x, in the document's order "
        "(theta, theta_dot, x, x_dot), placing -1.25 +- 5j, -4.5396, -2.9748",
        unit="N per SI state unit",
        where="Task 2 (b), eq (2.18)",
        printed=[f"{k:g}" for k in PRINTED_K],
        analytic=reorder(task2.K, task2.states, ORDER),
        mujoco=reorder(task2_mj.K, task2_mj.states, ORDER),
        note=f"the printed K places {gives}",
    )
    c(
        id="doc002.printed_K_poles",
        label="Poles the printed K places",
        quantity="closed-loop poles that the printed K places (eig(A - B K)); Task 2 (b) asks for -1.25 +- 5j, "
        "-4.5396, -2.9748, which doc002.K's exact gains place",
        unit="1/s",
        where="Task 2 (b)",
        analytic=given.tolist(),
        note="what the misprinted K of doc002.K gives (one finding, graded there): stable, but one pole at "
        f"{given[0].real:.4g} 1/s and a pair at {given[-1].real:.3g} +- {abs(given[-1].imag):.3g}j, nothing like "
        "the request",
    )
    scaled = design_law(MODEL, "pole-placement", {"setpoint_state": "x"})
    scaled_mj = laws.design(MODEL, "pole-placement", plant="mujoco", setpoint_state="x").law
    c(
        id="doc002.reference_scale",
        label="Reference scale for a cart set point",
        figure="002_task3_vs_scaling",
        quantity="reference scale K x_f + u_f of eq (2.26) for a cart set point",
        unit="N/m",
        where="eq (2.26)",
        analytic=scaled.k_r,
        mujoco=scaled_mj.k_r,
        note="(2.26) gives x_f = (0, 0, 1, 0) and u_f = 0 per metre (at rest theta = 0 and u = 0), so K x_f + u_f is "
        "k3 of the exact K",
    )
    task3 = design_law(MODEL, "pole-placement-integral", {})
    task3_mj = laws.design(MODEL, "pole-placement-integral", plant="mujoco").law
    c(
        id="doc002.K_integral",
        label="Task 3 gains with integral action",
        quantity="Task 3 gains (k1..k4 in the document's order, then k_I) of "
        "u = -K x + k_I xi, eqs (2.28), (2.37), placing -1.25 +- 5j, -4.5396 (double), -2.9748",
        unit="N per SI unit",
        where="Task 3 (b), eqs (2.34)-(2.38)",
        analytic=list(reorder(task3.K, task3.states, ORDER)) + [task3.k_i],
        mujoco=list(reorder(task3_mj.K, task3_mj.states, ORDER)) + [task3_mj.k_i],
    )

    k2, k3 = (np.asarray(reorder(law.K, law.states, ORDER)) for law in (task2, task3))
    c(
        id="doc002.task3.state_feedback_change_rel",
        label="Task 3: is the state feedback kept as it was?",
        quantity="largest |k_i(Task 3) - k_i(Task 2)| / |k_i(Task 2)| over k1..k4 ('our approach is to keep the "
        "state feedback as it was and then to implement integral control')",
        unit="1",
        where="section 2.3.3 (state feedback kept)",
        analytic=float(np.max(np.abs(k3 - k2) / np.abs(k2))),
        mujoco=float(
            np.max(
                np.abs(
                    np.asarray(reorder(task3_mj.K, task3_mj.states, ORDER))
                    - reorder(task2_mj.K, task2_mj.states, ORDER)
                )
                / np.abs(reorder(task2_mj.K, task2_mj.states, ORDER))
            )
        ),
        note="not kept: placing the five poles of eq (2.36) (Task 3 (b)) gives every k a new value "
        f"(Task 3: {', '.join(f'{k:.4g}' for k in k3)}; Task 2: {', '.join(f'{k:.4g}' for k in k2)}); keeping "
        "Task 2's K and adding only k_I would leave the poles elsewhere",
    )
    x_row = np.zeros((1, len(lin.states)))
    x_row[0, lin.states.index("x")] = 1.0
    den = np.poly(lin.A)  # x/u = num/den, num = det(sI - A + B C) - det(sI - A) for one input and one output
    num = np.poly(lin.A + lin.B[:, [0]] @ x_row) - den
    at_origin = _zeros_at_origin(den) - _zeros_at_origin(num)
    c(
        id="doc002.open_loop.x_integrators",
        label="Section 2.3.3: the plant's own integrators from u to x",
        quantity="the number of poles at s = 0 of the cart's x/u from eqs (2.12)-(2.13) (minimal realisation) "
        "('in the case of the inverted pendulum system, there is no built-in integrator')",
        unit="1",
        where="section 2.3.3 (built-in integrator)",
        analytic=at_origin,
        note="the plant integrates the force twice on the way to x (x/u has a double pole at the origin), so it has "
        "built-in integrators; what it lacks is one ahead of where a force on the cart enters, which is what the "
        "integral of the cart's error adds (doc002.disturbance.integral.final_x_m against "
        "doc002.disturbance.scaling.final_x_m)",
    )

    ctx.progress(0.05)
    start = {"theta": THETA0}
    run = lambda name, controller, options=None, r=0.0, video=None: ctx.run(
        DOC,
        name,
        Scenario(
            MODEL, controller, options or {}, config=RunConfig(duration=DURATION, initial=start, reference=Reference(r))
        ),
        video=video,
    )
    pd, pid = run("002_task1_pd", "root-locus-pd"), run("002_task1_pid", "root-locus-pid")
    t2 = run("002_task2_pole_placement", "pole-placement")
    sc = run("002_scaling_1m", "pole-placement", {"setpoint_state": "x"}, r=1.0)
    t3 = run(
        "002_task3_integral_1m",
        "pole-placement-integral",
        r=1.0,
        video="Doc 002 Task 3: integral action moves the cart to 1.0 m from theta0 = 2 deg",
    )
    sensors = measurement.Sensors(("x", "theta"), counts=ENCODER_COUNTS)
    obs = observer.design("luenberger", lin, task2, sensors, RIG_PERIOD)
    encoders = ctx.run(
        DOC,
        "002_task2_encoders",
        Scenario(
            MODEL,
            "pole-placement",
            config=RunConfig(
                duration=DURATION, initial=start, control_period=RIG_PERIOD, estimator=observer.Estimator(sensors, obs)
            ),
        ),
        control_period=RIG_PERIOD,
    )
    ctx.progress(0.5)
    t = t2.result["t_s"]
    lin2, lin_sc, lin3 = _linear(task2, lin, t), _linear(scaled, lin, t, r=1.0), _linear(task3, lin, t, r=1.0)
    rl = {"pd": pd.law, "pid": pid.law}
    lin_rl = {k: _linear(law, lin, t) for k, law in rl.items()}
    reg = lambda y: response_figures(t, y, step=False, between=True)
    c(
        id="doc002.task2.theta_settling_s",
        label="Task 2: settling time of θ",
        figure="002_task2_vs_task1",
        quantity="Task 2 (c): 2 % settling time of theta from theta0 = 2 deg (last |theta| > 0.02 x 2 deg)",
        unit="s",
        where="Task 2 (c)",
        analytic=reg(lin2["theta"]).settling_time_s,
        **ctx.mujoco(t2, lambda o: _settling(o.result["t_s"], o.result["theta_rad"])),
    )
    c(
        id="doc002.task2.cart_peak_m",
        label="Task 2: largest cart excursion",
        figure="002_task2_vs_task1",
        quantity="Task 2 (c): largest cart excursion x (signed) from theta0 = 2 deg",
        unit="m",
        where="Task 2 (c)",
        analytic=float(lin2["x"][np.argmax(np.abs(lin2["x"]))]),
        **ctx.mujoco(t2, lambda o: sampled_peak(o.result["x_m"])),
    )
    step = lambda y: response_figures(t, y, step=True, between=True)
    c(
        id="doc002.task3.cart_peak_m",
        label="Task 3: peak cart position",
        figure="002_task3_vs_scaling",
        quantity="Task 3 (c): peak cart position for the 1.0 m set point from theta0 = 2 deg",
        unit="m",
        where="Task 3 (c)",
        analytic=step(lin3["x"]).peak,
        **ctx.mujoco(t3, lambda o: sampled_peak(o.result["x_m"])),  # the step's peak, as the summary's
    )
    c(
        id="doc002.task3.cart_settling_s",
        label="Task 3: cart settling time",
        figure="002_task3_vs_scaling",
        quantity="Task 3 (c): 2 % settling time of the cart to 1.0 m (last |x - x_final| > 0.02 |x_final|)",
        unit="s",
        where="Task 3 (c)",
        analytic=step(lin3["x"]).settling_time_s,
        **ctx.mujoco(t3, _cart_settling),
    )
    c(
        id="doc002.scaling.cart_settling_s",
        label="Reference scaling: cart settling time",
        figure="002_task3_vs_scaling",
        quantity="reference scaling (eq (2.26)) to a 1.0 m set point from "
        "theta0 = 2 deg: 2 % settling time of the cart",
        unit="s",
        where="section 2.3.2",
        analytic=step(lin_sc["x"]).settling_time_s,
        **ctx.mujoco(sc, _cart_settling),
    )
    c(
        id="doc002.task1.pd_theta_settling_s",
        label="Task 1 PD: settling time of θ",
        figure="002_task1_responses",
        quantity="Task 1 (d): root-locus PD (zeta 0.7, omega_n 8 rad/s) from "
        "theta0 = 2 deg: 2 % settling time of theta",
        unit="s",
        where="Task 1 (c)-(d)",
        analytic=reg(lin_rl["pd"]["theta"]).settling_time_s,
        **ctx.mujoco(pd, lambda o: _settling(o.result["t_s"], o.result["theta_rad"])),
    )
    residual = lambda o: _residual_deg(o.result["t_s"], o.result["theta_rad"])
    full, seen = ctx.mujoco(t2, residual), ctx.mujoco(encoders, residual, converges=False)
    t_obs, theta_obs = _observed_linear(task2, obs, DURATION)
    poles = ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" if abs(p.imag) > 1e-9 else f"{p.real:.3g}" for p in obs.poles_s)
    count = 360 / ENCODER_COUNTS["theta"]
    c(
        id="doc002.task2.encoders.theta_rms_deg",
        label="Task 2 from the encoders: what the counts leave of θ",
        figure="002_task2_encoders",
        quantity="Task 2 (c) from the cart and pendulum encoders only (x at 10000 counts/m, theta at 4096 "
        "counts/rev), the other states from a Luenberger observer (poles 3 x the law's), law and observer at "
        f"1 kHz, from theta0 = 2 deg: rms of theta over the last {RESIDUAL_S:g} s of {DURATION:g} s",
        unit="deg",
        where="section 2.3.1",
        analytic=_residual_deg(t_obs, theta_obs),
        **seen,
        note=f"it stays up, in a limit cycle the counts keep going (one count of theta is {count:.3f} deg; the cycle "
        f"does not converge as the step shrinks: the value at the reported step, its estimate the spread over 2 "
        f"and 4 times it), wider than Task 2's 2 % band (0.04 deg), so its settling time is not defined; with the "
        f"exact state (Task 2's run) {full['mujoco']:.2g} deg; analytic: the linear loop with the observer, "
        f"unquantised; observer poles {poles} 1/s",
    )
    runs = {"task1_pd": pd, "task1_pid": pid, "task2": t2, "scaling_1m": sc, "task3_1m": t3}
    sentences.reproduce(ctx, lin, THETA0, runs, {name: o.law for name, o in runs.items()})
    ctx.progress(0.7)
    figures.draw(ctx, lin, t, pd, pid, t2, sc, t3, lin_rl, lin2, lin_sc, lin3, rl)
    figures.encoders(ctx, t, t2, encoders, (t_obs, theta_obs))
