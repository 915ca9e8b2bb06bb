"""Every input of every ``invpend`` command, declared once: its value, unit, range and what it needs or excludes.

The table (:data:`OPTIONS`, and :data:`COMMANDS` for which command takes which, with its own default or help
where it has one) is data. From it come the argument parsers (invpend_mj.arguments), ``--help`` and docs/cli.md's
options section (:func:`markdown`; tests/test_docs.py checks the file holds it). :func:`check` refuses, before
anything is loaded, run or written, a value that is not finite or not in its range, an option that needs another
not given (it would be ignored), two options that exclude each other, a repeated entry of a list; then fills in
the defaults. :func:`check_on_plant` does what needs the model (a time that is whole physics steps, an initial
state inside the joints' ranges, a video that has frames), once it is loaded and still before anything runs.
``sweep grid --vary`` values go through the same :func:`check_value`, so ``run`` and ``sweep grid`` accept and
refuse the same values.

This module imports only the standard library: ``invpend --help`` and an argument error load nothing else.
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass, replace

from .errors import InputError

CLUSTER_PER_CPU = 4
"""``--cluster local:N``: at most this many worker processes per CPU of this machine (os.cpu_count())."""
LARGEST = 1e12
"""Largest size of a push, a step of the reference, a noise or process std, an LQR weight or a count resolution, in
its SI unit: keeps every force and sample finite (1e308 over a 10 ms push is an infinite force; a count of 1e-308
makes reading / count infinite); real rigs are many orders below."""
SMALLEST = 1e-12
"""Smallest non-zero noise std or ``--process-std-N``, in its SI unit: its square stays a normal float (1e-300
squares to 0, a perfect sensor or no process noise at all); real rigs are many orders above."""
MOST_STEPS = 10**7
"""Most physics steps in one run (``--duration-s`` over the step; with ``--error-estimate``, its rerun at a quarter
of the step counted): a 1e-9 s step over 0.1 s is 1e8. Measured: 1e5 steps of doc 002's cart take 9.6 s
(``invpend run cartpole_katupitiya --controller lqr --duration-s 100``, 2 cores), so 1e7 about 16 minutes."""
MOST_FORCE_STD_N = 1e6
"""Largest ``--process-std-N``, N: a force disturbance no rig has; past it the Kalman filter's process to
measurement noise ratio (1e12 N^2 over a 1 mm sensor's 1e-6 m^2) leaves its Riccati equation unsolvable."""
LONGEST_S = 1e6
"""Longest run or delay, s (11.6 days): a delay or period beyond it is no rig's."""
MIN_TIMESTEP = 1e-9
"""Smallest physics timestep, s, of ``--dt-s`` and of a model's file (invpend_mj.mjcf_policy): a run of a second is
then 1e9 steps, and a nanosecond resolves any of these plants a million times over."""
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
"""``identify --fit``'s names (identify.NAMES, sweep grid's cart-pendulum names, and the aircraft's nozzle servo,
identify_servo.NAME; tested equal)."""
ROA_CASES = ("force_unbounded", "no_limits", "position_limit", "position_rate_limit", "nozzle_dynamics")
"""``sweep roa --limits``'s cases (roa.CASES; tested equal)."""


@dataclass(frozen=True)
class Option:
    """One option: its flag (``--measure-delay-s``; a positional's name, ``model``), what its value is, and its
    limits.

    ``kind``: "number" (a finite float), "int", "text", "pairs" (``NAME=NUMBER,...``, each number in the range),
    "list" (comma-separated, each from ``choices`` once), "poles" (comma-separated complex numbers), "choice",
    "switch" (no value), "path" (a file the command writes or reads). ``low`` / ``high``: the range, inclusive
    unless ``open_low`` / ``open_high``. ``below``: another option's value this one must stay under (a delay under
    the run's length). ``least``: a "pairs" value other than 0 must be at least this. ``needs``: options that
    must be given with it (else it would do nothing); ``excludes``: options it cannot be given with."""

    flag: str
    help: str
    kind: str = "text"
    unit: str = ""
    default: object = None
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    least: float | None = None
    below: str | None = None
    choices: tuple[str, ...] = ()
    metavar: str | None = None
    needs: tuple[str, ...] = ()
    excludes: tuple[str, ...] = ()
    repeat: bool = False
    required: bool = False

    @property
    def dest(self) -> str:
        """The parsed option's name: ``--measure-delay-s`` -> ``measure_delay_s``."""
        return self.flag.lstrip("-").replace("-", "_")

    @property
    def positional(self) -> bool:
        return not self.flag.startswith("--")

    def range_text(self) -> str:
        """The range in words: ``> 0``, ``0 to 1e+12``, ``>= 0, < --duration-s``."""
        parts = []
        if self.least is not None:
            parts.append(f"0, or {self.least:g} to {self.high:g}")
        elif self.low is not None and self.high is not None:
            parts.append(
                f"{self.low:g} to {self.high:g}"
                if not (self.open_low or self.open_high)
                else f"{'>' if self.open_low else '>='} {self.low:g} and {'<' if self.open_high else '<='} "
                f"{self.high:g}"
            )
        elif self.low is not None:
            parts.append(f"{'>' if self.open_low else '>='} {self.low:g}")
        elif self.high is not None:
            parts.append(f"{'<' if self.open_high else '<='} {self.high:g}")
        if self.below:
            parts.append(f"< --{self.below.replace('_', '-')}")
        return ", ".join(parts)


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
        # what the rig measures and the estimator (invpend_mj.observer)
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

DESIGN = ("poles", "reference_scaling", "omega_z", "z", "omega_n", "xi", "q", "r")
SWEPT_DESIGN = tuple(d for d in DESIGN if d != "reference_scaling")
"""The design options of the sweeps: no set point there for ``--reference-scaling`` to scale."""
PICK = ("slider", "hinge")
ESTIMATOR = ("measure", "observer", "observer_poles", "counts", "measure_delay_s", "process_std_N", "observer_start")
VIDEO = ("camera", "width", "height", "fps", "speed", "quality")
AIRCRAFT = ("nozzle", "limits")
BACKEND = ("cluster", "scheduler")


@dataclass(frozen=True)
class Command:
    """A command: its help and its options (names of OPTIONS, or an Option of its own where it differs)."""

    help: str
    options: tuple[str | Option, ...]


def _own(name: str, **changes) -> Option:
    """Return OPTIONS[name] as one command has it (its own default, help or range)."""
    return replace(OPTIONS[name], **changes)


MODEL = ("model", *PICK)
COMMANDS: dict[str, Command] = {
    "models": Command("list the bundled models, one line each", ()),
    "validate": Command("parameters and analytic vs MuJoCo linearisation of a model", (*MODEL, "json")),
    "design": Command(
        "gains of a document's design on a model, with its closed-loop poles",
        (
            *MODEL,
            "controller",
            "plant",
            *DESIGN,
            _own("theta0_deg", default=2.0, help="initial angle for the force check"),
            *ESTIMATOR[:4],
            _own("measure_delay_s", below=None),
            *ESTIMATOR[5:],
            _own("noise", help="with --measure: the sensors' noise std, SI units", needs=MEASURE),
            _own("control_period_s", help="law sampling period (the observer's; default one step)", below=None),
            "json",
            _own("png", help="root-locus designs: write the root locus PNG"),
        ),
    ),
    "run": Command(
        "one headless closed-loop run on MuJoCo and its summary",
        (
            *MODEL,
            "controller",
            *(_own(d, needs=("setpoint_m",)) if d == "reference_scaling" else d for d in DESIGN),
            "theta0_deg",
            "x0_m",
            "setpoint_m",
            "step_N",
            "duration_s",
            "dt_s",
            "control_period_s",
            "disturbance",
            "noise",
            "seed",
            *AIRCRAFT,
            *ESTIMATOR,
            "actuation_delay_s",
            "rate_limiter",
            "mcap",
            "json",
            "mp4",
            _own(
                "error_estimate",
                help="also run at a quarter of the step and report theta's discretisation error (error_est_theta_rad)",
            ),
            *(_own(v, needs=("mp4",)) for v in VIDEO),
            "quiet",
        ),
    ),
    "render": Command(
        "MP4 video of a recorded run (an MCAP log)",
        ("log", _own("mp4", help="output video", required=True), *VIDEO, "quiet"),
    ),
    "identify": Command(
        "a cart-pendulum's physical parameters fitted to a record, with their uncertainty",
        (
            _own(
                "log",
                help="the record: an MCAP log of invpend run --mcap, or a CSV with columns t_s, x_m, "
                "theta_rad, force_N (SI units)",
            ),
            _own(
                "model",
                flag="--model",
                required=True,
                metavar="MODEL",
                help="the structure and starting values: a bundled model name (invpend models) or an MJCF path",
            ),
            "fit",
            "json",
            _own("png", help="write the figure (recorded, fitted, starting model; residuals; parameters) as PNG"),
        ),
    ),
    "reproduce": Command(
        "every document's numbers, tables and figures, checked on MuJoCo", ("out", "no_video", "only", "quiet")
    ),
    "sweep roa": Command(
        "region of attraction along theta0 (and a (theta0, theta_dot0) map)",
        (
            *MODEL,
            "controller",
            *SWEPT_DESIGN,
            _own(
                "limits",
                kind="list",
                default=None,
                choices=ROA_CASES,
                help="aircraft: cases, comma-separated, each once (default all)",
                metavar="CASES",
            ),
            "rate_limiter",
            "resolution_deg",
            _own("duration_s", default=20.0, low=1.0, help="run length (the criterion is its last 1 s)"),
            "map",
            "map_case",
            "exhaustive",
            _own(
                "error_estimate",
                help="also search at half and a quarter of the step and report each region's "
                "discretisation error (roa_error_est_deg) and its h -> 0 value (roa_converged_deg)",
            ),
            *BACKEND,
            "json",
            "png",
            "quiet",
        ),
    ),
    "sweep grid": Command(
        "a closed-loop run at every combination of varied names, as a Parquet table",
        (
            *MODEL,
            "controller",
            *SWEPT_DESIGN,
            "vary",
            "theta0_deg",
            "theta_dot0_degps",
            "x0_m",
            "duration_s",
            "noise",
            "seed",
            *AIRCRAFT,
            *ESTIMATOR,
            *BACKEND,
            "resume",
            _own("out", help="the table, Parquet (e.g. sweep.parquet)", default=None, required=True, metavar="FILE"),
            _own("png", help="plot it as PNG (one or two varied names)"),
            "quiet",
        ),
    ),
}
"""Every command and the options it takes, in the order ``--help`` lists them."""


def options_of(command: str) -> tuple[Option, ...]:
    """Return the options of ``command``, as it has them."""
    return tuple(o if isinstance(o, Option) else OPTIONS[o] for o in COMMANDS[command].options)


def _shown(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def help_text(o: Option) -> str:
    """Return an option's ``--help`` line: what it is, its unit, range, default and what it needs or excludes."""
    facts = [f for f in (o.unit if o.unit not in ("", "SI") else "", o.range_text()) if f]
    if o.choices and o.kind in ("choice", "list"):
        facts.append("one of " + ", ".join(o.choices) if o.kind == "choice" else "each of " + ", ".join(o.choices))
    if o.default is not None:
        facts.append(f"default {_shown(o.default)}")
    facts += [f"needs {', '.join('--' + n.replace('_', '-') for n in o.needs)}"] if o.needs else []
    facts += [f"not with {', '.join('--' + n.replace('_', '-') for n in o.excludes)}"] if o.excludes else []
    return f"{o.help} [{'; '.join(facts)}]" if facts else o.help


def check_value(o: Option, value, *, name: str | None = None) -> None:
    """Raise InputError unless ``value`` (a number, or text) is in the range of ``o`` (``name``: what to call it in
    the message, default the flag)."""
    shown = name or o.flag
    if o.kind in ("number", "int"):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or not _inside(o, value):
            raise InputError(f"{shown} {_shown(value)}: expected a finite {_describe(o)}")
        return
    if o.kind == "pairs":
        for entry, number in _pairs(shown, str(value)).items():
            if not _inside(o, number) or (o.least is not None and number != 0 and abs(number) < o.least):
                raise InputError(f"{shown} {value}: {entry}={number:g}; expected each value {o.range_text()}")
    elif o.kind == "list":
        items = [v.strip() for v in str(value).split(",")]
        unknown = [v for v in items if v not in o.choices]
        if unknown:
            raise InputError(f"{shown} {value}: unknown {unknown[0]!r}; expected some of {', '.join(o.choices)}")
        twice = [v for v in items if items.count(v) > 1]
        if twice:
            raise InputError(f"{shown} {value}: {twice[0]} is given twice; expected each once")
    elif o.kind == "poles":
        poles_of(shown, str(value))
    elif o.kind == "path" and (value == "" or (value == "-" and o.flag != "--json" and not o.positional)):
        raise InputError(
            f"{shown} {value!r}: expected a file name" + (" (- is standard output only for --json)" if value else "")
        )


def _describe(o: Option) -> str:
    what = "whole number" if o.kind == "int" else "number"
    unit = f" of {o.unit}" if o.unit not in ("", "SI") else ""
    return f"{what}{unit}, {o.range_text().replace(', <', ' and <')}"


def _inside(o: Option, v: float) -> bool:
    lo_ok = o.low is None or (v > o.low if o.open_low else v >= o.low)
    hi_ok = o.high is None or (v < o.high if o.open_high else v <= o.high)
    return lo_ok and hi_ok


def _pairs(flag: str, text: str) -> dict[str, float]:
    """Parse ``NAME=NUMBER,...``: each name once, each number finite."""
    out: dict[str, float] = {}
    for item in text.split(","):
        name, eq, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        name = name.strip()
        if not eq or not name or not math.isfinite(number):
            raise InputError(f"{flag} {text}: expected NAME=VALUE pairs with finite values, like theta=0.001,x=1")
        if name in out:
            raise InputError(f"{flag} {text}: {name} is given twice")
        out[name] = number
    return out


def pairs(flag: str, text: str) -> dict[str, float]:
    """Return ``NAME=NUMBER,...`` given to ``flag`` (an option of the table) as a dict, checked."""
    check_value(OPTIONS[flag.lstrip("-").replace("-", "_")], text, name=flag)
    return _pairs(flag, text)


def poles_of(flag: str, text: str) -> list[complex]:
    """Parse comma-separated poles (``-1.25+5j``): finite, distinct, a complex one with its conjugate."""
    try:
        poles = [complex(p.strip().replace("i", "j")) for p in text.split(",")]
    except ValueError:
        raise InputError(f"{flag} {text}: expected comma-separated numbers, like -1.25+5j,-1.25-5j,-4,-3") from None
    for p in poles:
        if not (math.isfinite(p.real) and math.isfinite(p.imag)):
            raise InputError(f"{flag} {text}: {p}: expected finite poles")
        if abs(p) > LARGEST:
            raise InputError(f"{flag} {text}: {p}: expected |pole| <= {LARGEST:g} 1/s")
        if p.imag != 0 and poles.count(p.conjugate()) != poles.count(p):
            raise InputError(f"{flag} {text}: {p} comes without its conjugate {p.conjugate()}")
    if len(set(poles)) < len(poles):
        raise InputError(f"{flag} {text}: a pole is repeated; expected distinct poles")
    return poles


def check(command: str, args: argparse.Namespace) -> None:
    """Refuse what ``args`` (as parsed for ``command``, an option not given None) gives out of range, an option
    without one it needs, or with one it excludes; then set each option not given to its default."""
    table = options_of(command)
    given = {o.dest for o in table if _given(getattr(args, o.dest, None))}
    args.given_options = frozenset(given)  # before the defaults fill in: an option given is told from its default
    for o in table:
        if o.dest not in given:
            continue
        value = getattr(args, o.dest)
        for v in value if o.repeat else [value]:
            check_value(o, v)
        missing = [n for n in o.needs if n not in given]
        if missing:
            need = OPTIONS[missing[0]].flag
            raise InputError(
                f"{o.flag}: needs {need} (without it {o.flag} would do nothing); give {need} or leave out {o.flag}"
            )
        clash = [n for n in o.excludes if n in given]
        if clash:
            raise InputError(f"{o.flag} and {OPTIONS[clash[0]].flag}: give one of them")
    for o in table:
        if o.dest not in given and not o.positional:
            setattr(args, o.dest, o.default if not o.repeat else [])
    for o in table:
        limit = getattr(args, o.below, None) if o.below else None
        if o.below and o.dest in given and limit is not None and getattr(args, o.dest) >= limit:
            raise InputError(
                f"{o.flag} {_shown(getattr(args, o.dest))}: expected less than the run's length "
                f"({OPTIONS[o.below].flag} {_shown(limit)})"
            )
    if "cluster" in given:
        check_cluster(args.cluster)


def _given(value: object) -> bool:
    """Whether a parsed option was given: not None, not an unset switch, not an empty list (0 is given)."""
    return value is not None and value is not False and value != []


def check_cluster(text: str) -> int:
    """Return N of ``--cluster local:N``, or refuse it: at least 1, at most CLUSTER_PER_CPU per CPU."""
    most = CLUSTER_PER_CPU * (os.cpu_count() or 1)
    kind, _, count = text.partition(":")
    if kind != "local" or not count.isdigit() or not 1 <= int(count) <= most:
        raise InputError(
            f"--cluster {text}: expected local:N with 1 <= N <= {most} worker processes ({CLUSTER_PER_CPU} per CPU "
            f"of this machine's {os.cpu_count() or 1})"
        )
    return int(count)


def whole_steps(flag: str, value: float, h: float) -> int:
    """Return how many physics steps of ``h`` s ``value`` s is, or refuse a value that is not whole steps."""
    steps = value / h
    if abs(steps - round(steps)) >= 1e-9 * max(1.0, steps) or (value != 0 and round(steps) == 0):
        raise InputError(f"{flag} {value:g}: expected a whole number of {h:g} s steps (the physics step): 0, 1, 2, ...")
    return round(steps)


def check_on_plant(
    args: argparse.Namespace, *, h: float, x_range: tuple[float, float], fall_limit_deg: float, duration: float
) -> None:
    """Refuse what needs the model to decide, before anything runs: a delay that is not whole physics steps of
    ``h`` s, an initial state or set point outside the joints' ranges (the slide's ``x_range``, m; an angle at or
    past ``fall_limit_deg``, where a run counts as fallen), a video of no frame or of more frames than physics
    steps (a run of ``duration`` s), a run of more than MOST_STEPS physics steps."""
    check_steps(
        h,
        duration,
        dt_given=getattr(args, "dt_s", None) is not None,
        finer=bool(getattr(args, "error_estimate", False)),
    )
    for name in ("measure_delay_s", "actuation_delay_s"):
        if getattr(args, name, None):
            whole_steps(OPTIONS[name].flag, getattr(args, name), h)
    for name in ("x0_m", "setpoint_m", "theta0_deg"):
        value = getattr(args, name, None)
        if value is not None:
            check_initial({name: (value,)}, x_range=x_range, fall_limit_deg=fall_limit_deg, flag=OPTIONS[name].flag)
    if getattr(args, "mp4", None):
        check_speed(args.speed, args.fps, h=h, duration=duration)


def check_steps(h: float, duration: float, *, dt_given: bool, finer: bool = False) -> None:
    """Refuse a run of ``duration`` s at ``h`` s steps (``dt_given``: ``h`` is ``--dt-s``, else the model's step)
    of more than MOST_STEPS physics steps, or, ``finer`` (``--error-estimate``), whose rerun at a quarter of the
    step is below MIN_TIMESTEP or over MOST_STEPS."""
    from .convergence import FINER

    step = f"--dt-s {h:g}" if dt_given else f"the model's timestep {h:g} s"
    if finer and h / FINER < MIN_TIMESTEP:
        raise InputError(
            f"--error-estimate: its rerun at a quarter of the step ({step}) would step {h / FINER:g} s; expected a "
            f"step of at least {FINER * MIN_TIMESTEP:g} s for it (its rerun's at least {MIN_TIMESTEP:g} s)"
        )
    n = duration / h * (1 + FINER if finer else 1)
    if n > MOST_STEPS:
        rerun = f" with --error-estimate's rerun at {h / FINER:g} s" if finer else ""
        raise InputError(
            f"--duration-s {duration:g} at {step} is {n:.3g} physics steps{rerun} in one run; expected at most "
            f"{MOST_STEPS:.0e}: a longer step or a shorter run"
        )


def check_initial(values: dict[str, tuple], *, x_range: tuple[float, float], fall_limit_deg: float, flag: str) -> None:
    """Refuse a cart position (``x0_m``, ``setpoint_m``) outside the slide's range ``x_range`` (m) or an angle
    (``theta0_deg``) at or past ``fall_limit_deg`` (the hinge's range less its margin and 1 deg); other names
    pass."""
    lo, hi = x_range
    for name, vs in values.items():
        for v in vs:
            if name in ("x0_m", "setpoint_m") and not lo < v < hi:
                raise InputError(f"{flag} {v:g}: expected inside the slide's range, {lo:g} < x < {hi:g} m")
            if name == "theta0_deg" and not abs(v) < fall_limit_deg:
                raise InputError(
                    f"{flag} {v:g}: expected |theta0| < {fall_limit_deg:g} deg (the hinge's range less its margin "
                    f"and 1 deg, where a run counts as fallen)"
                )


def check_speed(speed: float, fps: float, *, h: float, duration: float) -> None:
    """Refuse a ``--speed`` that gives no frame of a ``duration`` s run, or more frames than physics steps of
    ``h`` s (each frame at least one step on from the last)."""
    if speed < fps * h or duration * fps / speed < 1:
        raise InputError(
            f"--speed {speed:g}: expected {fps * h:g} (one frame a {h:g} s physics step at --fps {fps:g}) to "
            f"{duration * fps:g} (one frame of the {duration:g} s run)"
        )


def markdown() -> str:
    """Return docs/cli.md's options section: one table per command, from the table."""
    lines = [
        "## Every option",
        "",
        "Generated from invpend_mj/inputs.py (`python -m invpend_mj.inputs`); a value "
        "out of its range, an option without one it needs or with one it excludes is refused before anything "
        "runs (exit 2).",
        "",
    ]
    for name, command in COMMANDS.items():
        table = options_of(name)
        lines += [f"### invpend {name}", "", command.help + ".", ""]
        if not table:
            continue
        lines += ["| option | value | unit | range | default | needs / not with | meaning |", "|---" * 7 + "|"]
        for o in table:
            value = o.metavar or {"number": "X", "int": "N", "switch": "", "choice": "CHOICE"}.get(o.kind, "TEXT")
            span = o.range_text() or (("one of " if o.kind == "choice" else "each of ") + ", ".join(o.choices))
            relations = ["needs " + OPTIONS[n].flag for n in o.needs] + ["not " + OPTIONS[n].flag for n in o.excludes]
            default = "" if o.default is None else _shown(o.default)
            flag = o.flag.upper() if o.positional else o.flag
            cells = [
                f"`{flag}`",
                value,
                o.unit,
                span if o.choices or o.range_text() else "",
                default,
                ", ".join(relations),
                o.help,
            ]
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown(), end="")
