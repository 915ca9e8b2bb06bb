"""Claims: a document's printed number beside the value computed from the equations and the one measured on MuJoCo.

A claim's verdict (docs/results.md) is decided from the numbers, never typed in:

* ``not-printed``: the document prints no value.
* ``agrees``: the printed value equals the reference value (``analytic``, or ``mujoco``
  where the claim is about the nonlinear model) to the printed value's own rounding (half a
  unit in its last printed digit), plus ``atol`` (e.g. the sampling step of a measured time).
* ``approximation``: it does not, and the document itself says the printed value comes from an
  approximate method (``excuse`` quotes where: doc 000's "for approximate calculation of time of regulation
  ... utilize formula t_r = 7/omega_z"); ``reason`` says how far. A document that does not say so gets no
  such excuse (its own simulation's numbers are judged as printed).
* ``misprint``: it does not, and nothing in the document excuses it: ``reason`` says by how
  much (relative) and, where known, what the printed value really gives; ``off_rel`` is that relative
  distance (of the magnitudes, for a sign dropped); ``severity`` grades its kind and size: ``sign-only``
  (the magnitude agrees),
  ``last-digit`` (a slip in the last printed digits: within 10 %, and off by at most five units of its last
  digit, half a unit of the digit before it, plus ``atol``, or by at most 1e-4 relative), ``significant``
  (further off, but by at most 10 %), ``wrong``
  (further off, or a different count of values).

One finding is one claim: a value that follows from a misprinted one (the poles a misprinted gain places)
is given beside it as ``not-printed``, not graded again.

``printed_text`` keeps the printed value's digits exactly as given (results.json's ``printed`` is its number).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from decimal import Decimal

import numpy as np


def rounding(printed: str) -> float:
    """Return half a unit in the last digit of a number as printed ("-461049" -> 0.5, "5.39e-3" -> 5e-6)."""
    d = Decimal(printed.replace("−", "-"))
    exponent = d.as_tuple().exponent
    if not isinstance(exponent, int):  # nan or inf: no digits to round
        raise ValueError(f"printed value {printed!r} is not a number")
    return 0.5 * float(Decimal(1).scaleb(exponent))


@dataclass
class Claim:
    """One row of results.json's ``claims`` (values in ``unit``; arrays as lists)."""

    id: str
    label: str  # a short human name for the report (the id stays the key)
    quantity: str
    unit: str
    source: str
    quote: str  # the document's own words that the claim checks (at ``source``)
    printed: object = None  # str (as printed), list of str, or None
    analytic: object = None
    mujoco: object = None
    mujoco_error_est: float | None = None  # the discretisation error of ``mujoco`` (invpend_mj.analysis.convergence)
    mujoco_includes: str | None = None  # what the MuJoCo run includes beyond the linear model (scenario.effects)
    reference: str = "analytic"  # which computed value the printed one is judged against
    atol: float = 0.0
    excuse: str | None = None  # the document's approximate method, if it names one
    note: str = ""
    runs: tuple[str, ...] = ()  # the scenarios behind ``mujoco`` (logs/NAME.mcap)
    figure: str | None = None  # the figure that shows it (figures/NAME.png)
    verdict: str = field(init=False, default="")
    reason: str = field(init=False, default="")
    severity: str = field(init=False, default="")
    off_rel: float | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.verdict, self.reason, self.severity, self.off_rel = judge(self)

    def as_json(self) -> dict:
        """Return the claim as results.json writes it (printed values as numbers)."""
        out = {
            "label": self.label,
            "quantity": self.quantity,
            "unit": self.unit,
            "source": self.source,
            "quote": self.quote,
            "printed": _number(self.printed),
            "printed_text": self.printed,
            "analytic": _plain(self.analytic),
            "mujoco": _plain(self.mujoco),
            "verdict": self.verdict,
        }
        if self.mujoco_error_est is not None:
            out["mujoco_error_est"] = self.mujoco_error_est
        if self.mujoco_includes is not None:
            out["mujoco_includes"] = self.mujoco_includes
        if self.reason:
            out["reason"] = self.reason
        if self.severity:
            out["severity"] = self.severity
        if self.off_rel is not None:
            out["off_rel"] = self.off_rel
        if self.printed is not None:
            out["judged_against"] = self.reference
        if self.atol:
            out["tolerance"] = self.atol
        if self.note:
            out["note"] = self.note
        if self.runs:
            out["logs"] = [f"logs/{name}.mcap" for name in self.runs]
        if self.figure:
            out["figure"] = f"figures/{self.figure}.png"
        return out


def judge(c: Claim) -> tuple[str, str, str, float | None]:
    """Return (verdict, reason, severity, off_rel) of a claim (module docstring; severity only for a misprint,
    off_rel for a misprint or an approximation)."""
    if c.printed is None:
        return "not-printed", "", "", None
    value = c.analytic if c.reference == "analytic" else c.mujoco
    printed = c.printed if isinstance(c.printed, list) else [c.printed]
    computed = np.atleast_1d(np.asarray(value, dtype=complex))
    if len(printed) != len(computed):
        return "misprint", f"printed {len(printed)} values, computed {len(computed)}", "wrong", None
    parsed = [parse_printed(str(s)) for s in printed]
    p = np.array([v for v, _ in parsed])
    tol = np.array([t for _, t in parsed]) + c.atol
    diff = np.abs(p - computed)
    if np.all(diff <= tol * (1 + 1e-9)):
        return "agrees", "", "", None
    worst = int(np.argmax(diff - tol))
    rel = float(diff[worst] / max(abs(computed[worst]), 1e-300))
    what = f"printed {printed[worst]} vs {c.reference} {_fmt(computed[worst])} "
    what += f"({_relative(rel)}, more than its rounding)"
    if c.excuse:
        return "approximation", f"{what}; {c.excuse}", "", rel
    severity, sentence = grade(p[worst], computed[worst], tol[worst], parsed[worst][1])
    if severity == "sign-only":  # how far the magnitude is
        rel = float(abs(abs(p[worst]) - abs(computed[worst])) / abs(computed[worst]))
        what = f"printed {printed[worst]} vs {c.reference} {_fmt(computed[worst])} (the magnitude {_relative(rel)})"
    return "misprint", f"{sentence}: {what}" + (f"; {c.note}" if c.note else ""), severity, rel


LAST_DIGITS_REL = 1e-4
"""A misprint this close (relative) is a slip in the last printed digits, however many digits are printed."""


def grade(printed: complex, computed: complex, tol: float, rounding_: float) -> tuple[str, str]:
    """Return a misprint's severity (module docstring) and the plain sentence that says it."""
    off = abs(printed - computed)
    if abs(abs(printed) - abs(computed)) <= tol * (1 + 1e-9):
        return "sign-only", "sign dropped; the magnitude agrees"
    within = off <= 0.1 * abs(computed)
    if within and (off <= 10 * rounding_ + (tol - rounding_) or off <= LAST_DIGITS_REL * abs(computed)):
        return "last-digit", "a slip in the last printed digits"
    if within:
        return "significant", "a significant slip (within 10 %)"
    return "wrong", "a wrong value"


def _relative(rel: float) -> str:
    """Return a relative distance in words: "1.53 % off", "4.6e-05 relative off"."""
    return f"{100 * rel:.3g} % off" if rel >= 1e-3 else f"{rel:.2g} relative off"


def parse_printed(text: str) -> tuple[complex, float]:
    """Return a printed number (real, or complex as "-1.25+5j") and its rounding (module docstring)."""
    text = text.replace("−", "-").replace(" ", "")
    parts = re.findall(r"[-+]?[0-9.]+(?:e[-+]?[0-9]+)?", text)
    return complex(text) if "j" in text else complex(float(text)), max(rounding(q) for q in parts) * (
        2**0.5 if "j" in text else 1
    )


def _fmt(v) -> str:
    v = complex(v)
    return f"{v.real:.8g}{v.imag:+.8g}j" if v.imag else f"{v.real:.8g}"


def _number(printed):
    if printed is None:
        return None
    if isinstance(printed, list):
        if any("j" in p for p in printed):  # a list with complex entries: every entry as [re, im]
            return [[v.real, v.imag] for v in (parse_printed(p)[0] for p in printed)]
        return [_number(p) for p in printed]
    text = printed.replace("−", "-")
    if "j" in text:
        z = complex(text)
        return [z.real, z.imag]
    return float(text) if any(ch in text for ch in ".eE") else int(text)


def _plain(value):
    if value is None or isinstance(value, (str, bool)):
        return value
    arr = np.asarray(value)
    if np.iscomplexobj(arr):
        return (
            [[float(z.real), float(z.imag)] for z in np.atleast_1d(arr)]
            if arr.ndim
            else [float(arr.real), float(arr.imag)]
        )
    out = arr.tolist()
    if isinstance(out, float) and not math.isfinite(out):
        return None
    return out
