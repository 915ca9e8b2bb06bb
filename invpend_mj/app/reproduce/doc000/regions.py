"""Document 000's region of attraction (section 5, "the small range of regulated angles"): each of the five limit
cases' largest angle brought back, searched at four, two and one times the model's step and extrapolated to
h -> 0, beside its static bound and its certificate."""

from __future__ import annotations

import math

from invpend_mj.analysis import roa, roa_sweep
from invpend_mj.app.scenario import Scenario, effects
from invpend_mj.documents.doc000 import MODEL, NOZZLE_LIMIT_RAD, PARAMS, THRUST_N

ROA_RESOLUTION = math.radians(1e-4)


def reproduce(c, cases: dict, law) -> tuple:
    """File the five cases' claims with the claimer ``c`` and return (the search at the model's step, the static
    bounds by case, the certificates as JSON by case) for the figures."""
    # the search at four, two and one times the model's step: the boundaries' h -> 0 limits (analysis.convergence)
    h = cases[roa.PAPER_CASE].model.opt.timestep
    certificates = roa.certify_cases(cases, law)
    found, converged = roa.converged_largest(
        lambda step: cases if step == h else roa_sweep.sweep_plants(MODEL, timestep=step),
        law,
        roa.along_theta,
        roa.theta_brackets(cases, certificates),
        (4 * h, 2 * h, h),
        resolution=ROA_RESOLUTION,
        known=(h, certificates),
    )
    along = found[-1]
    certified = {case: roa_sweep.certificate_json(cert, along.roa[case]) for case, cert in certificates.items()}
    mg = PARAMS.m * PARAMS.g
    bounds = {
        "force_unbounded": math.pi / 2,
        "no_limits": math.atan(THRUST_N / mg),
        "position_limit": math.atan(THRUST_N * math.sin(NOZZLE_LIMIT_RAD) / mg),
    }
    names = {
        "force_unbounded": "no limits, read as the lateral force Z unbounded (the pendulum model's input, eqs (5)-(6))",
        "no_limits": "no limits, read as the nozzle angle unbounded (ideal nozzle, |Z| <= T)",
        "position_limit": "the +-20 deg limit (ideal nozzle)",
        "position_rate_limit": "+-20 deg and 60 deg/s (the paper's simulation)",
        "nozzle_dynamics": "+-20 deg, 60 deg/s and the 400/(s^2+40s+400) servo",
    }
    for case, (value, est) in converged.items():
        c(
            id=f"doc000.roa_deg.{case}",
            label=f"Region of attraction: {roa.CASE_LABELS[case]}",
            figure="000_roa",
            quantity=f"largest theta0 (theta_dot0 = 0) brought back to |theta| <= 1 deg "
            f"over the last second of 20 s, {names[case]}; converged in the step (h -> 0)",
            unit="deg",
            where="section 5 (range of regulated angles)",
            analytic=math.degrees(bounds[case]) if case in bounds else None,
            mujoco=math.degrees(value),
            mujoco_error_est=math.degrees(est),
            mujoco_includes=effects(
                Scenario(MODEL, "pd-aircraft", nozzle=roa.CASES[case]["nozzle"], limits=roa.CASES[case]["limits"]),
                cases[case],
            ),
            note=(
                "analytic: the static bound atan(Z_max/(m g)), the largest angle at which the largest "
                "lateral force can hold the pendulum (90 deg for an unbounded Z)"
                + (
                    f"; the hinge's range stops the search at {math.degrees(cases[case].fall_limit):g} deg"
                    if case == "force_unbounded"
                    else ""
                )
                + ". "
                if case in bounds
                else ""
            )
            + _certified_words(certified[case])
            + f" Found at four, two and one times the model's step to {math.degrees(ROA_RESOLUTION):g} deg "
            f"({', '.join(f'{math.degrees(f.middle[case]):.4f}' for f in found)} deg) and "
            "extrapolated to h -> 0; the +- is the extrapolation's estimate plus what the brackets leave "
            "(invpend_mj.analysis.convergence).",
        )
    return along, bounds, certified


def _certified_words(cert: dict) -> str:
    """Return a claim's note on its case's certificate (roa_sweep.certificate_json): the certified reach beside the
    sampled one, or why there is none."""
    if "none" in cert:
        return f"Certificate: none ({cert['none']})."
    return (
        f"Certified inner bound (a Lyapunov level set on which the limits hold and V decays, docs/certificate.md): "
        f"theta0 up to {cert['theta0_deg']:.3f} deg with the nozzle at its command, "
        f"{100 * cert['fraction_of_sampled']:.0f} % of the sampled reach; the runs stop at their certified decisions."
    )
