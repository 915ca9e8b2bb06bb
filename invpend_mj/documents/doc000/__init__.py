"""Document 000 (000_d482e6076fd8546b.txt), Lazar & Pastor: an aircraft whose thrust-vectored nozzle
holds it upright, treated as an inverted pendulum on a massless cart, with a PD regulator.

What it says, in SI (units and signs: invpend_mj.conventions); its claims: ``claims``.
"""

from __future__ import annotations

import math

from ...params import PlantParams

DOC = "000"
"""Its number: claim ids start doc000., figures and scenarios 000_."""
SOURCE = "000_d482e6076fd8546b.txt"
"""Its text's file name, which every claim's source cites."""

MODEL = "vectored_nozzle_aircraft"
"""The bundled model of its pendulum (eqs (1)-(2)): the aircraft on a massless carriage."""
FREE_MODEL = "vectored_nozzle_aircraft_free"
"""The bundled model of its Figure 1: the airframe flying free in the x-z plane."""
FREE_FLIGHT_JOINTS = ("x", "pitch")
"""The free airframe's joints that play the cart's slide and the pendulum's hinge."""
MODELS = {
    MODEL: "doc 000 aircraft on a massless carriage: +-20 deg, 60 deg/s nozzle, 400/(s^2+40s+400) servo",
    FREE_MODEL: "doc 000 airframe, nozzle and thrust flying free in the x-z plane (Figure 1)",
}

PARAMS = PlantParams(M=0.0, m=15180.0, l=5.4, I=4.2138e5, b=0.0, g=9.81)
"""Section 1: aircraft m, I, l; the cart's mass is negligible (M = 0) and b = 0 before eq (13);
g = 9.81 m/s^2, the value for which m g equals its thrust of 148916 N."""
THRUST_N = 148916.0
"""Section 4: engine thrust, N."""
NOZZLE_LIMIT_RAD = math.radians(20.0)
"""Section 1: nozzle deflection limit, ±20 deg."""
NOZZLE_RATE_RADPS = math.radians(60.0)
"""Section 1: nozzle rate limit, 60 deg/s."""
NOZZLE_TF = ([400.0], [1.0, 40.0, 400.0])
"""Section 1: nozzle dynamics 400/(s^2 + 40 s + 400), numerator and denominator."""
OMEGA_Z = 2.0
"""Section 4: desired natural frequency of the PD loop, rad/s."""
PRINTED: dict[str, float] = {
    "P": -461049,
    "D": -312133,
    "t_r": 3.5,
    "u_max": 50932,
    "K": -1.2815e-5,
    "omega0_sq": -1.90836,
}
"""Section 4 and eq (22), as printed: ``repr`` gives each number's printed digits. (theta(inf) is
printed as "9 deg 21 min", without its sign: ``claims`` sets it beside eq (21).)"""

UNCHECKED = (
    (
        "section 3",
        "It is possible to replace this system by other system with the same ratio between the "
        "parameters ... The outputs parameter of this system will be same",
        "not checked yet: a model scaled with the same K and omega0^2 would test it",
    ),
    ("section 3", "This system is expected to utilize for practical control system testing.", "a plan, not a result"),
    (
        "section 5",
        "The advantage of this system is relatively simply structure. Design of this system and PD "
        "coefficients calculation is also not complicated",
        "a judgement: nothing to measure",
    ),
)
"""Its sentences that no claim checks: (where, the sentence, why)."""

QUOTES = {
    "eq (22)": "Substitute these values into equation (14). Transfer function has following form: "
    "θ(s)/U(s) = −1.2815·10⁻⁵ / (s² − 1.90836) (22)",
    "eq (20), section 4": "Apply equation (20) to calculate parameters P and D of the regulator. State that desired "
    "value of natural frequency is 2 rad/sec. Calculated parameters P, D are: P = −461049, D = −312133",
    "section 4": "Assume that engines of aircraft produce thrust 148916 N and deflection of the vectored nozzle is "
    "limited to ± 20 deg, so maximum value of thrust to control the aircraft is 50932 N",
    "eq (21), section 4": "Apply equation (21) for angle θ calculation in t → ∞: θ(s) = −l/(I ω_z²) U(s) = "
    "5.4·50932 / (4.2138·10⁵·2²) ≈ 9°21′",
    "formula after eq (21), section 4": "For approximate calculation of time of regulation t_r of 2nd order system "
    "utilize formula: t_r = 7/ω_z … t_r = 7/2 = 3.5 sec",
    "Figure 4": "Time response on the input step function is on Figure 4.",
    "Figure 1": "Time response of the inverted pendulum (red line) with same values m, I, l like thrust vectored "
    "aircraft (blue line), shows Figure 1.",
    "eq (5)": "Substituting equations (3), (4) to equations (1), (2): (M + m) d²x/dt² + m l d²θ/dt² cos θ − "
    "m l (dθ/dt)² = u (5)",
    "section 5 (linear vs nonlinear)": "The differences between linear and nonlinear model are small, final results "
    "correspond to the calculation and the comparison between these models is shown on Figure 6.",
    "Figure 6": "Comparison between linear model described by transfer function (22) and nonlinear model "
    "represented by equations (5), (6) is on the Figure 6.",
    "Figure 5": "Figure 5 depicts force in the input to the pendulum. You can see that limited value has not been "
    "exceeded.",
    "section 1 (nozzle limits and servo)": "Angle and rate of deflection is limited and nozzle dynamic is described "
    "by following 2nd order transfer function: 400 / (s² + 40s + 400)",
    "section 5 (range of regulated angles)": "Disadvantage is relatively small range of regulated angles and the "
    "fact, that out of this range the motion of the pendulum becomes uncontrolled.",
}
"""Its own words at each place a claim cites (``reproduce.Context.claimer``), maths typeset."""
