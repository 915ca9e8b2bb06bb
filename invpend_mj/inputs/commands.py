"""Which ``invpend`` command takes which option of the table (invpend_mj.inputs.table), with its own default or
help where it has one; the help text of an option, and docs/cli.md's options section (:func:`markdown`;
tests/test_docs.py checks the file holds it). The argument parsers (invpend_mj.app.arguments) are built from it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from invpend_mj.inputs.option import Option
from invpend_mj.inputs.table import MEASURE, OPTIONS, ROA_CASES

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


def written(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def help_text(o: Option) -> str:
    """Return an option's ``--help`` line: what it is, its unit, range, default and what it needs or excludes."""
    facts = [f for f in (o.unit if o.unit not in ("", "SI") else "", o.range_text()) if f]
    if o.choices and o.kind in ("choice", "list"):
        facts.append("one of " + ", ".join(o.choices) if o.kind == "choice" else "each of " + ", ".join(o.choices))
    if o.default is not None:
        facts.append(f"default {written(o.default)}")
    facts += [f"needs {', '.join('--' + n.replace('_', '-') for n in o.needs)}"] if o.needs else []
    facts += [f"not with {', '.join('--' + n.replace('_', '-') for n in o.excludes)}"] if o.excludes else []
    return f"{o.help} [{'; '.join(facts)}]" if facts else o.help


def markdown() -> str:
    """Return docs/cli.md's options section: one table per command, from the table."""
    lines = [
        "## Every option",
        "",
        "Generated from invpend_mj/inputs/ (`python -m invpend_mj.inputs.commands`); a value "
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
            default = "" if o.default is None else written(o.default)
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
