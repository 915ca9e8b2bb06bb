"""The report's typography: the code's ASCII maths as Unicode symbols, and numbers as a reader writes them.

The claims, notes and captions are written in ASCII in the code (``theta_dot0``, ``omega0^2``, ``+-20 deg``)
so that results.json and the code stay plain; the report shows them as θ̇₀, ω₀², ±20°. Identifiers (claim
ids, file names, record fields) are never typeset: only prose goes through :func:`maths`.
"""

from __future__ import annotations

import math
import re

_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
_SUP = str.maketrans("0123456789-+", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺")
_GREEK = {"theta": "θ", "omega": "ω", "phi": "φ", "zeta": "ζ", "xi": "ξ"}
_WORD = re.compile(r"(?<![A-Za-z_])(theta|omega|phi|zeta|xi)(_dot)?([0-9])?(?![A-Za-z])")
_XDOT = re.compile(r"(?<![A-Za-z_])x_dot([0-9])?(?![A-Za-z])")
_POWER = re.compile(r"\^(-?[0-9]+)")
_DEG = re.compile(r"([0-9]) ?deg(?=/s\b|\b)")
_MINUS = re.compile(r"(?<![\w.)])-(?=[0-9.])")
_TIMES = re.compile(r"([0-9]) x (?=[0-9a-z(])")
_COMPLEX = re.compile(r"([0-9])([-+])([0-9.]+j)\b")
_SCI = re.compile(r"(?<![\w.])([0-9]+(?:\.[0-9]*)?)e([-+]?[0-9]+)\b")


def maths(text: str) -> str:
    """Return ``text`` with its ASCII maths as Unicode: Greek letters, dots for rates (θ̇, ẋ), subscript and
    superscript digits (θ₀, s², 5.39×10⁻³), ±, ≤, ≥, →, ∞, degrees (20°), the minus sign and × between numbers."""

    def greek(m: re.Match) -> str:
        out = _GREEK[m.group(1)] + ("\u0307" if m.group(2) else "")
        return out + (m.group(3).translate(_SUB) if m.group(3) else "")

    text = text.replace("+-", "±").replace("<=", "≤").replace(">=", "≥").replace("->", "→")
    text = text.replace("(inf)", "(∞)").replace("_inf", "_∞")
    text = _WORD.sub(greek, text)
    text = _XDOT.sub(lambda m: "ẋ" + (m.group(1).translate(_SUB) if m.group(1) else ""), text)
    text = _SCI.sub(lambda m: f"{m.group(1)}×10{str(int(m.group(2))).translate(_SUP)}", text)
    text = _POWER.sub(lambda m: m.group(1).translate(_SUP), text)
    text = _COMPLEX.sub(lambda m: f"{m.group(1)} {'−' if m.group(2) == '-' else '+'} {m.group(3)}", text)
    text = _DEG.sub(r"\1°", text)
    text = _TIMES.sub(r"\1 × ", text).replace(" - ", " − ").replace("= -", "= −").replace("(-", "(−")
    return _MINUS.sub("−", text)


def number(v: float, digits: int = 6) -> str:
    """Return a number to ``digits`` significant digits, with a real minus sign and ×10ⁿ for small or large
    magnitudes (-1.2815e-05 -> −1.2815×10⁻⁵)."""
    if not math.isfinite(v):
        return str(v)
    text = f"{v:.{digits}g}"
    mantissa, _, exponent = text.partition("e")
    out = mantissa + (f"×10{str(int(exponent)).translate(_SUP)}" if exponent else "")
    return out.replace("-", "−")
