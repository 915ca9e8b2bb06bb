"""The command line's grammar: every ``invpend`` command, its options, their defaults and help (docs/cli.md),
and reading the parsed options (the design options given, the output files checked before anything runs).

Each command's parser sets ``command`` (``"run"``, ``"sweep roa"``, ...) for invpend_mj.cli to run.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path
from typing import NoReturn

from . import __version__, options
from .errors import InputError
from .files import STDOUT, check_distinct, check_not_inputs, check_writable


def number(text: str) -> float:
    """Return an option's number, or refuse one that is not finite (nan, inf) or not a number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text}: expected a finite number")
    return value


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2, and which takes a value
    that starts with a minus and a digit (``--poles -1,-2``, ``--poles -1+2j,...``) as a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")  # argparse's hook; no option starts so

    def error(self, message: str) -> NoReturn:  # argparse's hook
        raise InputError(f"{self.prog}: {message} (see --help)")


def _add_video_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--camera", default="follow", help="model camera (default follow: the model's, else one tracking the cart)"
    )
    p.add_argument("--width", type=int, default=640, help="frame width, pixels (default 640; rounded up to even)")
    p.add_argument("--height", type=int, default=480, help="frame height, pixels (default 480; rounded up to even)")
    p.add_argument("--fps", type=number, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--speed", type=number, default=1.0, help="simulated seconds per video second (default 1)")
    p.add_argument(
        "--quality",
        default="fast",
        choices=["fast", "high"],
        help="fast (default: no shadows, reflections, multisampling) or high (MuJoCo's full effects)",
    )


def _add_model_and_controller(p: argparse.ArgumentParser) -> None:
    from .controllers import DESIGNS

    p.add_argument("model", help="bundled model name or path to an MJCF file")
    p.add_argument(
        "--controller", required=True, choices=list(DESIGNS), metavar="NAME", help="one of: " + ", ".join(DESIGNS)
    )


def _add_design_options(p: argparse.ArgumentParser) -> None:
    """Add the design options shared by ``design`` and ``run``."""
    p.add_argument(
        "--poles", help="pole-placement poles, comma-separated (1/s), e.g. -1.25+5j,-1.25-5j,-4.5396,-2.9748"
    )
    p.add_argument(
        "--reference-scaling", action="store_true", help="pole-placement: scale r by eq (2.26) for a cart set point"
    )
    p.add_argument("--omega-z", type=number, help="pd-aircraft: desired natural frequency, rad/s (default 2)")
    p.add_argument("--z", type=number, help="three-state: real pole -z, 1/s (default 5)")
    p.add_argument("--omega-n", type=number, help="three-state / root-locus: natural frequency, rad/s")
    p.add_argument("--xi", type=number, help="three-state: damping ratio (default 0.6)")
    p.add_argument("--q", help="lqr state weights, e.g. x=1,theta=10,x_dot=0.1,theta_dot=0.1")
    p.add_argument("--r", type=number, help="lqr input weight, 1/N^2 (default 0.01)")


def _add_noise_and_aircraft(p: argparse.ArgumentParser, *, seed: str) -> None:
    """Add the options of a run's noise and of the aircraft's nozzle (``run``, ``sweep grid``)."""
    p.add_argument("--noise", metavar="STATE=STD,...", help="measurement noise std per state, SI units")
    p.add_argument("--seed", type=int, default=0, help=seed)
    p.add_argument(
        "--nozzle", default="servo", choices=["servo", "ideal"], help="aircraft nozzle: servo (default) or ideal"
    )
    p.add_argument(
        "--limits",
        default="position_rate",
        choices=["position_rate", "position", "none", "force"],
        help="aircraft nozzle limits (default position_rate: +-20 deg, 60 deg/s; none: the nozzle angle unbounded; "
        "force: the lateral force applied directly, unbounded)",
    )


def _add_estimator_options(p: argparse.ArgumentParser) -> None:
    """Add the options of what the rig measures and the estimator that feeds the law (invpend_mj.observer)."""
    p.add_argument("--measure", metavar="STATES", help="measured states, e.g. x,theta: the law is fed an estimate")
    p.add_argument(
        "--observer",
        choices=["luenberger", "kalman", "none"],
        help="the estimator with --measure (default luenberger; none: the law reads the measurements)",
    )
    p.add_argument(
        "--observer-poles", metavar="POLES", help="luenberger poles, 1/s (default 3 x the law's closed-loop poles)"
    )
    p.add_argument(
        "--counts", metavar="STATE=N,...", help="quantisation: counts per revolution (angles) or per SI unit"
    )
    p.add_argument(
        "--measure-delay-s", type=number, default=0.0, help="measurement delay, s, whole physics steps (default 0)"
    )
    p.add_argument(
        "--process-std-N", type=number, help="kalman: std of the force disturbance it assumes, N (default: 0.1 deg's)"
    )
    p.add_argument(
        "--observer-start",
        choices=["measured", "true"],
        default="measured",
        help="where the estimate starts: the first measurement, the rest 0 (default), or the true state",
    )


def _add_rate_limiter(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rate-limiter",
        default="native",
        choices=["native", "plugin"],
        help="aircraft nozzle rate limit: MuJoCo's native pid element (default) or the mujoco.pid "
        "plugin (docs/models.md says why native is the default)",
    )


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of every ``invpend`` command."""
    parser = Parser(prog="invpend", description="Inverted-pendulum documents as MuJoCo simulations.")
    parser.add_argument("--version", action="version", version=f"invpend-mj {__version__}")
    sub = parser.add_subparsers(dest="verb", required=True, parser_class=Parser)

    p = sub.add_parser("models", help="list the bundled models, one line each")
    p.set_defaults(command="models")

    p = sub.add_parser("validate", help="parameters and analytic vs MuJoCo linearisation of a model")
    p.add_argument("model", help="bundled model name (invpend models) or path to an MJCF file")
    p.add_argument("--slider", metavar="J", help="name of the cart's slide joint (default: the only one)")
    p.add_argument("--hinge", metavar="J", help="name of the pendulum's hinge joint (default: the only one)")
    p.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    p.set_defaults(command="validate")

    p = sub.add_parser("design", help="gains of a document's design on a model, with its closed-loop poles")
    _add_model_and_controller(p)
    p.add_argument(
        "--plant",
        default="analytic",
        choices=["analytic", "mujoco"],
        help="design model: the document's analytic one (default) or the MJCF's linearisation",
    )
    p.add_argument("--slider", metavar="J", help="the cart's slide joint")
    p.add_argument("--hinge", metavar="J", help="the pendulum's hinge joint")
    _add_design_options(p)
    p.add_argument("--theta0-deg", type=number, default=2.0, help="initial angle for the force check, deg (default 2)")
    _add_estimator_options(p)
    p.add_argument("--noise", metavar="STATE=STD,...", help="with --measure: the sensors' noise std, SI units")
    p.add_argument("--control-period-s", type=number, help="law sampling period, s (the observer's; default one step)")
    p.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    p.add_argument("--png", metavar="FILE", help="root-locus designs: write the root locus PNG")
    p.set_defaults(command="design")

    p = sub.add_parser("run", help="one headless closed-loop run on MuJoCo and its summary")
    _add_model_and_controller(p)
    _add_design_options(p)
    p.add_argument("--theta0-deg", type=number, default=0.0, help="initial angle, deg (default 0)")
    p.add_argument("--x0-m", type=number, default=0.0, help="initial cart position, m (default 0)")
    p.add_argument("--setpoint-m", type=number, help="step of the cart set point, m, at t = 0")
    p.add_argument(
        "--step-N",
        type=number,
        help="step of the reference at t = 0: the force U, N, for pd-aircraft; "
        "r in the law's own unit for the others (doc 001's 1/s^2, a PD's rad)",
    )
    p.add_argument("--duration-s", type=number, default=10.0, help="simulated time, s (default 10)")
    p.add_argument("--dt-s", type=number, help="physics timestep, s (default: the model's)")
    p.add_argument("--control-period-s", type=number, help="law sampling period, s, a multiple of the timestep")
    p.add_argument(
        "--disturbance",
        action="append",
        default=[],
        metavar="KIND:TARGET:SIZE:TIME",
        help="a push: impulse (N s) or step (N) on cart or pendulum at TIME s; repeatable",
    )
    _add_noise_and_aircraft(p, seed="noise seed, >= 0 (default 0)")
    _add_estimator_options(p)
    p.add_argument(
        "--actuation-delay-s",
        type=number,
        default=0.0,
        help="the force reaches the cart this much after the law commands it, s, whole physics steps (default 0)",
    )
    _add_rate_limiter(p)
    p.add_argument("--mcap", metavar="FILE", help="write the run's MCAP log")
    p.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    p.add_argument("--mp4", metavar="FILE", help="render the run to an MP4 video (from its record)")
    p.add_argument(
        "--error-estimate",
        action="store_true",
        help="also run at a quarter of the step and report theta's discretisation error (error_est_theta_rad)",
    )
    _add_video_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(command="run")

    p = sub.add_parser("render", help="MP4 video of a recorded run (an MCAP log)")
    p.add_argument("log", help="MCAP log of invpend run --mcap (or the .part of a killed run)")
    p.add_argument("--mp4", metavar="FILE", required=True, help="output video")
    _add_video_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(command="render")

    p = sub.add_parser("reproduce", help="every document's numbers, tables and figures, checked on MuJoCo")
    p.add_argument("--out", default="invpend-report", metavar="DIR", help="report folder (default ./invpend-report)")
    p.add_argument("--no-video", action="store_true", help="skip the MP4 videos")
    p.add_argument("--only", choices=["000", "001", "002"], help="reproduce one document")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(command="reproduce")

    p = sub.add_parser("sweep", help="batched runs on mujoco.batch")
    sweeps = p.add_subparsers(dest="sweep", required=True, parser_class=Parser)
    p = sweeps.add_parser("roa", help="region of attraction along theta0 (and a (theta0, theta_dot0) map)")
    _add_model_and_controller(p)
    _add_design_options(p)
    p.add_argument(
        "--limits",
        help="aircraft: comma-separated cases (default all: force_unbounded, no_limits, position_limit, "
        "position_rate_limit, nozzle_dynamics)",
    )
    _add_rate_limiter(p)
    p.add_argument("--resolution-deg", type=number, default=0.01, help="resolution along theta0, deg (default 0.01)")
    p.add_argument("--duration-s", type=number, default=20.0, help="run length, s (default 20)")
    p.add_argument("--map", type=int, metavar="N", help="also classify an N x N (theta0, theta_dot0) grid")
    p.add_argument("--map-case", help="case of the map (default position_rate_limit)")
    p.add_argument(
        "--exhaustive",
        action="store_true",
        help="every run to the end and every point of the map (default: runs end at their certified decisions, "
        "the map refines only where the answer changes; the same answers)",
    )
    p.add_argument(
        "--error-estimate",
        action="store_true",
        help="also search at half and a quarter of the step and report each region's discretisation error "
        "(roa_error_est_deg) and its h -> 0 value (roa_converged_deg)",
    )
    p.add_argument("--cluster", metavar="local:N", help="run on a Dask LocalCluster of N single-threaded workers")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this scheduler (tcp://HOST:PORT)")
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.add_argument("--png", metavar="FILE", help="plot the result as PNG")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(command="sweep roa")

    p = sweeps.add_parser("grid", help="a closed-loop run at every combination of varied names, as a Parquet table")
    _add_model_and_controller(p)
    _add_design_options(p)
    p.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="NAME=LO:HI:N",
        help="a varied name and its values: LO:HI:N evenly spaced, or V1,V2,... (poles: sets separated by ';'); "
        "repeatable; the names: initial states (theta0_deg, theta_dot0_degps, x0_m), the model's parameters "
        "(M_kg, m_kg, l_m, b_Nspm; the aircraft's thrust_N, nozzle_limit_deg, nozzle_rate_degps, "
        "servo_omega_radps), the law's design options (omega_z, r, q_theta, poles, ...), seed (with --noise)",
    )
    p.add_argument("--theta0-deg", type=number, default=0.0, help="initial angle where not varied, deg (default 0)")
    p.add_argument(
        "--theta-dot0-degps", type=number, default=0.0, help="initial rate where not varied, deg/s (default 0)"
    )
    p.add_argument("--x0-m", type=number, default=0.0, help="initial cart position where not varied, m (default 0)")
    p.add_argument("--duration-s", type=number, default=10.0, help="run length, s (default 10)")
    _add_noise_and_aircraft(p, seed="noise seed where not varied, >= 0 (default 0)")
    _add_estimator_options(p)
    p.add_argument("--cluster", metavar="local:N", help="run on a Dask LocalCluster of N single-threaded workers")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this scheduler (tcp://HOST:PORT)")
    p.add_argument(
        "--resume", action="store_true", help="finish an interrupted sweep from its checkpoint (OUT.checkpoint)"
    )
    p.add_argument("--out", metavar="FILE", required=True, help="the table, Parquet (e.g. sweep.parquet)")
    p.add_argument("--png", metavar="FILE", help="plot it as PNG (one or two varied names)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(command="sweep grid")
    return parser


SWITCHES = ("nozzle", "limits", "rate_limiter")
"""The aircraft's switches (``bundled.load``), as ``run`` takes them."""


def picked(args: argparse.Namespace, names: tuple[str, ...]) -> dict:
    """Return the parsed options ``names`` as keyword arguments."""
    return {n: getattr(args, n) for n in names}


def given(args: argparse.Namespace) -> dict[str, object]:
    """Return the design options the user gave (name -> value as given)."""
    return {n: v for n in options.TAKEN_BY if (v := getattr(args, n, None)) is not None and v is not False}


INPUTS = {"model": "MODEL", "log": "LOG"}
"""The arguments that name a file a command reads -> their name in messages (no output may be one of them)."""


def read_files(args: argparse.Namespace) -> dict[str, Path]:
    """Return the files a command reads ("MODEL mine.xml" -> its path; a bundled model's name -> its own file)."""
    from .bundled import MODELS, model_path

    files = {}
    for attr, name in INPUTS.items():
        value = getattr(args, attr, None)
        if value:
            files[f"{name} {value}"] = model_path(value) if attr == "model" and value in MODELS else Path(value)
    return files


def check_outputs(args: argparse.Namespace, *names: str) -> None:
    """Check the output options ``names`` before anything runs: writable, not two on one file, none an input."""
    paths = {f"--{n}": getattr(args, n) for n in names if getattr(args, n, None)}
    check_distinct(paths)
    check_not_inputs(read_files(args), paths)
    for flag, path in paths.items():
        if not (flag == "--json" and path == STDOUT):
            check_writable(path, flag=flag)
