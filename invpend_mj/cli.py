"""The ``invpend`` command line: ``main(argv) -> exit status`` (docs/cli.md).

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 anything else.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import re
import sys

import numpy as np

# matplotlib's notes (a cache folder it made elsewhere because HOME is not writable) are not ours to
# print; python-control imports matplotlib, so this comes before the imports below
logging.getLogger("matplotlib").setLevel(logging.ERROR)

from . import __version__, interrupts  # noqa: E402
from .controllers.checks import DesignError  # noqa: E402
from .errors import InputError  # noqa: E402
from .files import STDOUT, check_distinct, check_writable, write_json  # noqa: E402
from .progress import end_line  # noqa: E402

MAX_MAP = 1001
"""Largest ``sweep roa --map`` grid side: 1001 x 1001 is about 2 h of 20 s runs on 2 cores (101 x 101: 75 s)."""
MIN_RESOLUTION_DEG, MAX_RESOLUTION_DEG = 1e-6, 10.0
"""``sweep roa --resolution-deg`` range: finer than 1e-6 deg is past the search's float resolution of the
brackets' ends; coarser than 10 deg says nothing of a range of at most 89 deg."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2, and which takes a value
    that starts with a minus and a digit (``--poles -1,-2``, ``--poles -1+2j,...``) as a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")  # argparse's hook; no option starts so

    def error(self, message: str) -> None:  # noqa: D401 - argparse's hook
        raise InputError(f"{self.prog}: {message} (see --help)")


def _cmd_models(args: argparse.Namespace) -> int:
    from . import bundled

    width = max(map(len, bundled.BUNDLED))
    for name, line in bundled.BUNDLED.items():
        print(f"{name:<{width}}  {line}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from . import validate

    _check_outputs(args, "json")
    report = validate.report(args.model, slider=args.slider, hinge=args.hinge)
    print(validate.format_report(report), file=_text(args))
    _write_json(args, report)
    return 0


def _text(args: argparse.Namespace):
    """Return where a command's text goes: stdout, or stderr when stdout carries ``--json -``."""
    return sys.stderr if getattr(args, "json", None) == STDOUT else sys.stdout


def _check_outputs(args: argparse.Namespace, *names: str) -> None:
    """Check the output options ``names`` before anything runs: writable, not two on one file."""
    paths = {f"--{n}": getattr(args, n) for n in names if getattr(args, n, None)}
    check_distinct(paths)
    for flag, path in paths.items():
        if not (flag == "--json" and path == STDOUT):
            check_writable(path, flag=flag)


def _write_json(args: argparse.Namespace, obj) -> None:
    if args.json:
        where = write_json(args.json, obj)
        print(f"wrote {where}", file=_text(args))


def _pairs(flag: str, text: str, *, example: str) -> dict[str, float]:
    """Parse ``NAME=NUMBER,...`` (each name once, each number finite and >= 0)."""
    out: dict[str, float] = {}
    for item in text.split(","):
        name, eq, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        name = name.strip()
        if not eq or not name or not math.isfinite(number) or number < 0:
            raise InputError(f"{flag} {text!r}: expected NAME=VALUE pairs with finite values >= 0, like {example}")
        if name in out:
            raise InputError(f"{flag} {text!r}: {name} is given twice")
        out[name] = number
    return out


POSITIVE_OPTIONS = ("omega_z", "omega_n", "z", "xi", "r")
"""Design options that must be finite and > 0."""


def _design_options(args: argparse.Namespace) -> dict:
    """Map the command-line design options onto the chosen design's keyword arguments."""
    from .controllers.checks import parse_poles

    c, opts = args.controller, {}
    for name in POSITIVE_OPTIONS:
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"--{name.replace('_', '-')} {value:g}: expected a finite number > 0")
    if args.poles is not None:
        if c not in ("pole-placement", "pole-placement-integral"):
            raise InputError(f"--poles applies to pole-placement designs, not {c}")
        opts["poles"] = parse_poles(args.poles)
    if args.omega_z is not None:
        if c != "pd-aircraft":
            raise InputError(f"--omega-z applies to pd-aircraft, not {c}")
        opts["omega_z"] = args.omega_z
    for name in ("z", "omega_n", "xi"):
        value = getattr(args, name)
        if value is not None:
            if c != "three-state" and not (c.startswith("root-locus") and name == "omega_n"):
                raise InputError(f"--{name.replace('_', '-')} does not apply to {c}")
            opts[name] = value
    if args.reference_scaling:
        if c != "pole-placement":
            raise InputError(f"--reference-scaling applies to pole-placement, not {c}")
        opts["setpoint_state"] = "x"
    if args.q is not None or args.r is not None:
        if c != "lqr":
            raise InputError(f"--q/--r apply to lqr, not {c}")
        if args.q is not None:
            opts["q"] = _pairs("--q", args.q, example="x=1,theta=10")
        if args.r is not None:
            opts["r"] = args.r
    return opts


DESIGN_FLAGS = ("poles", "omega_z", "z", "omega_n", "xi", "q", "r", "reference_scaling")


@contextlib.contextmanager
def _naming_design_options(args: argparse.Namespace):
    """Prefix a design's error with the design options the user gave (the ones to change)."""
    try:
        yield
    except DesignError as exc:
        given = " ".join(f"--{n.replace('_', '-')}" + ("" if v is True else f" {v}") for n in DESIGN_FLAGS
                         if (v := getattr(args, n, None)) not in (None, False))
        raise DesignError(f"{given}: {exc}" if given else str(exc)) from None


def _cmd_design(args: argparse.Namespace) -> int:
    from . import design
    from .controllers.root_locus import plot_root_locus

    _check_outputs(args, "json", "png")
    _finite(args, ("theta0_deg",))
    if args.png and not args.controller.startswith("root-locus"):
        raise InputError("--png draws the root locus of root-locus-pd / root-locus-pid")
    with _naming_design_options(args):
        report = design.design(args.model, args.controller, plant=args.plant, slider=args.slider,
                               hinge=args.hinge, theta0=math.radians(args.theta0_deg), **_design_options(args))
    print(design.format_design(report), file=_text(args))
    poles = np.asarray(report["law"].poles, dtype=complex)
    unstable = poles[poles.real > 1e-9 * max(1.0, np.abs(poles).max())]
    if unstable.size:
        print(f"invpend: warning: the closed loop is unstable: poles {np.array2string(unstable, precision=4)} "
              f"in the right half-plane", file=sys.stderr)
    limit = report["force_limit_N"]
    if limit is not None and report["peak_force_N"] > limit:
        print(f"invpend: warning: from theta0 = {args.theta0_deg:g} deg the linear design asks for "
              f"{report['peak_force_N']:.4g} N, more than the actuator's {limit:.4g} N", file=sys.stderr)
    _write_json(args, design.to_json(report))
    if args.png:
        from .files import write_atomic
        from .controllers import root_locus_pd, root_locus_pid
        lin = report["design_model"]
        laws = [root_locus_pd(lin), root_locus_pid(lin)]
        write_atomic(args.png, lambda tmp: plot_root_locus(lin, laws, tmp))
        print(f"wrote {args.png}", file=_text(args))
    return 0


def _finite(args: argparse.Namespace, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise InputError(f"--{name.replace('_', '-')} {value}: expected a finite number")


def _cmd_run(args: argparse.Namespace) -> int:
    from . import scenario
    from .progress import Progress
    from .signals import Reference, parse_disturbance, parse_noise
    from .simulate import RunConfig

    _finite(args, ("theta0_deg", "x0_m", "setpoint_m", "step_N", "duration_s", "dt_s", "control_period_s"))
    _check_outputs(args, "mcap", "json", "mp4")
    if args.mp4:  # every video option checked before the run, so a bad one leaves no log behind
        from .plant import load_plant
        from .frames import check_camera, probe
        from .video import check_rate, even_size

        check_rate(args.fps, args.speed)
        even_size(args.width, args.height)
        check_camera(load_plant(args.model, nozzle=args.nozzle, limits=args.limits,
                                rate_limiter=args.rate_limiter).model, args.camera)
        probe()
    if args.setpoint_m is not None and args.step_N is not None:
        raise InputError("--setpoint-m and --step-N: give one reference, not both")
    options = _design_options(args)
    if args.setpoint_m is not None:
        reference = Reference(args.setpoint_m)
        if args.controller == "pole-placement":
            options["setpoint_state"] = "x"
    elif args.step_N is not None:
        reference = Reference(args.step_N)
    else:
        reference = Reference()
    config = RunConfig(duration=args.duration_s, initial={"theta": math.radians(args.theta0_deg), "x": args.x0_m},
                       reference=reference, control_period=args.control_period_s,
                       disturbances=tuple(parse_disturbance(d) for d in args.disturbance),
                       noise=parse_noise(args.noise) if args.noise else None, seed=args.seed)
    with _naming_design_options(args):
        law = scenario.design_law(args.model, args.controller, options)
    _check_reference_unit(law, args)
    sc = scenario.Scenario(args.model, args.controller, options, nozzle=args.nozzle, limits=args.limits,
                           rate_limiter=args.rate_limiter,
                           timestep=args.dt_s, config=config, law=law)
    bar = Progress(f"run {args.model}", quiet=args.quiet)
    outcome = scenario.execute(sc, mcap_path=args.mcap, progress=bar)
    bar.close()
    text = _text(args)
    print(f"{law.name} on {args.model}: {outcome.result.message}", file=text)
    for key, value in outcome.summary.items():
        if key not in ("stop_message",):
            print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}", file=text)
    if args.mcap:
        print(f"wrote {args.mcap}", file=text)
    _write_json(args, outcome.summary)
    if args.mp4:
        _render(outcome.plant, {c: outcome.result[c] for c in outcome.result.columns}, args)
    return 0 if outcome.result.stop in ("finished", "fell") else 1


def _check_reference_unit(law, args: argparse.Namespace) -> None:
    """Refuse a cart set point for a law whose reference is not a position, and a force step for one
    whose reference is; say what a step of another unit means (doc 001's r in 1/s^2, a PD's rad)."""
    if args.setpoint_m is not None and law.reference_unit != "m":
        raise InputError(f"--setpoint-m: {law.name} takes its reference in {law.reference_unit}, not a cart "
                         f"position; give a step of it with --step-N")
    if args.step_N is not None and law.reference_unit == "m":
        raise InputError(f"--step-N: {law.name} takes a cart set point in m; use --setpoint-m")
    if args.step_N is not None and law.reference_unit != "N":
        print(f"invpend: note: {law.name}'s reference r is in {law.reference_unit}: --step-N {args.step_N:g} "
              f"steps r by {args.step_N:g} {law.reference_unit}", file=sys.stderr)


def _render(plant, columns: dict, args: argparse.Namespace) -> None:
    from .progress import Progress
    from .video import even_size, write_mp4

    width, height = even_size(args.width, args.height)
    if (width, height) != (args.width, args.height):
        print(f"invpend: note: rendering {width} x {height}: H.264 with yuv420p needs even sizes", file=sys.stderr)
    bar = Progress(f"render {args.mp4}", quiet=args.quiet)
    write_mp4(plant, columns, args.mp4, width=width, height=height, fps=args.fps, speed=args.speed,
              camera=args.camera, quality=args.quality, progress=bar)
    bar.close()
    print(f"wrote {args.mp4}", file=_text(args))


def _cmd_render(args: argparse.Namespace) -> int:
    from .mcaplog import read_log
    from .record import from_log
    from .video import plant_of_log

    _check_outputs(args, "mp4")
    log = read_log(args.log)
    if not log.topics.get("/state", {}).get("t_s", np.empty(0)).size:
        raise InputError(f"{args.log}: no /state messages to render")
    _render(plant_of_log(log, args.log), from_log(log), args)
    return 0


def _add_video_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--camera", default="follow", help="model camera (default follow: tracks the cart or airframe)")
    p.add_argument("--width", type=int, default=640, help="frame width, pixels (default 640; rounded up to even)")
    p.add_argument("--height", type=int, default=480, help="frame height, pixels (default 480; rounded up to even)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per video second (default 1)")
    p.add_argument("--quality", default="fast", choices=["fast", "high"],
                   help="fast (default: no shadows, reflections, multisampling) or high (MuJoCo's full effects)")


def _cmd_sweep_roa(args: argparse.Namespace) -> int:
    from . import roa, scenario
    from .plant import load_plant
    from .progress import Progress

    _finite(args, ("resolution_deg", "duration_s"))
    _check_outputs(args, "json", "png")
    if args.resolution_deg is not None and not MIN_RESOLUTION_DEG <= args.resolution_deg <= MAX_RESOLUTION_DEG:
        raise InputError(f"--resolution-deg {args.resolution_deg:g}: expected {MIN_RESOLUTION_DEG:g} to "
                         f"{MAX_RESOLUTION_DEG:g} deg")
    if args.duration_s <= 1.0:
        raise InputError(f"--duration-s {args.duration_s:g}: expected more than the criterion's last 1 s")
    if args.map is not None and not 2 <= args.map <= MAX_MAP:
        raise InputError(f"--map {args.map}: expected a grid of 2 to {MAX_MAP} points a side")
    with _naming_design_options(args):
        law = scenario.design_law(args.model, args.controller, _design_options(args))
    if load_plant(args.model).drive == "nozzle":
        cases = args.limits.split(",") if args.limits else list(roa.CASES)
        unknown = [c for c in cases if c not in roa.CASES]
        if unknown:
            raise InputError(f"--limits {args.limits}: unknown case {unknown[0]!r} (cases: {', '.join(roa.CASES)})")
        plants = {c: load_plant(args.model, **roa.CASES[c], rate_limiter=args.rate_limiter) for c in cases}
    else:
        if args.limits:
            raise InputError("--limits applies to the nozzle aircraft; a cart model keeps its force limit")
        plants = {"force_limit": load_plant(args.model)}
    case = list(plants)[min(2, len(plants) - 1)] if args.map_case is None else args.map_case
    if args.map is not None and case not in plants:
        raise InputError(f"--map-case {case}: not among the swept cases ({', '.join(plants)})")
    bar = Progress(f"roa {args.model}", quiet=args.quiet)
    along = roa.roa_along_theta(plants, law, resolution=math.radians(args.resolution_deg or 0.01),
                                duration=args.duration_s, progress=bar)
    bar.close()
    report = {"model": args.model, "controller": law.name, "criterion": "not fallen and |theta| <= 1 deg over the last 1 s",
              "duration_s": args.duration_s, "resolution_deg": args.resolution_deg or 0.01,
              "roa_deg": {c: math.degrees(v) for c, v in along.roa.items()},
              "brackets_deg": {c: [[math.degrees(a), math.degrees(b)] for a, b in br] for c, br in along.brackets.items()},
              "contiguous": along.contiguous}
    text = _text(args)
    for c, v in report["roa_deg"].items():
        print(f"{c}: brought back from theta0 up to {v:.3f} deg (theta_dot0 = 0)", file=text)
    grid = None
    if args.map is not None:
        reach = max(report["roa_deg"].values())
        th = np.radians(np.linspace(-1.6 * reach, 1.6 * reach, args.map))
        w = np.radians(np.linspace(-2.6 * reach, 2.6 * reach, args.map))
        bar = Progress(f"roa map {case}", quiet=args.quiet)
        grid = roa.roa_map(plants[case], law, th, w, duration=args.duration_s, progress=bar)
        bar.close()
        report["map"] = {"case": case, "theta0_deg": np.degrees(th), "theta_dot0_degps": np.degrees(w),
                         "brought_back": grid.ok.astype(int), "fraction": float(grid.ok.mean())}
        print(f"map of {case}: {args.map} x {args.map}, {100 * grid.ok.mean():.1f} % brought back", file=text)
    _write_json(args, report)
    if args.png:
        from .plots import plot_roa
        from .files import write_atomic
        write_atomic(args.png, lambda tmp: plot_roa(report, tmp))
        print(f"wrote {args.png}", file=text)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from .reproduce import reproduce

    start = time.perf_counter()
    out = reproduce(args.out, video=not args.no_video, quiet=args.quiet, only=args.only)
    print(f"report written to {out}/ ({time.perf_counter() - start:.0f} s): {out / 'report.html'}, "
          f"{out / 'report.md'}, {out / 'results.json'}")
    return 0


def _add_model_and_controller(p: argparse.ArgumentParser) -> None:
    from .controllers import DESIGNS

    p.add_argument("model", help="bundled model name or path to an MJCF file")
    p.add_argument("--controller", required=True, choices=list(DESIGNS), metavar="NAME",
                   help="one of: " + ", ".join(DESIGNS))


def _add_design_options(p: argparse.ArgumentParser) -> None:
    """Add the design options shared by ``design`` and ``run``."""
    p.add_argument("--poles", help="pole-placement poles, comma-separated (1/s), e.g. -1.25+5j,-1.25-5j,-4.5396,-2.9748")
    p.add_argument("--reference-scaling", action="store_true", help="pole-placement: scale r by eq (2.26) for a cart set point")
    p.add_argument("--omega-z", type=float, help="pd-aircraft: desired natural frequency, rad/s (default 2)")
    p.add_argument("--z", type=float, help="three-state: real pole -z, 1/s (default 5)")
    p.add_argument("--omega-n", type=float, help="three-state / root-locus: natural frequency, rad/s")
    p.add_argument("--xi", type=float, help="three-state: damping ratio (default 0.6)")
    p.add_argument("--q", help="lqr state weights, e.g. x=1,theta=10,x_dot=0.1,theta_dot=0.1")
    p.add_argument("--r", type=float, help="lqr input weight, 1/N^2 (default 0.01)")


def _add_rate_limiter(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rate-limiter", default="native", choices=["native", "plugin"],
                   help="aircraft nozzle rate limit: MuJoCo's native pid element (default) or the mujoco.pid "
                        "plugin (docs/models.md says why native is the default)")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of every ``invpend`` command."""
    parser = _Parser(prog="invpend", description="Inverted-pendulum documents as MuJoCo simulations.")
    parser.add_argument("--version", action="version", version=f"invpend-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("models", help="list the bundled models, one line each")
    p.set_defaults(func=_cmd_models)

    p = sub.add_parser("validate", help="parameters and analytic vs MuJoCo linearisation of a model")
    p.add_argument("model", help="bundled model name (invpend models) or path to an MJCF file")
    p.add_argument("--slider", metavar="J", help="name of the cart's slide joint (default: the only one)")
    p.add_argument("--hinge", metavar="J", help="name of the pendulum's hinge joint (default: the only one)")
    p.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("design", help="gains of a document's design on a model, with its closed-loop poles")
    _add_model_and_controller(p)
    p.add_argument("--plant", default="analytic", choices=["analytic", "mujoco"],
                   help="design model: the document's analytic one (default) or the MJCF's linearisation")
    p.add_argument("--slider", metavar="J", help="the cart's slide joint")
    p.add_argument("--hinge", metavar="J", help="the pendulum's hinge joint")
    _add_design_options(p)
    p.add_argument("--theta0-deg", type=float, default=2.0, help="initial angle for the force check, deg (default 2)")
    p.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    p.add_argument("--png", metavar="FILE", help="root-locus designs: write the root locus PNG")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser("run", help="one headless closed-loop run on MuJoCo and its summary")
    _add_model_and_controller(p)
    _add_design_options(p)
    p.add_argument("--theta0-deg", type=float, default=0.0, help="initial angle, deg (default 0)")
    p.add_argument("--x0-m", type=float, default=0.0, help="initial cart position, m (default 0)")
    p.add_argument("--setpoint-m", type=float, help="step of the cart set point, m, at t = 0")
    p.add_argument("--step-N", type=float, help="step of the reference at t = 0: the force U, N, for pd-aircraft; "
                                                "r in the law's own unit for the others (doc 001's 1/s^2, a PD's rad)")
    p.add_argument("--duration-s", type=float, default=10.0, help="simulated time, s (default 10)")
    p.add_argument("--dt-s", type=float, help="physics timestep, s (default: the model's)")
    p.add_argument("--control-period-s", type=float, help="law sampling period, s, a multiple of the timestep")
    p.add_argument("--disturbance", action="append", default=[], metavar="KIND:TARGET:SIZE:TIME",
                   help="a push: impulse (N s) or step (N) on cart or pendulum at TIME s; repeatable")
    p.add_argument("--noise", metavar="STATE=STD,...", help="measurement noise std per state, SI units")
    p.add_argument("--seed", type=int, default=0, help="noise seed, >= 0 (default 0)")
    p.add_argument("--nozzle", default="servo", choices=["servo", "ideal"], help="aircraft nozzle: servo (default) or ideal")
    p.add_argument("--limits", default="position_rate", choices=["position_rate", "position", "none"],
                   help="aircraft nozzle limits (default position_rate: +-20 deg, 60 deg/s)")
    _add_rate_limiter(p)
    p.add_argument("--mcap", metavar="FILE", help="write the run's MCAP log")
    p.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    p.add_argument("--mp4", metavar="FILE", help="render the run to an MP4 video (from its record)")
    _add_video_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("render", help="MP4 video of a recorded run (an MCAP log)")
    p.add_argument("log", help="MCAP log of invpend run --mcap (or the .part of a killed run)")
    p.add_argument("--mp4", metavar="FILE", required=True, help="output video")
    _add_video_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_render)

    p = sub.add_parser("reproduce", help="every document's numbers, tables and figures, checked on MuJoCo")
    p.add_argument("--out", default="invpend-report", metavar="DIR", help="report folder (default ./invpend-report)")
    p.add_argument("--no-video", action="store_true", help="skip the MP4 videos")
    p.add_argument("--only", choices=["000", "001", "002"], help="reproduce one document")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("sweep", help="batched runs on mujoco.batch")
    sweeps = p.add_subparsers(dest="sweep", required=True, parser_class=_Parser)
    p = sweeps.add_parser("roa", help="region of attraction along theta0 (and a (theta0, theta_dot0) map)")
    _add_model_and_controller(p)
    _add_design_options(p)
    p.add_argument("--limits", help="aircraft: comma-separated cases (default all: no_limits, position_limit, "
                                    "position_rate_limit, nozzle_dynamics)")
    _add_rate_limiter(p)
    p.add_argument("--resolution-deg", type=float, help="resolution along theta0, deg (default 0.01)")
    p.add_argument("--duration-s", type=float, default=20.0, help="run length, s (default 20)")
    p.add_argument("--map", type=int, metavar="N", help="also classify an N x N (theta0, theta_dot0) grid")
    p.add_argument("--map-case", help="case of the map (default position_rate_limit)")
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.add_argument("--png", metavar="FILE", help="plot the result as PNG")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep_roa)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``invpend`` command line; return its exit status."""
    try:
        import mujoco  # MuJoCo loads the MUJOCO_GL backend when it is imported
    except Exception as exc:
        from .gl_backend import failure

        print(f"invpend: error: {failure('MuJoCo cannot load this GL backend', exc)}", file=sys.stderr)
        return 2
    # MuJoCo's warnings as one line on stderr, not also a MUJOCO_LOG.TXT in the user's folder;
    # a run stops on them and says when (invpend_mj.simulate)
    mujoco.set_mju_user_warning(lambda text: print(f"invpend: MuJoCo: {' '.join(text.split())}", file=sys.stderr))
    try:
        with interrupts.handled():
            args = build_parser().parse_args(argv)
            try:
                return args.func(args)
            finally:
                end_line()  # a message below starts its own line
    except InputError as exc:
        print(f"invpend: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of stdout went away (``| head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # the machine, not the input: a full disk, a file-size limit
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"invpend: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # SIGINT or SIGTERM: every temporary output is gone by now
        print(f"invpend: {_interrupted(exc)}", file=sys.stderr)
        return interrupts.exit_status(exc)


def _interrupted(exc: KeyboardInterrupt) -> str:
    """Return the one line that says where an interruption left the work."""
    how = f"interrupted ({interrupts.signal_of(exc).name})"
    if hasattr(exc, "sim_time"):
        how += f" at t = {exc.sim_time:g} s"
    partial = getattr(exc, "partial", None)
    return f"{how}; partial log kept as {partial}" if partial else f"{how}; no partial file left"


if __name__ == "__main__":
    sys.exit(main())
