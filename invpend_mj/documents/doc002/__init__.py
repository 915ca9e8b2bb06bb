"""Document 002 (002_48d7415e9a048277.txt), Katupitiya: a cart-pendulum by root locus (PD, PID on theta),
pole placement, reference scaling and integral action.

What it says, in SI (units and signs: invpend_mj.conventions); its claims: ``invpend_mj.app.reproduce.doc002``.
"""

from __future__ import annotations

from invpend_mj.params import PlantParams

DOC = "002"
"""Its number: claim ids start doc002., figures and scenarios 002_."""
SOURCE = "002_48d7415e9a048277.txt"
"""Its text's file name, which every claim's source cites."""

MODEL = "cartpole_katupitiya"
"""The bundled model of its cart-pendulum (section 2.1)."""
MODELS = {MODEL: "doc 002 cart-pendulum, M = 2 kg, m = 0.1 kg point mass, l = 0.5 m, no friction"}

PARAMS = PlantParams(M=2.0, m=0.1, l=0.5, I=0.0, b=0.0, g=9.81)
"""Task 1 (a): M = 2 kg, m = 0.1 kg (point mass), l = 0.5 m, g = 9.81, no friction."""
ORDER = ("theta", "theta_dot", "x", "x_dot")
"""Its state order x1..x4 (section 2.3)."""
TASK2_POLES = (-1.25 + 5j, -1.25 - 5j, -4.5396, -2.9748)
"""Task 2 (b): closed-loop poles of the state feedback."""
TASK3_POLES = (-1.25 + 5j, -1.25 - 5j, -4.5396, -4.5396, -2.9748)
"""Task 3 (b): the same with a double pole at -4.5396, for the integral-augmented loop."""
PRINTED_K = (-584.078, -236.387, -182.829, -84.5261)
"""Task 2 (b), the printed k1..k4, in its order (theta, theta_dot, x, x_dot)."""
UNCHECKED = (
    (
        "section 2.1.1",
        "Obviously, these equations are non-linear time-varying.",
        "an observation, not a number: (2.6)-(2.7) are non-linear but time-invariant (no explicit t in them)",
    ),
    (
        "section 2.3.1",
        "In a matrix equation such as (2.20), for the system to be stable the matrix [sI-(A-BK)] must have eigen "
        "values with negative real parts.",
        "a slip in words with nothing to compute: it is A − BK whose eigenvalues must have negative real parts (the "
        "roots of (2.21)); the loops' poles are doc002.K and doc002.printed_K_poles",
    ),
    (
        "section 2.3.3",
        "With the error vector defined as, e(t) = (ẋ_e(t); ξ_e(t))",
        "a slip in a symbol: (2.34) follows from (2.33) only with e = (x_e; ξ_e), the states, not their "
        "derivatives; the design the text means is doc002.K_integral, whose poles are the requested ones",
    ),
    (
        "section 2.3.1",
        "although possible, mounting sensors to measure the cart velocity and the pendulum velocity is an over kill",
        "a judgement of cost; what two encoders and an estimator leave is doc002.task2.encoders.theta_rms_deg",
    ),
)
"""Its sentences that no claim checks: (where, the sentence, why)."""

ENCODER_COUNTS = {"x": 10000.0, "theta": 4096.0}
"""Section 2.3.1's encoders as the package states them (the document gives none): the cart's at 10000 counts/m
(0.1 mm), the pendulum's at 4096 counts/rev."""
RIG_PERIOD = 1e-3
"""The law's and the observer's sample period with the encoders, s (1 kHz)."""

_TASK2_B = (
    "(b). Design a state feedback controller that will place the closed loop poles at −1.25 ± j5.0, −4.5396 and "
    "−2.9748. k1 = −584.078, k2 = −236.387, k3 = −182.829, k4 = −84.5261"
)
QUOTES = {
    "section 2.3.1": "Even in this pendulum case it is possible for us to put encoders to measure the cart position "
    "and the pendulum position, however, although possible, mounting sensors to measure the cart velocity and the "
    "pendulum velocity is an over kill. In such situations we will assume that a state estimator can be designed so "
    "that all states can be estimates and hence can be fed back.",
    "Task 2 (b), eq (2.18)": _TASK2_B,
    "Task 2 (b)": _TASK2_B,
    "eq (2.26)": "Therefore, the value that must be fed into the summing point is, K x_f + u_f and x_f and u_f are "
    "found from, (2.26)",
    "Task 3 (b), eqs (2.34)-(2.38)": "(b). Design a state feedback controller that will place the closed loop poles "
    "at −1.25 ± j5.0, double pole at −4.5396 and a single pole at −2.9748.",
    "Task 2 (c)": "(c). Implement the controller and plot the response of θ for a desired value of 0 degrees. Assume "
    "an initial condition of 2 degrees for the pendulum and x=0 for the cart with all velocities zero. Also plot "
    "the response of cart position.",
    "Task 3 (c)": "(c). Implement the controller and plot the response of θ for a desired value of 0 degrees and a "
    "cart position of 1.0 m. Assume an initial condition of 2 degrees for the pendulum and x=0 for the cart with "
    "all velocities zero. Also plot the response of the cart.",
    "section 2.3.2": "This approach re-scales the input to the summing point to suit the set point. However this "
    "approach cannot cater for disturbances acting on the cart position. The following approach gives better "
    "disturbance rejection.",
    "eq (2.22)": "Let us substitute the numerical values to the state equation so we obtain, ẋ = (0 1 0 0; 20.601 "
    "0 0 0; 0 0 0 1; −0.4905 0 0 0) x + (0; −1; 0; 0.5) u (2.22)",
    "section 2.3.3 (state feedback kept)": "Our approach is to keep the state feedback as it was and then to "
    "implement integral control to eliminate the steady state error in the cart position.",
    "section 2.3.3 (built-in integrator)": "Obviously for errors to be zero we need to incorporate an integrator for "
    "systems that do not have built-in integrators. In the case of the inverted pendulum system, there is no "
    "built-in integrator and hence we need to incorporate an integrator.",
    "eq (2.10)": "Taking moments about the pivot point for the pendulum gives, m {d²/dt² (x + l sin θ)} l cos θ − "
    "{d²/dt² (l cos θ)} l sin θ = m g l sin θ (2.10). When (2.9) and (2.10) are simplified, we obtain (2.6) and "
    "(2.7), respectively.",
    "Figure 2.2, Task 1 (e)": "Figure 2.2: PI controller for pendulum angle only … (e). Design a PI controller "
    "using root-locus and repeat the plots mentioned in item (d) above.",
    "section 2.2": "Note that (2.12) has no x in it. Therefore, we can design a controller that will give stable θ "
    "response. This may or may not give the desired response of x.",
    "section 2.1": "Note that the pendulum is not expected to deviate very much from zero and the pendulum "
    "velocities can also be considered small. Then the two equations can be simplified to give, (2.8)",
    "Task 1 (c)-(d)": "(c). Design a controller that will give stable θ response. (d). Plot the response of θ for "
    "a desired value of 0 degrees. Assume an initial condition of 2 degrees for the pendulum and x=0 for the cart "
    "with all velocities zero.",
}
"""Its own words at each place a claim cites (``reproduce.Context.claimer``), maths typeset."""
