"""The checks made from the table of inputs (invpend_mj.inputs.table, .commands) at the boundary.

:func:`check` refuses, before anything is loaded, run or written, a value that is not finite or not in its range,
an option that needs another not given (it would be ignored), two options that exclude each other, a repeated entry
of a list; then fills in the defaults. :func:`check_on_plant` does what needs the model (a time that is whole physics
steps, an initial state inside the joints' ranges, a video that has frames), once it is loaded and still before
anything runs. ``sweep grid --vary`` values go through the same :func:`check_value`, so ``run`` and ``sweep grid``
accept and refuse the same values.
"""

from __future__ import annotations

import argparse
import math
import os

from invpend_mj.errors import InputError
from invpend_mj.inputs.commands import options_of, written
from invpend_mj.inputs.option import Option
from invpend_mj.inputs.table import CLUSTER_PER_CPU, FINER, LARGEST, MIN_TIMESTEP, OPTIONS

MOST_STEPS = 10**7
"""Most physics steps in one run (``--duration-s`` over the step; with ``--error-estimate``, its rerun at a quarter
of the step counted): a 1e-9 s step over 0.1 s is 1e8. Measured: 1e5 steps of doc 002's cart take 9.6 s
(``invpend run cartpole_katupitiya --controller lqr --duration-s 100``, 2 cores), so 1e7 about 16 minutes."""


def check_value(o: Option, value, *, name: str | None = None) -> None:
    """Raise InputError unless ``value`` (a number, or text) is in the range of ``o`` (``name``: what to call it in
    the message, default the flag)."""
    shown = name or o.flag
    if o.kind in ("number", "int"):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or not _inside(o, value):
            raise InputError(f"{shown} {written(value)}: expected a finite {_describe(o)}")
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
                f"{o.flag} {written(getattr(args, o.dest))}: expected less than the run's length "
                f"({OPTIONS[o.below].flag} {written(limit)})"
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
