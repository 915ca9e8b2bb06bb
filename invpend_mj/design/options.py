"""Design options by name: which design takes which, their checks, and the flags they come from.

``design_options`` turns what a user gave (``--poles -1,-2,-3,-4``, ``--q x=1,theta=10``, ...) into
the keyword arguments of the chosen design (``controllers.DESIGNS``), refusing an option that the
design does not take (their values are checked by the table of inputs, invpend_mj.inputs.table). ``naming`` puts
the options a user gave in front of a design's error, so that the message names what to change.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from invpend_mj.controllers.checks import DesignError, parse_poles
from invpend_mj.errors import InputError
from invpend_mj.inputs.checks import pairs

TAKEN_BY = {
    "poles": ("pole-placement", "pole-placement-integral"),
    "omega_z": ("pd-aircraft",),
    "z": ("three-state",),
    "omega_n": ("three-state", "root-locus-pd", "root-locus-pid"),
    "xi": ("three-state",),
    "q": ("lqr",),
    "r": ("lqr",),
    "reference_scaling": ("pole-placement",),
}
"""Design option -> the designs that take it."""


def flag(name: str) -> str:
    """Return the command-line flag of an option name: ``omega_z`` -> ``--omega-z``."""
    return "--" + name.replace("_", "-")


def design_options(controller: str, given: dict[str, object]) -> dict[str, object]:
    """Return the design's keyword arguments from the options a user gave (name -> value as given).

    ``poles`` and ``q`` are text (``-1.25+5j,-1.25-5j,...``, ``x=1,theta=10``), ``reference_scaling``
    a flag (it sets the design's ``setpoint_state`` to "x"), the others numbers.
    """
    out: dict[str, object] = {}
    for name, value in given.items():
        if controller not in TAKEN_BY[name]:
            raise InputError(f"{flag(name)} applies to {' / '.join(TAKEN_BY[name])}, not {controller}")
        if name == "poles":
            out[name] = parse_poles(str(value))
        elif name == "q":
            out[name] = pairs("--q", str(value))
        elif name == "reference_scaling":
            out["setpoint_state"] = "x"
        else:
            out[name] = value
    return out


@contextlib.contextmanager
def naming(given: dict[str, object]) -> Iterator[None]:
    """Put the design options a user gave in front of a design's error (the ones to change)."""
    try:
        yield
    except DesignError as exc:
        shown = " ".join(flag(n) + ("" if v is True else f" {v}") for n, v in given.items())
        raise DesignError(f"{shown}: {exc}" if shown else str(exc)) from None
