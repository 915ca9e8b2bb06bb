"""Document 001's checkable sentences beyond its numbers (chapter VIII; Table 1's in chapter VII), each a claim.

* "As expected, complete instability resulted when any one of the feedback variable was eliminated":
  each of H1, H2, H3 set to 0 in turn (the others as designed): the closed loop's largest real pole
  on the analytic model and on MuJoCo's linearisation, and how the MuJoCo loop fails from 0.01 rad:
  the time it falls, or, for a loop only slowly unstable, the growth rate of the cart's speed.
* "System stability was maintained in the presence of external noise in the form of lateral forces
  applied to the pendulum mass as well as lateral forces applied to the cart": the largest impulse
  (over 10 ms) on the bob and on the cart that the MuJoCo loop, with its 10 N force limit, brings back (the
  region of attraction's criterion, invpend_mj.analysis.roa, from the state the impulse leaves), converged in the step.
* "The results obtained from the responses of the linear and nonlinear models, shown in Table 1,
  are so close, that the difference is insignificant": the nonlinear peak against the linear one.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from invpend_mj.analysis import roa
from invpend_mj.analysis.convergence import sampled_peak
from invpend_mj.app.scenario import Scenario, effects
from invpend_mj.controllers.three_state import STATES, law_from_gains
from invpend_mj.documents.doc001 import DOC, MODEL, PRINTED_TABLE1, QUOTES, SOURCE
from invpend_mj.model.plant import load_plant
from invpend_mj.sim.record import state_column
from invpend_mj.sim.signals import IMPULSE_WIDTH, Disturbance
from invpend_mj.sim.simulate import RunConfig, run

FAIL_THETA0 = 0.01
"""Initial angle of the runs with a feedback removed, rad."""
FAIL_DURATION = 20.0
PUSH_RESOLUTION = 1e-6
"""The largest pushes' resolution, N s: the brackets add at most 5.5 times this to the converged value's estimate
(invpend_mj.analysis.convergence), within 1e-4 of the pushes (0.13 and 1.2 N s)."""
PUSH_STEPS = (0.5, 0.25, 0.125)
"""The largest pushes are found at these fractions of the model's step and extrapolated to h -> 0: at the model's
step the force limit's switches leave a second-order term too large for the extrapolation (measured, the estimate
of the push on the bob before the brackets' share: 2.4e-5 N s, 1.8e-4 of it, from steps 1, 0.5, 0.25 ms; 7e-7 N s
from 0.5, 0.25, 0.125 ms)."""
TARGETS = ("pendulum", "cart")
PUSH_SCAN = 0.01 * 2.0 ** np.arange(11)
"""The sizes scanned first, N s (0.01 to 10.24): the searches refine from the last brought back to the first not."""


def _fall_time(o) -> float:
    """Return when |theta| of a run that fell reached the fall limit, s: its last sample is the state before the
    step that crossed it, so the crossing is taken along that sample's rate (smooth in h, as a time read off the
    samples is not)."""
    t, theta, rate = o.result["t_s"][-1], o.result["theta_rad"][-1], o.result["theta_dot_radps"][-1]
    return float(t + (o.plant.fall_limit - abs(theta)) / abs(rate))


def max_real_pole(lin, law) -> float:
    """Return the largest real part of the closed-loop poles on (theta, theta_dot, x_dot) (x feeds nothing back)."""
    sub = lin.subset(STATES)
    K = np.array([law.K[law.states.index(s)] for s in STATES])
    return float(np.linalg.eigvals(sub.A - sub.B[:, [0]] @ K[None, :]).real.max())


def push_plants(timestep: float) -> dict:
    """Return the push searches' cases (TARGETS), one plant of the model at ``timestep`` s for both."""
    return dict.fromkeys(TARGETS, load_plant(MODEL, timestep=timestep))


def impulses(plants: dict, law) -> Callable[[str, np.ndarray], np.ndarray]:
    """Return the push searches' family of initial states (roa.largest_brought_back): ``f(target, sizes)``, the
    states (rows, the plant's ``state_names``) an impulse of each size (N s) on ``target`` leaves on the loop at
    rest, when its force ends (IMPULSE_WIDTH s)."""

    def after(target: str, sizes: np.ndarray) -> np.ndarray:
        plant, rows = plants[target], []
        for size in sizes:
            push = Disturbance("impulse", target, float(size), 0.0)
            r = run(plant, law, RunConfig(duration=IMPULSE_WIDTH, disturbances=(push,)))
            rows.append([r[state_column(name)][-1] for name in plant.state_names])
        return np.array(rows)

    return after


def push_brackets(plants: dict, law) -> dict[str, tuple[float, float]]:
    """Return each target's bracket of the largest push brought back: PUSH_SCAN's last size brought back (or 0)
    and its first not."""
    scan = dict.fromkeys(TARGETS, PUSH_SCAN)
    ok = roa.classify_values(plants, law, impulses(plants, law), scan, roa.DURATION, roa.certify_cases(plants, law))
    start = {}
    for target in TARGETS:
        if ok[target].all():
            raise RuntimeError(f"the loop brings back every push on the {target} up to {PUSH_SCAN[-1]:g} N s")
        first = int(np.argmin(ok[target]))
        start[target] = (float(PUSH_SCAN[first - 1]) if first else 0.0, float(PUSH_SCAN[first]))
    return start


def largest_pushes(law) -> tuple[list[dict[str, float]], dict[str, tuple[float, float]]]:
    """Return the largest impulse (N s) on the bob and on the cart brought back (analysis.roa's criterion over
    20 s after it) at each of PUSH_STEPS, to PUSH_RESOLUTION, and their h -> 0 values with their estimates
    (roa.converged_largest; both targets in one batch), from :func:`push_brackets` at the model's step."""
    h = load_plant(MODEL).model.opt.timestep
    start = push_brackets(push_plants(h), law)
    steps = tuple(f * h for f in PUSH_STEPS)
    found, converged = roa.converged_largest(
        push_plants, law, lambda plants: impulses(plants, law), start, steps, resolution=PUSH_RESOLUTION
    )
    return [f.middle for f in found], converged


def reproduce(ctx, law, lin, mujoco_lin, table1_run, linear_peak: float) -> None:
    """Add the sentences' claims: ``law`` as designed, ``lin`` / ``mujoco_lin`` the analytic model and MuJoCo's
    linearisation, ``table1_run`` Table 1's converged run with the exact gains and ``linear_peak`` its linear
    model's peak, rad."""
    c = ctx.claimer(DOC, SOURCE, QUOTES)
    H = np.array([law.gains[k] for k in ("H1_per_s2", "H2_per_s", "H3_per_ms")])
    for k, name in enumerate(("H1", "H2", "H3")):
        removed = H.copy()
        removed[k] = 0.0
        cut = law_from_gains(lin, removed, law.gains["C_Ns2"], name=f"three-state-without-{name}")
        pole = max_real_pole(lin, cut)
        c(
            id=f"doc001.feedback_removed.{name}.max_real_pole_per_s",
            label=f"Without {name}: fastest closed-loop pole",
            where="chapter VIII (feedback removed)",
            quantity=f"with {name} = 0 (the other gains as designed): the largest real part of the closed-loop "
            "poles ('complete instability resulted when any one of the feedback variable was eliminated')",
            unit="1/s",
            analytic=pole,
            mujoco=max_real_pole(mujoco_lin, cut),
            note=("stable" if pole <= 0 else "unstable" if pole * FAIL_DURATION > 10 else "slowly unstable")
            + (f": e-folding time {1 / pole:.2g} s" if pole > 0 else ""),
        )
        run = ctx.run(
            DOC,
            f"001_without_{name}",
            Scenario(
                MODEL, "three-state", law=cut, config=RunConfig(duration=FAIL_DURATION, initial={"theta": FAIL_THETA0})
            ),
            with_twin=False,
        )
        if run.result.stop == "fell":
            c(
                id=f"doc001.feedback_removed.{name}.fall_s",
                label=f"Without {name}: time to fall",
                where="chapter VIII (feedback removed)",
                quantity=f"with {name} = 0, from theta0 = {FAIL_THETA0:g} rad: the time the MuJoCo loop falls "
                "(|theta| within 1 deg of the hinge's range)",
                unit="s",
                **ctx.mujoco(run, _fall_time),
                note="complete instability: the pendulum falls",
            )
            continue
        t, v = run.result["t_s"], run.result["x_dot_mps"]
        late, early = FAIL_DURATION, FAIL_DURATION / 2
        growth = ctx.mujoco(run, lambda o, a=early, b=late: _growth(o.result["t_s"], o.result["x_dot_mps"], a, b))
        c(
            id=f"doc001.feedback_removed.{name}.cart_speed_growth_per_s",
            label=f"Without {name}: growth of the cart's speed",
            where="chapter VIII (feedback removed)",
            quantity=f"with {name} = 0, from theta0 = {FAIL_THETA0:g} rad: growth rate of the cart's speed, "
            f"ln(|x_dot({late:g} s)| / |x_dot({early:g} s)|) / {late - early:g} s",
            unit="1/s",
            analytic=pole,
            **growth,
            note=f"slowly unstable: the pendulum stays up for the whole {FAIL_DURATION:g} s; e-folding time "
            f"{1 / growth['mujoco']:.2g} s (measured: the cart's speed on MuJoCo; the linear model's pole gives "
            f"{1 / pole:.3g} s) beside the document's 'complete instability': |theta| <= "
            f"{np.abs(run.result['theta_rad'][t >= 1.0]).max():.2g} rad after 1 s while the cart runs away ever "
            f"faster (|x_dot| = {abs(v[-1]):.3g} m/s at {FAIL_DURATION:g} s)",
        )

    h = load_plant(MODEL).model.opt.timestep
    steps, converged = largest_pushes(law)
    for target in TARGETS:
        found = [v[target] for v in steps]
        largest, est = converged[target]
        c(
            id=f"doc001.push_{target}.largest_survived_Ns",
            label=f"Largest push survived, on the {'bob' if target == 'pendulum' else 'cart'}",
            where="chapter VIII (pushes)",
            figure="001_push_test",
            quantity=f"the largest impulse (over {IMPULSE_WIDTH * 1e3:g} ms, the loop at rest) on the "
            f"{'bob' if target == 'pendulum' else 'cart'} after which the loop does not fall and is back within "
            f"1 deg over the last second of {roa.DURATION:g} s ('system stability was maintained in the presence "
            "of external noise in the form of lateral forces'); converged in the step (h -> 0)",
            unit="N s",
            mujoco=largest,
            mujoco_error_est=est,
            mujoco_includes=effects(Scenario(MODEL, "three-state"), load_plant(MODEL)),
            note="with the model's 10 N force limit (the thesis gives none); the rig's pushes are not quantified. "
            f"Found at {', '.join(f'{f * h * 1e3:g}' for f in PUSH_STEPS)} ms to {PUSH_RESOLUTION:g} N s "
            f"({', '.join(f'{v:.7f}' for v in found)} N s) and extrapolated to h -> 0; the +- is the "
            "extrapolation's estimate plus what the brackets leave (invpend_mj.analysis.convergence)",
        )

    c(
        where="eq (23)",
        id="doc001.eq23.theta_sq_divisor",
        label="Eq (23): cos θ ≈ 1 − θ²/6",
        quantity="the divisor of theta^2 in eq (23)'s series of cos theta (cos theta = 1 - theta^2/2! + ...)",
        unit="1",
        printed="6",
        analytic=2.0,
        note="the thesis truncates the series to 1 for the linear model, so no result changes; the two printed "
        f"terms at Figure 9's 0.2 rad give {1 - 0.2**2 / 6:.5f} against cos 0.2 = {math.cos(0.2):.5f} "
        f"(1 - theta^2/2 = {1 - 0.2**2 / 2:.5f}); 6 is the divisor of theta^3 in eq (22)'s series of sin theta",
    )
    printed = {m: float(PRINTED_TABLE1[m]["peak_rad"]) for m in ("linear", "nonlinear")}
    peak = ctx.mujoco(table1_run, lambda o: sampled_peak(o.result["theta_rad"]))
    c(
        where="Table 1 and the text before it",
        id="doc001.table1.nonlinear_vs_linear.peak_rel",
        label="Table 1: nonlinear vs linear peak",
        figure="001_fig7a_8_unit_step",
        quantity="Table 1, exact gains: (nonlinear - linear) / linear peak of theta ('so close, that the difference "
        "is insignificant'); nonlinear: MuJoCo's converged peak, linear: the analytic model's",
        unit="1",
        mujoco=(peak["mujoco"] - linear_peak) / linear_peak,
        mujoco_error_est=peak["mujoco_error_est"] / linear_peak,
        mujoco_includes=peak["mujoco_includes"],
        note="insignificant indeed; Table 1's own peaks "
        f"({PRINTED_TABLE1['nonlinear']['peak_rad']} and {PRINTED_TABLE1['linear']['peak_rad']} rad) differ by "
        f"{100 * (printed['nonlinear'] - printed['linear']) / printed['linear']:+.2g} % because its columns used "
        "different gains (doc001.table1.linear.off_by_gains, doc001.table1.nonlinear.off_by_gains), not because of "
        "the nonlinearity",
    )


def _growth(t: np.ndarray, v: np.ndarray, early: float, late: float) -> float:
    """Return ln(|v(late)| / |v(early)|) / (late - early), 1/s (v at the samples nearest those times)."""
    i, j = (int(np.argmin(np.abs(t - x))) for x in (early, late))
    return math.log(abs(v[j]) / abs(v[i])) / (t[j] - t[i])
