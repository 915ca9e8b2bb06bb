"""Document 001 (Hamidi-Hashemi, 1973): gains of eq (36), Table 1, Figure 6's charts, Figures 7-9, the rig's push
and its sensors."""

from __future__ import annotations

import math
from dataclasses import replace

import control
import numpy as np
import scipy.linalg

from invpend_mj import units
from invpend_mj.analysis.convergence import sampled_abs_peak, sampled_peak
from invpend_mj.app.reproduce.doc001 import figures, requirements, sentences
from invpend_mj.app.scenario import Scenario
from invpend_mj.controllers.three_state import from_thesis_units, law_from_gains, three_state
from invpend_mj.design import laws
from invpend_mj.design.laws import design_law
from invpend_mj.documents.doc001 import (
    DOC,
    MODEL,
    PARAMS,
    PRINTED_GAINS,
    PRINTED_TABLE1,
    QUOTES,
    RIG_NOISE,
    RIG_PERIOD,
    SOURCE,
    SPEC,
)
from invpend_mj.linear import analytic, linearize
from invpend_mj.model import bundled
from invpend_mj.model.extract import find_cartpole
from invpend_mj.sim import measurement, observer
from invpend_mj.sim.metrics import response_figures
from invpend_mj.sim.signals import Disturbance, Noise, Reference
from invpend_mj.sim.simulate import RunConfig

DURATION = 3.0
TABLE1_STEP = 2.5e-5
"""The physics step of Table 1's runs, s: its settling times' estimates (5e-6 s) are within a tenth of their printed
1 ms (at reproduce's 0.25 ms step they are 3e-4 s)."""


def table_figures(t: np.ndarray, theta: np.ndarray) -> dict:
    """Return Table 1's figures of a unit-step theta response that returns to 0: peak (rad), 2 % settling
    (last |theta| > 0.02 peak), time to peak, and the 10-90 % rise of the leading edge (s)."""
    f = response_figures(t, theta, step=False, between=True)
    i_peak = int(np.argmax(np.abs(theta)))
    rising = np.abs(theta[: i_peak + 1]) / abs(theta[i_peak])
    rise = float(np.interp(0.9, rising, t[: i_peak + 1]) - np.interp(0.1, rising, t[: i_peak + 1]))
    return {
        "peak_rad": f.peak,
        "settling_s": f.settling_time_s,
        "time_to_peak_s": f.time_to_peak_s,
        "rise_10_90_s": rise,
    }


def _open_loop_pole(lin) -> float:
    """Return the largest real part of the eigenvalues of A on (theta, theta_dot, x_dot)."""
    return float(np.linalg.eigvals(lin.subset(("theta", "theta_dot", "x_dot")).A).real.max())


def _model_and_cart():
    """Return the bundled model and its cart-pendulum (for MuJoCo's linearisation)."""
    mj = bundled.load_model(MODEL)
    return mj, find_cartpole(mj, MODEL)


SHORT = {"peak_rad": "peak", "settling_s": "settling time", "rise_s": "rise time"}
"""Table 1's rows by their short names."""


def reproduce(ctx) -> None:
    """Add doc 001's claims, scenarios and figures to ``ctx``."""
    lin = analytic.state_space(PARAMS)
    law = design_law(MODEL, "three-state", {})
    mj = laws.design(MODEL, "three-state", plant="mujoco").law
    exact, on_mj = law.gains["thesis_units"], mj.gains["thesis_units"]
    c = ctx.claimer(DOC, SOURCE, QUOTES)
    two_k_m1 = 2 * PARAMS.b / PARAMS.M  # 2K/m1, 1/s in any units
    thesis_g = three_state(analytic.state_space(replace(PARAMS, g=32.174 * units.FOOT_M))).gains["thesis_units"]
    units_of = {"H1": "1/s^2", "H2": "1/s", "H3": "1/(ft s)", "C": "lbf s^2"}
    for name in ("H1", "H2", "H3", "C"):
        note = (
            f"relative difference {(PRINTED_GAINS[name] - exact[name]) / abs(exact[name]):+.2e}; "
            f"with the thesis's g = 32.174 ft/s^2 in place of g0: {thesis_g[name]:.6g}"
        )
        if name == "H2":
            note += (
                f"; the printed value equals the exact H2 + 2K/m1 = {exact['H2'] + two_k_m1:.4f}: eq (36a)'s "
                f"cart-friction term with its sign flipped"
            )
        c(
            id=f"doc001.{name}",
            label=f"Feedback constant {name}",
            quantity=f"feedback constant {name} of eqs (36a)-(36c) in the thesis's units "
            "(s/((s+5)(s^2+12s+100)), C = -m1 l)",
            unit=units_of[name],
            where="eqs (36a)-(36c), chapter VII",
            printed=repr(PRINTED_GAINS[name]),
            analytic=exact[name],
            mujoco=on_mj[name],
            note=note,
        )
    mujoco_lin = linearize.cartpole(*_model_and_cart())
    c(
        id="doc001.open_loop.max_real_pole_per_s",
        label="Open loop: the unstable pole",
        quantity="the largest real part of the open-loop poles on (theta, theta_dot, x_dot) (the transfer function "
        "under eq (27): 'negative coefficients in the denominator')",
        unit="1/s",
        where="transfer function under eq (27)",
        analytic=_open_loop_pole(lin),
        mujoco=_open_loop_pole(mujoco_lin),
        note=f"unstable: the pendulum falls by e-folding every {1 / _open_loop_pole(lin):.3g} s without feedback",
    )
    _equations(c, mujoco_lin)
    printed_law = law_from_gains(lin, *from_thesis_units(PRINTED_GAINS))

    ctx.progress(0.05)
    step = RunConfig(duration=DURATION, reference=Reference(1.0))
    runs = {  # at TABLE1_STEP: Table 1's times are printed to 1 ms, their estimates within a tenth of it
        "exact": ctx.run(
            DOC, "001_table1_step_exact_gains", Scenario(MODEL, "three-state", config=step), step=TABLE1_STEP
        ),
        "printed": ctx.run(
            DOC,
            "001_table1_step_printed_gains",
            Scenario(MODEL, "three-state", config=step, law=printed_law),
            step=TABLE1_STEP,
        ),
    }
    t = runs["exact"].result["t_s"]
    linear = {
        k: control.step_response(lw.closed_loop(lin), T=t).outputs[lin.states.index("theta")][0]
        for k, lw in (("exact", law), ("printed", printed_law))
    }
    figs = {
        k: {"linear": table_figures(t, linear[k]), "nonlinear": table_figures(t, runs[k].result["theta_rad"])}
        for k in runs
    }
    _table1(ctx, c, runs, figs)
    ctx.progress(0.3)
    zero = ctx.run(
        DOC,
        "001_fig9_zero_input",
        Scenario(MODEL, "three-state", config=RunConfig(duration=DURATION, initial={"theta": 0.2})),
    )
    tz = zero.result["t_s"]
    z_lin = control.initial_response(law.closed_loop(lin), T=tz, X0=[0.0, 0.2, 0.0, 0.0])
    zl = {s: z_lin.outputs[lin.states.index(s)] for s in ("x", "theta", "x_dot")}
    settling = lambda t, th: response_figures(t, th, step=False, between=True).settling_time_s
    settle = c(
        id="doc001.zero_input.settling_s",
        label="Zero-input response: settling time",
        figure="001_fig9_zero_input",
        quantity="zero-input response from theta0 = 0.2 rad: 2 % settling "
        "time of theta (last |theta| > 0.02 x 0.2 rad)",
        unit="s",
        where="Figure 9",
        analytic=settling(tz, zl["theta"]),
        **ctx.mujoco(zero, lambda o: settling(o.result["t_s"], o.result["theta_rad"])),
    )
    c(
        where="chapter VIII (rig result)",
        id="doc001.rig.predicted_settling_band_s",
        label="Chapter VIII: the band 'less than 15 %' allows",
        figure="001_fig9_zero_input",
        quantity="the predicted 2 % settling time from theta0 = 0.2 rad (doc001.zero_input.settling_s) times 0.85 "
        "and 1.15: the band the rig's measured settling time lies in by chapter VIII",
        unit="s",
        analytic=[0.85 * settle.analytic, 1.15 * settle.analytic],
        mujoco=[0.85 * settle.mujoco, 1.15 * settle.mujoco],
        note="the rig's measured settling time (Figure 13) is not in the text, so the sentence itself is not "
        "checked (the statements not checked say what it needs)",
    )
    c(
        id="doc001.zero_input.max_cart_ft",
        label="Zero-input response: largest cart excursion",
        figure="001_fig9_zero_input",
        quantity="zero-input response from theta0 = 0.2 rad: largest |x| of the cart",
        unit="ft",
        where="Figure 9",
        analytic=float(np.abs(zl["x"]).max()) / units.FOOT_M,
        note=f"{12 * float(np.abs(zl['x']).max()) / units.FOOT_M:.2g} in on the linear model: chapter VII's 'a few "
        "inches' of cart displacement",
        **ctx.mujoco(zero, lambda o: float(np.abs(o.result["x_m"]).max()) / units.FOOT_M),
    )

    ctx.progress(0.4)
    pushes = {}
    for target, size in (("cart", 0.05), ("pendulum", 0.01)):
        push = Disturbance("impulse", target, size, 0.5)
        caption = f"Doc 001 rig push test: {size} N s impulse on the bob at 0.5 s"
        pushes[target] = ctx.run(
            DOC,
            f"001_push_{target}",
            Scenario(MODEL, "three-state", config=RunConfig(duration=DURATION, disturbances=(push,))),
            video=caption if target == "pendulum" else None,
        )
        c(
            id=f"doc001.push_{target}.peak_rad",
            label=f"Push test: largest angle after a push on the {'bob' if target == 'pendulum' else 'cart'}",
            figure="001_push_test",
            quantity=f"the rig's push test: largest |theta| after a {size} N s "
            f"impulse on the {'bob' if target == 'pendulum' else 'cart'} (over 10 ms at 0.5 s); recovered: "
            f"|theta| at {DURATION:g} s = {abs(pushes[target].result['theta_rad'][-1]):.2e} rad",
            unit="rad",
            where="chapter VIII (pushes)",
            analytic=float(np.abs(pushes[target].twin["theta"]).max()),
            **ctx.mujoco(pushes[target], lambda o: sampled_abs_peak(o.result["theta_rad"])),
        )

    requirements.reproduce(ctx, lin)
    rig = _rig(ctx, c, law, lin)
    ctx.progress(0.5)
    sentences.reproduce(ctx, law, lin, mujoco_lin, runs["exact"], figs["exact"]["linear"]["peak_rad"])
    ctx.progress(0.55)
    figures.draw(ctx, law, lin, t, runs, linear, figs, zero, zl, pushes)
    figures.rig(ctx, rig, RIG_NOISE)


EQ26 = (("theta_dot", "theta"), ("theta_dot", "x_dot"), ("x_dot", "theta"), ("x_dot", "x_dot"))
"""The entries of eq (26)'s A that it prints as formulas (row, column), B's two after them."""


def _equations(c, mujoco_lin) -> None:
    """Eqs (35)-(36)'s printed coefficients, and eq (26)'s state equations as printed against MuJoCo's
    linearisation."""
    z, w, xi = SPEC["z"], SPEC["omega_n"], SPEC["xi"]
    c(
        id="doc001.eq35_36.coefficients",
        label="Eqs (35)-(36): the chosen closed loop's coefficients",
        quantity="the coefficients of s^2 + 2 xi omega_n s + omega_n^2 in eq (35) (12, 100) and of its denominator "
        "s^3 + a s^2 + b s + c on the right of eqs (36a)-(36c) (a = 2 xi omega_n + z, b = omega_n^2 + 2 xi omega_n "
        "z, c = z omega_n^2, eqs (33a)-(33c)), at z = 5, omega_n = 10, xi = 0.6",
        unit="1/s, 1/s^2, 1/s, 1/s^2, 1/s^3",
        where="eqs (35), (36a)-(36c)",
        printed=["12", "100", "17", "160", "500"],
        analytic=[2 * xi * w, w * w, 2 * xi * w + z, w * w + 2 * xi * w * z, z * w * w],
    )
    m1, m2, ell, K, g = PARAMS.M, PARAMS.m, PARAMS.l, PARAMS.b, PARAMS.g
    printed_form = [g / ell * (1 + m2 / m1), K / (ell * m1), -m2 * g / m1, -K / m1, -1 / (m1 * ell), 1 / m1]
    idx = lambda s: mujoco_lin.states.index(s)
    mj = [float(mujoco_lin.A[idx(i), idx(j)]) for i, j in EQ26]
    mj += [float(mujoco_lin.B[idx("theta_dot"), 0]), float(mujoco_lin.B[idx("x_dot"), 0])]
    c(
        id="doc001.eq26.entries",
        label="Eq (26): the state equations as printed",
        quantity="eq (26)'s entries as printed, (g/l)(1 + m2/m1) and K/(l m1) in z2', -m2 g/m1 and -K/m1 in z3', "
        "then u's -1/(m1 l) and 1/m1, in SI (analytic: the printed formulas; mujoco: the bundled model's "
        "linearisation)",
        unit="SI (1/s^2, 1/(m s), m/s^2, 1/s, 1/(kg m), 1/kg)",
        where="eq (26)",
        analytic=printed_form,
        mujoco=mj,
        note="eq (26b)'s 1 + m2/m is read with m = m1 (the transfer function under eq (27) writes m2/m1); so read, "
        "eq (26) is the linearised eqs (24)-(25) and MuJoCo's model gives the same entries",
    )


COLUMNS = {
    "linear": ("exact", "analytic", "the linear model with the exact gains (H2 = 27.3603)", "mujoco: the nonlinear"),
    "nonlinear": (
        "printed",
        "mujoco",
        "the nonlinear model (MuJoCo) with the printed gains, whose H2 = 27.7789 carries the slip",
        "analytic: the linear",
    ),
}
"""Table 1's columns -> (the gains it was computed with, the model judged, what it compares, the other model
shown beside it): found by
doc001.table1.*.off_by_gains, each column within about 1 % of one gain set and 11-13 % of the other."""
PAIRED = ("peak_rad", "settling_s")
"""Table 1's rows that tell the gain sets apart (the 'rise time' is 0.24 s with both)."""


def _table1(ctx, c, runs: dict, figs: dict) -> None:
    """Table 1's entries, each column against the gains and model it really compares (COLUMNS), which gain set
    each column matches, and where the printed settling times' difference comes from."""
    rows = (
        ("peak_rad", "peak_rad", "maximum peak of theta"),
        ("settling_s", "settling_s", "2 % settling time of theta (last |theta| > 0.02 x its peak)"),
        ("rise_s", "time_to_peak_s", "'rise time' of theta, taken as the time to the peak"),
    )
    mj_figure = lambda key: (
        (lambda o: sampled_peak(o.result["theta_rad"]))
        if key == "peak_rad"
        else (lambda o: table_figures(o.result["t_s"], o.result["theta_rad"])[key])
    )
    for column, (gains, reference, compares, other) in COLUMNS.items():
        for key, value_key, what in rows:
            f = figs[gains]["linear"]
            note = {
                "peak_rad": f"with the {'printed' if gains == 'exact' else 'exact'} gains the linear peak is "
                f"{figs['printed' if gains == 'exact' else 'exact']['linear']['peak_rad']:.5g} rad",
                "settling_s": f"with the {'printed' if gains == 'exact' else 'exact'} gains the linear settling "
                f"time is {figs['printed' if gains == 'exact' else 'exact']['linear']['settling_s']:.4f} s",
                "rise_s": f"the printed 'rise time' is near the time to the peak ({f['time_to_peak_s']:.4f} s), not "
                f"the 10-90 % rise of the leading edge ({f['rise_10_90_s']:.3f} s)",
            }[key]
            c(
                id=f"doc001.table1.{column}.{key}",
                label=f"Table 1, its '{column} model' column: {SHORT[key]}",
                figure="001_fig7a_8_unit_step",
                quantity=f"{what}, unit step of r: Table 1's '{column} model' column against {compares} "
                f"({other} model, same gains)",
                unit=key.split("_")[-1],
                where="Table 1",
                printed=PRINTED_TABLE1[column][key],
                analytic=f[value_key],
                **ctx.mujoco(runs[gains], mj_figure(value_key)),
                reference=reference,
                atol=0.0 if key == "peak_rad" else 1e-3,  # times: one 1 ms sample
                note=note,
            )
    for column in COLUMNS:
        printed = np.array([float(PRINTED_TABLE1[column][k]) for k in PAIRED])
        mj = {g: [ctx.mujoco(runs[g], mj_figure(k))["mujoco"] for k in PAIRED] for g in ("exact", "printed")}
        c(
            id=f"doc001.table1.{column}.off_by_gains",
            label=f"Table 1: which gains its '{column} model' column was computed with",
            figure="001_fig7a_8_unit_step",
            quantity=f"largest relative difference of Table 1's '{column} model' peak and settling time from the "
            "response with the exact gains, then with the printed gains (analytic: the linear model; mujoco: the "
            "nonlinear one)",
            unit="1",
            where="Table 1",
            analytic=[_off(printed, [figs[g]["linear"][k] for k in PAIRED]) for g in ("exact", "printed")],
            mujoco=[_off(printed, mj[g]) for g in ("exact", "printed")],
            note=f"the '{column} model' column is {COLUMNS[column][2]}",
        )
    settle = lambda o: table_figures(o.result["t_s"], o.result["theta_rad"])["settling_s"]
    nonlinearity = ctx.mujoco(runs["exact"], settle)["mujoco"] - figs["exact"]["linear"]["settling_s"]
    c(
        id="doc001.table1.settling_difference_s",
        label="Table 1: where its settling times' difference comes from",
        figure="001_fig7a_8_unit_step",
        quantity="settling time with the exact gains minus with the printed gains (analytic: the linear model; "
        "mujoco: the nonlinear one): the gains' share of Table 1's 0.970 - 0.870 = 0.100 s between its columns",
        unit="s",
        where="Table 1",
        analytic=figs["exact"]["linear"]["settling_s"] - figs["printed"]["linear"]["settling_s"],
        **ctx.mujoco((runs["exact"], runs["printed"]), lambda a, b: settle(a) - settle(b)),
        note=f"the nonlinearity's own share (MuJoCo minus the linear model, exact gains) is {nonlinearity:+.1e} s: "
        "the difference the thesis reads as linear vs nonlinear comes from the gains",
    )


def _off(printed: np.ndarray, values) -> float:
    """Return the largest |printed / value - 1| of a column's entries."""
    return float(np.max(np.abs(printed / np.asarray(values, dtype=float) - 1)))


RIG_DURATION = 10.0
"""The rig run's length, s: from rest, its sensors' noise the only input."""


def _rig(ctx, c, law, lin):
    """The rig's own sensors feeding the law (chapter VII): theta, theta_dot and x_dot measured with noise, the
    law at 1 kHz, from rest; the rms of theta against the stationary rms of the linear loop (a discrete Lyapunov
    equation)."""
    measured = ("theta", "theta_dot", "x_dot")
    sensors = measurement.Sensors(measured, noise=RIG_NOISE)
    est = observer.Estimator(sensors, observer.design("none", lin, law, sensors, RIG_PERIOD))
    config = RunConfig(duration=RIG_DURATION, control_period=RIG_PERIOD, noise=Noise(RIG_NOISE), estimator=est)
    run = ctx.run(DOC, "001_rig_sensors", Scenario(MODEL, "three-state", config=config), control_period=RIG_PERIOD)
    c(
        id="doc001.rig_sensors.theta_rms_deg",
        label="The rig's sensors: what their noise leaves of θ",
        figure="001_rig_sensors",
        quantity="the law fed by the rig's potentiometer (theta) and tachometers (theta_dot, x_dot) with white noise "
        "of std 0.05 deg, 0.02 rad/s and 5 mm/s at 1 kHz, from rest: rms of theta over 10 s",
        unit="deg",
        where="chapter VII (sensors)",
        analytic=_stationary_rms_deg(law, lin, measured),
        **ctx.mujoco(run, lambda o: float(np.degrees(np.sqrt(np.mean(o.result["theta_rad"] ** 2))))),
        note="it stays up; analytic: the stationary rms of the linear loop sampled at 1 kHz with the same noise "
        "(x, which the law does not feed back, left out); a 10 s run holds about 50 of the loop's correlation "
        "times, so its rms scatters about the stationary one by about 10 %",
    )
    return run


def _stationary_rms_deg(law, lin, measured: tuple[str, ...]) -> float:
    """Return the stationary rms of theta, deg, of the linear loop x+ = (Ad - Bd K) x - Bd K v sampled at
    RIG_PERIOD, v the sensors' white noise (Sigma = A Sigma A' + Q, scipy's discrete Lyapunov solver), over the
    states other than x (which nothing feeds back, and which feeds nothing)."""
    Ad, Bd = observer.discretise(lin, RIG_PERIOD)
    K = np.atleast_2d(law.K)
    keep = [i for i, s in enumerate(lin.states) if s != "x"]
    A = (Ad - Bd @ K)[np.ix_(keep, keep)]
    V = np.diag([RIG_NOISE.get(s, 0.0) ** 2 for s in lin.states])
    Q = ((Bd @ K) @ V @ (Bd @ K).T)[np.ix_(keep, keep)]
    sigma = scipy.linalg.solve_discrete_lyapunov(A, Q)
    i = keep.index(lin.states.index("theta"))
    return math.degrees(math.sqrt(sigma[i, i]))
