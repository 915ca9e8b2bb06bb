"""Every input of every ``invpend`` command, declared once: its value, unit, range and what it needs or excludes.

The table (:data:`OPTIONS`) is data; which command takes which option is invpend_mj.inputs.commands, the checks made
from both at the boundary invpend_mj.inputs.checks. The argument parsers (invpend_mj.app.arguments), ``--help`` and
docs/cli.md's options section are generated from them. Imports only the standard library.
"""

from __future__ import annotations

from invpend_mj.inputs.option import Option

CLUSTER_PER_CPU = 4
"""``--cluster local:N``: at most this many worker processes per CPU of this machine (os.cpu_count())."""


LARGEST = 1e12
"""Largest size of a push, a step of the reference, a noise or process std, an LQR weight or a count resolution, in
its SI unit: keeps every force and sample finite (1e308 over a 10 ms push is an infinite force; a count of 1e-308
makes reading / count infinite); real rigs are many orders below."""


SMALLEST = 1e-12
"""Smallest non-zero noise std or ``--process-std-N``, in its SI unit: its square stays a normal float (1e-300
squares to 0, a perfect sensor or no process noise at all); real rigs are many orders above."""


MOST_FORCE_STD_N = 1e6
"""Largest ``--process-std-N``, N: a force disturbance no rig has; past it the Kalman filter's process to
measurement noise ratio (1e12 N^2 over a 1 mm sensor's 1e-6 m^2) leaves its Riccati equation unsolvable."""


LONGEST_S = 1e6
"""Longest run or delay, s (11.6 days): a delay or period beyond it is no rig's."""


MIN_TIMESTEP = 1e-9
"""Smallest physics timestep, s, of ``--dt-s`` and of a model's file (model.mjcf_policy): a run of a second is
then 1e9 steps, and a nanosecond resolves any of these plants a million times over."""


FINER = 4
"""A run's error estimate (``--error-estimate``) reruns it at h / FINER (analysis.convergence)."""


CONTROLLERS = (
    "pd-aircraft",
    "three-state",
    "pole-placement",
    "pole-placement-integral",
    "root-locus-pd",
    "root-locus-pid",
    "lqr",
)
"""The designs (controllers.DESIGNS, in its order; tests/test_inputs.py checks they are the same)."""


IDENTIFIED = ("M_kg", "m_kg", "l_m", "b_Nspm", "servo_omega_radps")
"""``identify --fit``'s names (analysis.identify.NAMES, sweep grid's cart-pendulum names, and the aircraft's nozzle
servo, analysis.identify_servo.NAME; tested equal)."""
ROA_CASES = ("force_unbounded", "no_limits", "position_limit", "position_rate_limit", "nozzle_dynamics")
"""``sweep roa --limits``'s cases (roa.CASES; tested equal)."""


def _o(flag: str, help: str, **kw) -> Option:
    return Option(flag, help, **kw)


MEASURE = ("measure",)


TIME = dict(kind="number", unit="s")


OPTIONS: dict[str, Option] = {
    o.dest: o
    for o in (
        _o("model", "bundled model name (invpend models) or path to an MJCF file", kind="path"),
        _o("log", "MCAP log of invpend run --mcap (or the .part of a killed run)", kind="path"),
        _o("--controller", "the design", kind="choice", choices=CONTROLLERS, required=True, metavar="NAME"),
        _o("--slider", "name of the cart's slide joint (default: the only one)", metavar="J"),
        _o("--hinge", "name of the pendulum's hinge joint (default: the only one under the slide)", metavar="J"),
        # design options (options.TAKEN_BY says which design takes which)
        _o(
            "--poles",
            "pole-placement poles, comma-separated, e.g. -1.25+5j,-1.25-5j,-4.5396,-2.9748",
            kind="poles",
            unit="1/s",
            metavar="POLES",
        ),
        _o("--reference-scaling", "pole-placement: scale r by eq (2.26) for a cart set point", kind="switch"),
        _o(
            "--omega-z",
            "pd-aircraft: desired natural frequency (default 2)",
            kind="number",
            unit="rad/s",
            low=0,
            high=1e6,
            open_low=True,
        ),
        _o("--z", "three-state: real pole -z (default 5)", kind="number", unit="1/s", low=0, high=1e6, open_low=True),
        _o(
            "--omega-n",
            "three-state / root-locus: natural frequency",
            kind="number",
            unit="rad/s",
            low=0,
            high=1e6,
            open_low=True,
        ),
        _o("--xi", "three-state: damping ratio (default 0.6)", kind="number", low=0, high=1e6, open_low=True),
        _o(
            "--q",
            "lqr state weights; a state not named keeps its default (1 on x, 10 on an angle, 0.1 on a rate)",
            kind="pairs",
            unit="per SI unit^2",
            low=0,
            high=LARGEST,
            metavar="STATE=W,...",
        ),
        _o(
            "--r",
            "lqr input weight (default 0.01); past its range the Riccati equation has no reliable solution for the "
            "state weights' order",
            kind="number",
            unit="1/N^2",
            low=1e-9,
            high=1e6,
        ),
        # the run
        _o(
            "--theta0-deg",
            "initial angle (a chain's: its first link's)",
            kind="number",
            unit="deg",
            default=0.0,
            low=-180,
            high=180,
            open_low=True,
            open_high=True,
        ),
        _o("--theta-dot0-degps", "initial rate", kind="number", unit="deg/s", default=0.0, low=-36000, high=36000),
        _o(
            "--x0-m",
            "initial cart position (inside the slide's range)",
            kind="number",
            unit="m",
            default=0.0,
            low=-1e6,
            high=1e6,
        ),
        _o(
            "--setpoint-m",
            "step of the cart set point at t = 0 (laws with a cart set point)",
            kind="number",
            unit="m",
            low=-1e6,
            high=1e6,
            excludes=("step_N",),
        ),
        _o(
            "--step-N",
            "step of the reference at t = 0: the force U for pd-aircraft, r in the law's own unit for "
            "three-state and the root-locus laws (doc 001's 1/s^2, a PD's rad)",
            kind="number",
            unit="N",
            low=-LARGEST,
            high=LARGEST,
        ),
        _o("--duration-s", "simulated time", **TIME, default=10.0, low=0, high=LONGEST_S, open_low=True),
        _o("--dt-s", "physics timestep (default: the model's)", **TIME, low=MIN_TIMESTEP, high=1.0),
        _o(
            "--control-period-s",
            "law sampling period, whole physics steps (default one step)",
            **TIME,
            low=0,
            high=LONGEST_S,
            open_low=True,
            below="duration_s",
        ),
        _o(
            "--disturbance",
            "a push: impulse (N s) or step (N) on cart or pendulum at TIME s; repeatable",
            repeat=True,
            metavar="KIND:TARGET:SIZE:TIME",
        ),
        _o(
            "--noise",
            "measurement noise std per state, SI units",
            kind="pairs",
            unit="SI",
            low=0,
            high=LARGEST,
            least=SMALLEST,
            metavar="STATE=STD,...",
        ),
        _o("--seed", "noise seed", kind="int", default=0, low=0, high=2**63 - 1, needs=("noise",)),
        _o("--nozzle", "aircraft nozzle: servo or ideal", kind="choice", choices=("servo", "ideal"), default="servo"),
        _o(
            "--limits",
            "aircraft nozzle limits (position_rate: +-20 deg, 60 deg/s; none: the nozzle angle unbounded; "
            "force: the lateral force applied directly, unbounded)",
            kind="choice",
            choices=("position_rate", "position", "none", "force"),
            default="position_rate",
        ),
        _o(
            "--rate-limiter",
            "aircraft nozzle rate limit: MuJoCo's native pid element or the mujoco.pid plugin (docs/models.md)",
            kind="choice",
            choices=("native", "plugin"),
            default="native",
        ),
        _o(
            "--actuation-delay-s",
            "the force reaches the cart this much after the law commands it, whole physics steps",
            **TIME,
            default=0.0,
            low=0,
            high=LONGEST_S,
            below="duration_s",
        ),
        # what the rig measures and the estimator (invpend_mj.sim.observer)
        _o("--measure", "measured states, e.g. x,theta: the law is fed an estimate", metavar="STATES"),
        _o(
            "--observer",
            "the estimator (default luenberger; none: the law reads the measurements)",
            kind="choice",
            choices=("luenberger", "kalman", "none"),
            needs=MEASURE,
        ),
        _o(
            "--observer-poles",
            "luenberger poles (default 3 x the law's closed-loop poles)",
            kind="poles",
            unit="1/s",
            metavar="POLES",
            needs=MEASURE,
        ),
        _o(
            "--counts",
            "quantisation: counts per revolution (angles) or per SI unit",
            kind="pairs",
            low=1,
            high=LARGEST,
            metavar="STATE=N,...",
            needs=MEASURE,
        ),
        _o(
            "--measure-delay-s",
            "measurement delay, whole physics steps",
            **TIME,
            default=0.0,
            low=0,
            high=LONGEST_S,
            below="duration_s",
            needs=MEASURE,
        ),
        _o(
            "--process-std-N",
            "kalman: std of the force disturbance it assumes (default: the law's force for 0.1 deg); its ratio to "
            "the measurement noise must leave the filter's Riccati equation solvable",
            kind="number",
            unit="N",
            low=SMALLEST,
            high=MOST_FORCE_STD_N,
            needs=MEASURE,
        ),
        _o(
            "--observer-start",
            "where the estimate starts: the first measurement, the rest 0, or the true state",
            kind="choice",
            choices=("measured", "true"),
            default="measured",
            needs=MEASURE,
        ),
        # videos
        _o("--camera", "model camera (follow: the model's, else one tracking the cart)", default="follow"),
        _o("--width", "frame width (rounded up to even)", kind="int", unit="pixels", default=640, low=16, high=8192),
        _o("--height", "frame height (rounded up to even)", kind="int", unit="pixels", default=480, low=16, high=8192),
        _o("--fps", "video frames per second", kind="number", unit="1/s", default=30.0, low=1, high=240),
        _o(
            "--speed",
            "simulated seconds per video second (at least one frame, at most one frame a physics step)",
            kind="number",
            default=1.0,
            low=0,
            high=LONGEST_S,
            open_low=True,
        ),
        _o(
            "--quality",
            "fast (no shadows, reflections, multisampling) or high (MuJoCo's full effects)",
            kind="choice",
            choices=("fast", "high"),
            default="fast",
        ),
        # sweeps
        _o("--resolution-deg", "resolution along theta0", kind="number", unit="deg", default=0.01, low=1e-6, high=10.0),
        _o("--map", "also classify an N x N (theta0, theta_dot0) grid", kind="int", low=2, high=1001, metavar="N"),
        _o(
            "--map-case",
            "case of the map (default position_rate_limit)",
            kind="choice",
            choices=(*ROA_CASES, "force_limit"),
            needs=("map",),
        ),
        _o(
            "--exhaustive",
            "every run to the end and every point of the map (default: runs end at their certified "
            "decisions, the map refines only where the answer changes; the same answers)",
            kind="switch",
        ),
        _o("--error-estimate", "also rerun at finer steps and report the discretisation error", kind="switch"),
        _o(
            "--cluster",
            f"run on a Dask LocalCluster of N single-threaded workers, 1 <= N <= {CLUSTER_PER_CPU} "
            "x this machine's CPUs",
            metavar="local:N",
            excludes=("scheduler",),
        ),
        _o("--scheduler", "run on the Dask cluster of this scheduler (tcp://HOST:PORT)", metavar="ADDRESS"),
        _o(
            "--vary",
            "a varied name and its values: LO:HI:N evenly spaced, or V1,V2,... (poles: sets separated by "
            "';'); repeatable; the names: initial states (theta0_deg, theta_dot0_degps, x0_m), the model's "
            "parameters (M_kg, m_kg, l_m, b_Nspm; the aircraft's thrust_N, nozzle_limit_deg, nozzle_rate_degps, "
            "servo_omega_radps), the law's design options (omega_z, r, q_theta, poles, ...), seed (with --noise); "
            "each value in the range of the option of its name",
            repeat=True,
            required=True,
            metavar="NAME=LO:HI:N",
        ),
        _o(
            "--fit",
            "parameters to identify, comma-separated, each once (the others kept at the model's values; default "
            "M_kg,m_kg,l_m,b_Nspm for a cart, servo_omega_radps for the aircraft)",
            kind="list",
            choices=IDENTIFIED,
            metavar="NAMES",
        ),
        _o("--resume", "finish an interrupted sweep from its checkpoint (OUT.checkpoint)", kind="switch"),
        # outputs and the rest
        _o(
            "--plant",
            "design model: the document's analytic one or the MJCF's linearisation",
            kind="choice",
            choices=("analytic", "mujoco"),
            default="analytic",
        ),
        _o("--json", "write the result as JSON (- for standard output)", kind="path", metavar="FILE"),
        _o("--png", "write the figure as PNG", kind="path", metavar="FILE"),
        _o("--mcap", "write the run's MCAP log", kind="path", metavar="FILE"),
        _o("--mp4", "render the run to an MP4 video", kind="path", metavar="FILE"),
        _o("--out", "report folder", kind="path", metavar="DIR", default="invpend-report"),
        _o("--no-video", "skip the MP4 videos", kind="switch"),
        _o("--only", "reproduce one document", kind="choice", choices=("000", "001", "002")),
        _o("--quiet", "no progress", kind="switch"),
    )
}
"""Every option, by its parsed name."""
