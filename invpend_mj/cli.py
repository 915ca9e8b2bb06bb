"""The ``invpend`` command line: ``main(argv) -> exit status`` (DESIGN.md, "Command line").

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 anything else.
"""

from __future__ import annotations

import argparse
import sys

import math

from . import __version__, bundled, validate
from .controllers.checks import parse_poles
from .errors import InputError
from .files import check_writable, write_json


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse's hook
        raise InputError(f"{self.prog}: {message} (see --help)")


def _cmd_models(args: argparse.Namespace) -> int:
    width = max(map(len, bundled.BUNDLED))
    for name, line in bundled.BUNDLED.items():
        print(f"{name:<{width}}  {line}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    if args.json:
        check_writable(args.json)
    report = validate.report(args.model, slider=args.slider, hinge=args.hinge)
    print(validate.format_report(report))
    if args.json:
        write_json(args.json, report)
        print(f"wrote {args.json}")
    return 0


def _parse_weights(text: str) -> dict[str, float]:
    try:
        return {k.strip(): float(v) for k, v in (item.split("=") for item in text.split(","))}
    except ValueError:
        raise InputError(f"--q {text!r}: expected NAME=WEIGHT pairs like x=1,theta=10") from None


def _design_options(args: argparse.Namespace) -> dict:
    """Map the command-line design options onto the chosen design's keyword arguments."""
    c, opts = args.controller, {}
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
            opts["q"] = _parse_weights(args.q)
        if args.r is not None:
            opts["r"] = args.r
    for value in opts.values():
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"design option {value}: expected a finite number")
    return opts


def _cmd_design(args: argparse.Namespace) -> int:
    from . import design
    from .controllers.root_locus import plot_root_locus

    for path in (args.json, args.png):
        if path:
            check_writable(path)
    report = design.design(args.model, args.controller, plant=args.plant, slider=args.slider,
                           hinge=args.hinge, theta0=math.radians(args.theta0_deg), **_design_options(args))
    print(design.format_design(report))
    limit = report["force_limit_N"]
    if limit is not None and report["peak_force_N"] > limit:
        print(f"invpend: warning: from theta0 = {args.theta0_deg:g} deg the linear design asks for "
              f"{report['peak_force_N']:.4g} N, more than the actuator's {limit:.4g} N", file=sys.stderr)
    if args.json:
        write_json(args.json, design.to_json(report))
        print(f"wrote {args.json}")
    if args.png:
        if not args.controller.startswith("root-locus"):
            raise InputError("--png draws the root locus of root-locus-pd / root-locus-pid")
        from .files import write_atomic
        from .controllers import root_locus_pd, root_locus_pid
        lin = report["design_model"]
        laws = [root_locus_pd(lin), root_locus_pid(lin)]
        write_atomic(args.png, lambda tmp: plot_root_locus(lin, laws, tmp))
        print(f"wrote {args.png}")
    return 0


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

    from .controllers import DESIGNS
    p = sub.add_parser("design", help="gains of a document's design on a model, with its closed-loop poles")
    p.add_argument("model", help="bundled model name or path to an MJCF file")
    p.add_argument("--controller", required=True, choices=list(DESIGNS), metavar="NAME",
                   help="one of: " + ", ".join(DESIGNS))
    p.add_argument("--plant", default="analytic", choices=["analytic", "mujoco"],
                   help="design model: the document's analytic one (default) or the MJCF's linearisation")
    p.add_argument("--slider", metavar="J", help="the cart's slide joint")
    p.add_argument("--hinge", metavar="J", help="the pendulum's hinge joint")
    p.add_argument("--poles", help="pole-placement poles, comma-separated (1/s), e.g. -1.25+5j,-1.25-5j,-4.5396,-2.9748")
    p.add_argument("--reference-scaling", action="store_true", help="pole-placement: scale r by eq (2.26) for a cart set point")
    p.add_argument("--omega-z", type=float, help="pd-aircraft: desired natural frequency, rad/s (default 2)")
    p.add_argument("--z", type=float, help="three-state: real pole -z, 1/s (default 5)")
    p.add_argument("--omega-n", type=float, help="three-state / root-locus: natural frequency, rad/s")
    p.add_argument("--xi", type=float, help="three-state: damping ratio (default 0.6)")
    p.add_argument("--q", help="lqr state weights, e.g. x=1,theta=10,x_dot=0.1,theta_dot=0.1")
    p.add_argument("--r", type=float, help="lqr input weight, 1/N^2 (default 0.01)")
    p.add_argument("--theta0-deg", type=float, default=2.0, help="initial angle for the force check, deg (default 2)")
    p.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    p.add_argument("--png", metavar="FILE", help="root-locus designs: write the root locus PNG")
    p.set_defaults(func=_cmd_design)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``invpend`` command line; return its exit status."""
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except InputError as exc:
        print(f"invpend: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
