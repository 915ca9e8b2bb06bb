"""Document 002's checkable statements beyond its gains, each a claim.

* Eq (2.22)'s numbers: the entries of A and B with M = 2 kg, m = 0.1 kg, l = 0.5 m, g = 9.81.
* Section 2.2, "we can design a controller that will give stable theta response. This may or may not give the
  desired response of x", and Figure 2.2's PI: a PI on theta alone cannot stabilise it (its closed loop
  s^3 + (b Kp - a) s + b Ki has no s^2 term, so its roots sum to 0); under the PD and PID that do, the cart
  keeps the speed the law leaves it (nothing feeds x back).
* Section 2.3.2, "this approach cannot cater for disturbances acting on the cart position. The following
  approach gives better disturbance rejection": a constant force on the cart during the 1 m move leaves an offset
  under reference scaling (the final-value theorem: 1/k_r per N) and none under integral action.
* Eq (2.10)'s second moment, printed without its m: as printed the 1 m move's pendulum falls.
* Section 2.1, "the pendulum is not expected to deviate very much from zero": how far the runs swing, and how far
  the small-angle (linear) model is from MuJoCo's at each amplitude.
"""

from __future__ import annotations

import math

import control
import numpy as np
from scipy.integrate import solve_ivp

from invpend_mj.app.scenario import Scenario
from invpend_mj.documents.doc002 import DOC, MODEL, PARAMS, QUOTES, SOURCE
from invpend_mj.sim.signals import Disturbance, Reference
from invpend_mj.sim.simulate import RunConfig

PUSH_N = 1.0
"""The constant force on the cart, N, from t = 0 of the 1 m move."""
PUSH_DURATION = 12.0
"""The disturbed runs' length, s: the slowest pole (-1.25) leaves exp(-15) of its start."""


def _theta_linear(law, lin, t: np.ndarray, r: float, theta0: float) -> np.ndarray:
    """Return theta of the linear closed loop from theta0 with a step r, at the instants t."""
    sys = law.closed_loop(lin)
    x0 = np.zeros(sys.nstates)
    x0[lin.states.index("theta")] = theta0
    return control.forced_response(sys, T=t, U=np.full(len(t), r), X0=x0).outputs[lin.states.index("theta")]


def reproduce(ctx, lin, theta0: float, runs: dict, laws: dict) -> None:
    """Add the claims (module docstring). ``runs``: the converged runs by name (task1_pd, task1_pid, task2,
    scaling_1m, task3_1m); ``laws``: the laws by the same names; ``theta0`` the tasks' initial angle, rad."""
    c = ctx.claimer(DOC, SOURCE, QUOTES)
    i, j = lin.states.index("theta_dot"), lin.states.index("theta")
    k = lin.states.index("x_dot")
    c(
        id="doc002.eq2_22.A",
        label="Eq (2.22): the entries of A",
        quantity="A[theta_dot, theta] = (M + m) g/(M l) and A[x_dot, theta] = -m g/M of eq (2.22)",
        unit="1/s^2, m/s^2",
        where="eq (2.22)",
        printed=["20.601", "-0.4905"],
        analytic=[float(lin.A[i, j]), float(lin.A[k, j])],
    )
    c(
        id="doc002.eq2_22.B",
        label="Eq (2.22): the entries of B",
        quantity="B[theta_dot] = -1/(M l) and B[x_dot] = 1/M of eq (2.22)",
        unit="1/(kg m), 1/kg",
        where="eq (2.22)",
        printed=["-1", "0.5"],
        analytic=[float(lin.B[i, 0]), float(lin.B[k, 0])],
    )

    a, b = float(lin.A[i, j]), float(-lin.B[i, 0])
    pid = laws["task1_pid"].gains
    pi_poly = [1.0, 0.0, b * pid["Kp_N_per_rad"] - a, b * pid["Ki_N_per_rads"]]
    c(
        id="doc002.task1.pi_max_real_pole_per_s",
        label="Task 1 (e): a PI cannot stabilise θ",
        figure="002_task1_root_locus",
        quantity="the PI u = Kp theta + Ki int theta (the PID's Kp and Ki, no Kd) on eq (2.12): the largest real "
        "part of the roots of its closed loop s^3 + (b Kp - a) s + b Ki",
        unit="1/s",
        where="Figure 2.2, Task 1 (e)",
        analytic=float(np.roots(pi_poly).real.max()),
        note="the s^2 coefficient is 0 for every Kp and Ki, so the three roots sum to 0 and one at least has a "
        "real part >= 0: no PI stabilises theta; the report's Task 1 (e) uses a PID",
    )
    for name in ("task1_pd", "task1_pid"):
        law, run = laws[name], runs[name]
        t = run.result["t_s"]
        sys = law.closed_loop(lin)
        x0 = np.zeros(sys.nstates)
        x0[j] = theta0
        lin_v = control.initial_response(sys, T=t, X0=x0).outputs[k]
        c(
            id=f"doc002.{name}.cart_final_speed_mps",
            label=f"Task 1 {name.split('_')[1].upper()}: the cart's speed once θ has settled",
            figure="002_task1_responses",
            quantity=f"Task 1 (d), the root-locus {name.split('_')[1].upper()} on theta alone from theta0 = 2 deg: "
            f"the cart's speed x_dot at {t[-1]:g} s ('this may or may not give the desired response of x')",
            unit="m/s",
            where="section 2.2",
            analytic=float(lin_v[-1]),
            **ctx.mujoco(run, lambda o: float(o.result["x_dot_mps"][-1])),
            note=(
                "theta settles and the cart keeps this speed for ever: the law stabilises theta, not x"
                if abs(lin_v[-1]) > 1e-3
                else f"the PID's integral of theta brings the cart to rest, at x = {run.result['x_m'][-1]:.3g} m "
                "(MuJoCo), where nothing asked it to be: the law stabilises theta, not x"
            ),
        )

    for name, law_name, design, options, what in (
        ("scaling", "scaling_1m", "pole-placement", {"setpoint_state": "x"}, "reference scaling, eq (2.26)"),
        ("integral", "task3_1m", "pole-placement-integral", {}, "integral action, eq (2.38)"),
    ):
        push = Disturbance("step", "cart", PUSH_N, 0.0)
        config = RunConfig(
            duration=PUSH_DURATION, initial={"theta": theta0}, reference=Reference(1.0), disturbances=(push,)
        )
        run = ctx.run(DOC, f"002_disturbance_{name}", Scenario(MODEL, design, options, config=config))
        c(
            id=f"doc002.disturbance.{name}.final_x_m",
            label=f"A constant push on the cart: where {what.split(',')[0]} leaves it",
            quantity=f"the 1 m move from theta0 = 2 deg under {what}, with a constant {PUSH_N:g} N on the cart from "
            f"t = 0: the cart's x at {PUSH_DURATION:g} s (analytic: the set point plus the final-value theorem's "
            "offset on the linear loop, -[A_cl^-1 b_push]_x per N)",
            unit="m",
            where="section 2.3.2",
            analytic=1.0 + PUSH_N * push_offset(laws[law_name], lin),
            **ctx.mujoco(run, lambda o: float(o.result["x_m"][-1])),
            note=(
                "reference scaling meets the set point only without the push: at rest u = -K x + k_r r + d = 0 "
                "leaves x - r = d/k_r"
                if name == "scaling"
                else "the integrator of the cart's error leaves none: the loop comes to rest only where x = r"
            ),
        )

    limit = runs["scaling_1m"].plant.force_limit
    move = {k: eq2_10(laws["scaling_1m"], theta0, 1.0, limit, k) for k in ("printed", "derived")}
    still = {k: eq2_10(laws["task2"], theta0, 0.0, limit, k)[0] for k in ("printed", "derived")}
    c(
        id="doc002.eq2_10.slip_fall_s",
        label="Eq (2.10): the second moment printed without m",
        figure="002_task3_vs_scaling",
        quantity="eq (2.10) prints {d^2/dt^2 (l cos theta)} l sin theta where the bob's vertical inertia force gives "
        "m {d^2/dt^2 (l cos theta)} l sin theta: eqs (2.9)-(2.10) as printed, under the 1 m move by reference "
        "scaling from theta0 = 2 deg with the model's force limit: the time the pendulum falls (|theta| = 90 deg; "
        "scipy, rtol 1e-9)",
        unit="s",
        where="eq (2.10)",
        analytic=move["printed"][1],
        note="as derived (they give eq (2.7)) the same move swings to "
        f"{np.degrees(np.abs(move['derived'][0]).max()):.3g} deg and comes back; as printed, (2.10)'s theta'' term "
        "is m l^2 cos^2 theta + l^2 sin^2 theta (not even in kg m^2, with a theta_dot^2 term left over), though the "
        "text says it simplifies to (2.7). Both vanish in the linearisation, so eq (2.8) and every gain are "
        f"unchanged, and on Task 2's 2 deg regulation the slip moves theta by only "
        f"{np.degrees(np.abs(still['printed'] - still['derived']).max()):.2g} deg",
    )

    regulation = _rel_diff(runs["task2"], laws["task2"], lin, 0.0, theta0)
    for name in ("scaling_1m", "task3_1m"):
        law, run, r = laws[name], runs[name], 1.0
        peak = lambda o: float(np.degrees(np.abs(o.result["theta_rad"]).max()))
        diff = lambda o, law=law, r=r: _rel_diff(o, law, lin, r, theta0)
        what = {"scaling_1m": "the 1 m move by reference scaling", "task3_1m": "Task 3's 1 m move"}[name]
        t = run.result["t_s"]
        c(
            id=f"doc002.small_angle.{name}.peak_theta_deg",
            label=f"Small angles: how far θ swings in {what}",
            quantity=f"largest |theta| in {what} (analytic: the linear model; mujoco: the nonlinear one)",
            unit="deg",
            where="section 2.1",
            analytic=float(np.degrees(np.abs(_theta_linear(law, lin, t, r, theta0)).max())),
            **ctx.mujoco(run, peak),
        )
        c(
            id=f"doc002.small_angle.{name}.rel_diff",
            label=f"Small angles: linear vs nonlinear in {what}",
            quantity=f"largest |theta_mujoco - theta_linear| over largest |theta_mujoco| in {what}: how far the "
            "small-angle model of eq (2.8) is from the run",
            unit="1",
            where="section 2.1",
            **ctx.mujoco(run, diff),
            note=f"a swing of {peak(run):.3g} deg (from theta0 = 2 deg): the small-angle model no longer describes "
            "the run (sin theta and cos theta are not theta and 1 there); Task 2's 2 deg regulation is within "
            f"{regulation:.1e} of it (the run at the reported step)",
        )


EQ2_10_DURATION = 8.0
"""The length of the runs of eqs (2.9)-(2.10), s (the tasks' runs')."""


def eq2_10(law, theta0: float, r: float, force_limit: float, form: str) -> tuple[np.ndarray, float]:
    """Return theta at every ms of eqs (2.9)-(2.10) under ``law`` (u = -K x + k_r r clipped to the force limit, no
    integral action) from theta0 with a step r, and when it falls (|theta| = 90 deg; inf if it does not), with
    (2.10)'s second moment as printed (``form`` "printed": no m) or as derived: (M + m) x'' + m l cos theta'' = u +
    m l sin theta_dot^2 and m l cos x'' + (m l^2 cos^2 + k l^2 sin^2) theta'' = m g l sin - (k - m) l^2 sin cos
    theta_dot^2, k = 1 (printed) or m (derived, eq (2.7))."""
    M, m, ell, g = PARAMS.M, PARAMS.m, PARAMS.l, PARAMS.g
    k = 1.0 if form == "printed" else m
    K = np.array([law.K[law.states.index(s)] if s in law.states else 0.0 for s in ("x", "theta", "x_dot", "theta_dot")])

    def f(_, y):
        th, thd = y[1], y[3]
        u = min(max(law.k_r * r - K @ y, -force_limit), force_limit)
        sn, cs = math.sin(th), math.cos(th)
        mass = [[M + m, m * ell * cs], [m * ell * cs, m * ell * ell * cs * cs + k * ell * ell * sn * sn]]
        rhs = [u + m * ell * sn * thd**2, m * g * ell * sn - (k - m) * ell * ell * sn * cs * thd**2]
        return [y[2], thd, *np.linalg.solve(mass, rhs)]

    def falls(_, y):
        return abs(y[1]) - math.pi / 2

    falls.terminal = True  # type: ignore[attr-defined]
    t = np.linspace(0.0, EQ2_10_DURATION, round(EQ2_10_DURATION * 1000) + 1)
    sol = solve_ivp(
        f, (0.0, t[-1]), [0.0, theta0, 0.0, 0.0], t_eval=t, events=falls, rtol=1e-9, atol=1e-12, method="DOP853"
    )
    return sol.y[1], float(sol.t_events[0][0]) if len(sol.t_events[0]) else math.inf


def _rel_diff(o, law, lin, r: float, theta0: float) -> float:
    """Return max |theta_mujoco - theta_linear| / max |theta_mujoco| of a run (the linear loop at its instants)."""
    theta = o.result["theta_rad"]
    return float(np.abs(theta - _theta_linear(law, lin, o.result["t_s"], r, theta0)).max() / np.abs(theta).max())


def push_offset(law, lin) -> float:
    """Return the final-value theorem's x(inf) - r per N of a constant force on the cart, m/N: the closed loop
    x' = A_cl x + b d at rest, x = -A_cl^-1 b d (the force enters through the plant's B; the law's xi gets none)."""
    sys = law.closed_loop(lin)
    b = np.zeros(sys.nstates)
    b[: len(lin.states)] = lin.B[:, 0]
    return float(-np.linalg.solve(sys.A, b)[lin.states.index("x")])
