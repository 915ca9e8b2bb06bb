"""The command line's grammar: every ``invpend`` command, its options, their defaults and help (docs/cli.md),
and reading the parsed options (the design options given, the output files checked before anything runs).

Each command's parser sets ``command`` (``"run"``, ``"sweep roa"``, ...) for invpend_mj.app.cli to run.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path
from typing import NoReturn

from invpend_mj import __version__
from invpend_mj.design import options
from invpend_mj.errors import InputError
from invpend_mj.inputs import commands, option
from invpend_mj.io.files import STDOUT, check_distinct, check_not_inputs, check_writable, write_json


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


class _Once(argparse.Action):
    """Store an option's value (a switch's True), refusing the option given twice: argparse would keep the last
    and silently ignore the first (``--limits position --limits none``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        before = getattr(namespace, self.dest, None)
        if before is not None and before is not False:
            shown = "" if self.nargs == 0 else f" ({before} and {values})"
            raise InputError(f"{option_string} is given twice{shown}; give it once")
        setattr(namespace, self.dest, True if self.nargs == 0 else values)


def _add(p: argparse.ArgumentParser, o: option.Option) -> None:
    """Add one option of the table to a command's parser: its value parsed, its default left for
    ``checks.check`` (an option not given is None here, so that a needed one is told from a default); an option
    that is not repeatable refused when given twice."""
    kw: dict = {"help": commands.help_text(o).replace("%", "%%")}
    if o.kind == "switch":
        kw.update(action=_Once, nargs=0)
    else:
        kw["action"] = _Once if not o.positional else "store"
        kw["type"] = {"number": number, "int": int}.get(o.kind, str)
        if o.kind == "choice":
            kw["choices"] = list(o.choices)
        if o.metavar or o.kind == "choice":
            kw["metavar"] = o.metavar or "{" + ",".join(o.choices) + "}"
        if o.repeat:
            kw["action"] = "append"
    if o.positional:
        p.add_argument(o.flag, **kw)
    else:
        p.add_argument(o.flag, required=o.required, default=None if o.kind != "switch" else False, **kw)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of every ``invpend`` command, each option as the table declares it
    (invpend_mj.inputs.table)."""
    parser = Parser(prog="invpend", description="Inverted-pendulum documents as MuJoCo simulations.")
    parser.add_argument("--version", action="version", version=f"invpend-mj {__version__}")
    sub = parser.add_subparsers(dest="verb", required=True, parser_class=Parser)
    sweeps = None
    for name, command in commands.COMMANDS.items():
        if name.startswith("sweep "):
            if sweeps is None:
                group = sub.add_parser("sweep", help="batched runs on mujoco.batch")
                sweeps = group.add_subparsers(dest="sweep", required=True, parser_class=Parser)
            p = sweeps.add_parser(name.split()[1], help=command.help, description=command.help)
        else:
            p = sub.add_parser(name, help=command.help, description=command.help)
        for o in commands.options_of(name):
            _add(p, o)
        p.set_defaults(command=name)
    return parser


SWITCHES = ("nozzle", "limits", "rate_limiter")
"""The aircraft's switches (``bundled.load``), as ``run`` takes them."""
PICK = commands.PICK
"""The options that pick the plant inside a MODEL (``--slider``, ``--hinge``): every command that takes one."""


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
    from invpend_mj.model.bundled import MODELS, model_path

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


def text_stream(args: argparse.Namespace):
    """Return where a command's text goes: stdout, or stderr when stdout carries ``--json -``."""
    return sys.stderr if getattr(args, "json", None) == STDOUT else sys.stdout


def write_json_output(args: argparse.Namespace, obj) -> None:
    """Write ``obj`` to ``--json`` if given, and say where."""
    if args.json:
        where = write_json(args.json, obj)
        print(f"wrote {where}", file=text_stream(args))


def estimator_options(args: argparse.Namespace) -> dict:
    """Return ``--measure`` and its options as ``observer.from_options`` takes them ({} without ``--measure``: the
    table refuses an estimator's option without it)."""
    if args.measure is None:
        return {}
    return {
        "measure": args.measure,
        "kind": args.observer or "luenberger",
        "poles": args.observer_poles,
        "counts": args.counts,
        "delay": args.measure_delay_s,
        "process_std": args.process_std_N,
        "start": args.observer_start,
    }


def estimator_of(args: argparse.Namespace, plant, law, lin, tc: float):
    """Return the estimator of ``--measure`` and its options (None without ``--measure``)."""
    from invpend_mj.sim.observer import from_options
    from invpend_mj.sim.signals import parse_noise

    chosen = estimator_options(args)
    if not chosen:
        return None
    return from_options(plant, law, lin, noise=parse_noise(args.noise).std if args.noise else {}, tc=tc, **chosen)


def plant_ranges(plant) -> dict:
    """The plant's ranges ``checks.check_on_plant`` checks an initial state against."""
    return {"x_range": plant.x_range, "fall_limit_deg": math.degrees(plant.fall_limit)}
