"""One option of the table of inputs (invpend_mj.inputs.table): its flag, what its value is, its limits, and what it
needs or excludes.
"""

from __future__ import annotations

from dataclasses import dataclass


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
