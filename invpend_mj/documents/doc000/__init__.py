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
