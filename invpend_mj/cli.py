"""The ``invpend`` command line: ``main(argv) -> exit status`` (DESIGN.md, "Command line").

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 anything else.
"""

from __future__ import annotations

import argparse
import sys

from . import __version__, bundled, validate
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
