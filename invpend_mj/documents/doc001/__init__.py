"""Document 001 (001_2b71566d0b29e135.txt), Hamidi-Hashemi (1973): a cart-pendulum stabilised by feedback
of theta, theta_dot and the cart's velocity, designed by pole placement, simulated and built.

What it says, in SI (units and signs: invpend_mj.conventions); its claims: ``invpend_mj.app.reproduce.doc001``.
"""

from __future__ import annotations

from invpend_mj import units
from invpend_mj.params import PlantParams

DOC = "001"
"""Its number: claim ids start doc001., figures and scenarios 001_."""
SOURCE = "001_2b71566d0b29e135.txt"
"""Its text's file name, which every claim's source cites."""

MODEL = "cartpole_hamidi1973"
"""The bundled model of its rig (chapter VII)."""
MODELS = {MODEL: "doc 001 rig in SI: 2 lbm cart, 0.25 lbm bob, l = 8 in, 0.013 lbf s/ft friction"}

PARAMS = PlantParams(
    M=2 * units.LBM_KG,
    m=0.25 * units.LBM_KG,
    l=8 * units.INCH_M,
    I=0.0,
    b=0.013 * units.LBF_N / units.FOOT_M,
    g=units.G0,
)
"""Chapter VII: m1 = 2 lbm, m2 = 0.25 lbm (point bob), l = 8 in, K = 0.013 lbf s/ft, in SI; g is
standard gravity g0 = 9.80665 m/s^2 (32.17405 ft/s^2; the thesis's 32.174 changes H1 by 4e-7 relative)."""
SPEC = {"z": 5.0, "omega_n": 10.0, "xi": 0.6}
"""Chapter VII: the chosen closed loop s / ((s + 5)(s^2 + 12 s + 100)), eq (35)."""
PRINTED_GAINS = {"H1": 214.2935, "H2": 27.7789, "H3": 15.8549, "C": -0.0414}
"""Chapter VII, printed gains in the thesis's units: H1 1/s^2, H2 1/s, H3 1/(ft s), C lbf s^2."""
PRINTED_TABLE1 = {
    "nonlinear": {"peak_rad": "5.39e-3", "settling_s": "8.70e-1", "rise_s": "2.40e-1"},
    "linear": {"peak_rad": "5.45e-3", "settling_s": "9.70e-1", "rise_s": "2.40e-1"},
}
"""Table 1 as printed: unit-step response of theta, nonlinear and linear model."""

RIG_NOISE = {"theta": 8.7e-4, "theta_dot": 0.02, "x_dot": 0.005}
"""The rig's sensors' noise as the package states it (the thesis gives none): potentiometer theta 0.05 deg, the
tachometers 0.02 rad/s (theta_dot) and 5 mm/s (x_dot), std of white noise at each sample."""
RIG_PERIOD = 1e-3
"""The law's sample period with the rig's sensors, s (1 kHz: the rig's analog loop, sampled)."""

UNCHECKED = (
    (
        "chapter VIII",
        "Some gear chatter was experienced, but this chatter produced insignificant effect on the system.",
        "the rig's gear train (its backlash) is not modelled",
    ),
    (
        "chapter VII",
        "The computer runs indicate that the closed loop transfer function chosen would provide the "
        "proper system behavior.",
        "'proper' has no measure beyond Table 1 and Figures 7-9, which are claims",
    ),
    ("chapter I", "The inverted pendulum system ... has many practical applications.", "a judgement"),
    (
        "chapter I",
        "In the early 1950's, a new method, called the state variable approach, was introduced for modeling and "
        "analyzing control systems.",
        "chapter I surveys methods and their history: nothing in it is a number or a property of this system",
    ),
    (
        "chapter VI",
        "In addition, the indices of performance are not available for this type of transfer function in order to "
        "optimize the system by the Riccati equation.",
        "a statement about the methods of 1973, not about the system (the package's LQR designs this plant from a "
        "Riccati equation all the same: controllers/lqr.py)",
    ),
    (
        "chapter II",
        "This artificial method of balancing the pendulum represents a very accurate dynamic model of a space "
        "missile on take off or of a helicopter in the air",
        "an analogy: no missile or helicopter is modelled (doc 000's free airframe is the nearest: "
        "doc000.fig1.airframe_final_deg)",
    ),
    (
        "chapter IV",
        "In addition, the angular acceleration θ̇, can be assumed small. ... the angular acceleration of the pendulum θ̇",
        "a slip in words, with nothing to compute: θ̇ is the angular velocity (eq (27b)), and it is θ̇², not an "
        "acceleration, that eqs (24)-(25) drop",
    ),
    (
        "eq (31)",
        "ISV = 1/2 |0 −1 0; 1 b 0; 0 a c| = 1/(2(ab − c))",
        "the extraction garbled the determinants (the one printed evaluates to c); the closed form 1/(2(ab − c)) "
        "is checked against the integral itself in doc001.eq34.isv",
    ),
    (
        "chapter VIII",
        "With these gains, the system performed as predicted. No additional adjustments were necessary to maintain "
        "the pendulum in a vertical position. In general the system performance was excellent.",
        "the rig's own record: no measured trace or number is in the text (what the model predicts with the rig's "
        "sensors is doc001.rig_sensors.theta_rms_deg)",
    ),
    (
        "chapter IX",
        "Also, the simple linearization of the system provided a sufficiently accurate description from which "
        "system design can be accomplished.",
        "a conclusion from Table 1 and chapter VIII, whose measures are claims (doc001.table1.nonlinear_vs_linear."
        "peak_rel, doc002.small_angle.* for larger swings); 'sufficiently' has no measure of its own",
    ),
    (
        "chapter IX",
        "In addition, the normalized third order system curves of Figure 6 provided the information for optimizing "
        "the system with respect to some measure of costs.",
        "'some measure of costs' is not named; for the least gains the charts' choice is checked in "
        "doc001.fig6.least_gain_ratio",
    ),
    (
        "chapter VIII",
        "The measured settling time of the system compared very well with the predicted value. The difference "
        "was less than 15%.",
        "Figure 13's measured trace is missing from the text: checking it needs the rig's measured theta(t) from "
        "0.2 rad (or its settling time and how it was read); a rig-like run would need what the text does not "
        "give either: the servomotor's torque constant and time constant, the gear ratio and wheel radius, the "
        "relay's voltage limit and the tachometers' and potentiometer's scale factors. The band it implies is "
        "doc001.rig.predicted_settling_band_s",
    ),
)
"""Its sentences that no claim checks: (where, the sentence, why)."""

QUOTES = {
    "chapter VII (sensors)": "The cart velocity is measured by a tachometer geared to the driving wheels. The "
    "pendulum angular position is measured by a potentiometer and the angular velocity is measured by a "
    "tachometer.",
    "eqs (36a)-(36c), chapter VII": "Therefore, H₁ = 214.2935, H₂ = 27.7789, H₃ = 15.8549, C₂ = −.0414",
    "Table 1": "Results of Unit-Step Response for θ: maximum peak (radian) 5.39×10⁻³ nonlinear, 5.45×10⁻³ linear; "
    "settling time (sec) 8.70×10⁻¹, 9.70×10⁻¹; rise time (sec) 2.40×10⁻¹, 2.40×10⁻¹",
    "eqs (31), (34)": "The integral square value, ISV, of the transfer function is: ISV = 1/(2(ab − c)) (31) … "
    "ISV = 1/(4 ξ ω_n (z² + 2 ξ ω_n z + ω_n²)) (34). Equation (34) clearly shows that ISV is a decreasing "
    "monotonic function for all positive values of ξ, ω_n, and z.",
    "transfer function under eq (27)": "The transfer function, from the block diagram, θ/u = −(1/(m₁ℓ)) s / (s³ + "
    "(K/m₁) s² − (g/ℓ)(1 + m₂/m₁) s − K g/(m₁ℓ)) clearly indicates that the system is unstable, i.e., negative "
    "coefficients in the denominator.",
    "chapter VII (requirements)": "The maximum peak must be limited to values for which the linear approximation is "
    "valid; the settling time should be small enough to keep the maximum cart displacement to a few inches. A "
    "suitable set of values is: M_p ≤ .2 (rad) T_s < 1 (sec)",
    "chapter VII (minimum gains)": "However, it is desired to meet the requirement with the minimum gains setting "
    "needed for the three state variables. From the curves the values of z, ω_n, and ξ are found to be: ω_n = 10, "
    "ξ = .6, z = 5",
    "eqs (35), (36a)-(36c)": "Then, the transfer function is: T = S/((S + 5)(S² + 12S + 100)) (35). Comparison of "
    "Equations 29 and 35 will result in: K/m₁ − CH₂/(m₁ℓ) + CH₃/m₁ = 17 (36a) … = 160 (36b) … = 500 (36c)",
    "eq (26)": "ż₂ = (g/ℓ)(1 + m₂/m) z₁ + K/(ℓ m₁) z₃ − u/(m₁ℓ) (26b), ż₃ = −(m₂g/m₁) z₁ − (K/m₁) z₃ + u/m₁ (26c)",
    "Table 1 and the text before it": "The results obtained from the responses of the linear and nonlinear models, "
    "shown in Table 1, are so close, that the difference is insignificant.",
    "Figure 9": "In addition, the zero input response of the system for an initial angular position of .2 radians "
    "is shown in Figure 9.",
    "chapter VIII (pushes)": "System stability was maintained in the presence of external noise in the form of "
    "lateral forces applied to the pendulum mass as well as lateral forces applied to the cart.",
    "eq (23)": "then, with sufficient accuracy sin θ = θ − θ³/6 … = θ (22), cos θ = 1 − θ²/6 + … = 1 (23)",
    "chapter VIII (rig result)": "Figure 13 shows the angular position response of the pendulum for an initial "
    "angular offset of .2 radians. The measured settling time of the system compared very well with the "
    "predicted value. The difference was less than 15%.",
    "chapter VIII (feedback removed)": "As expected, complete instability resulted when any one of the feedback "
    "variable was eliminated.",
}
"""Its own words at each place a claim cites (``reproduce.Context.claimer``), maths typeset."""
