"""Interval arithmetic with first derivatives: enclosures of a function and of its Jacobian over a box.

An :class:`Interval` [lo, hi] stands for every real number in it; each operation returns an interval that holds
every result of the operation on numbers of its operands (up to floating-point rounding, far below any margin
the callers use). A :class:`Jet` carries a value and its partial derivatives with respect to n variables, each an
interval: evaluating a function on Jets whose values are the sides of a box and whose derivatives are the unit
vectors encloses, at once, the function and its Jacobian at every point of the box (forward-mode
differentiation). On degenerate intervals (lo = hi) it is plain differentiation at a point.

The region-of-attraction certificate (invpend_mj.analysis.certify) uses it to bound the nonlinear loop's Jacobian over a
sublevel set; docs/certificate.md gives the argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Interval:
    """The closed interval [lo, hi]."""

    lo: float
    hi: float

    @staticmethod
    def of(x: Interval | float) -> Interval:
        """Return ``x`` as an interval (a number as the degenerate [x, x])."""
        return x if isinstance(x, Interval) else Interval(float(x), float(x))

    def __add__(self, other: Interval | float) -> Interval:
        o = Interval.of(other)
        return Interval(self.lo + o.lo, self.hi + o.hi)

    __radd__ = __add__

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other: Interval | float) -> Interval:
        return self + (-Interval.of(other))

    def __rsub__(self, other: Interval | float) -> Interval:
        return Interval.of(other) - self

    def __mul__(self, other: Interval | float) -> Interval:
        o = Interval.of(other)
        p = (self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi)
        return Interval(min(p), max(p))

    __rmul__ = __mul__

    def __truediv__(self, other: Interval | float) -> Interval:
        o = Interval.of(other)
        if o.lo <= 0.0 <= o.hi:
            raise ZeroDivisionError(f"division by an interval holding 0: [{o.lo:g}, {o.hi:g}]")
        return self * Interval(1.0 / o.hi, 1.0 / o.lo)

    def __rtruediv__(self, other: Interval | float) -> Interval:
        return Interval.of(other) / self

    def square(self) -> Interval:
        """Return {x^2 : x in self} (tighter than self * self, which forgets that both factors are one x)."""
        lo, hi = sorted((self.lo * self.lo, self.hi * self.hi))
        return Interval(0.0 if self.lo <= 0.0 <= self.hi else lo, hi)


def _sin(x: Interval) -> Interval:
    """sin over [lo, hi]: the ends' values, widened to +-1 where a crest or trough lies inside."""
    lo, hi = sorted((math.sin(x.lo), math.sin(x.hi)))
    if math.pi / 2 + 2 * math.pi * math.ceil((x.lo - math.pi / 2) / (2 * math.pi)) <= x.hi:
        hi = 1.0
    if -math.pi / 2 + 2 * math.pi * math.ceil((x.lo + math.pi / 2) / (2 * math.pi)) <= x.hi:
        lo = -1.0
    return Interval(lo, hi)


def _sqrt(x: Interval) -> Interval:
    if x.lo < 0:
        raise ValueError(f"square root of an interval reaching below 0: [{x.lo:g}, {x.hi:g}]")
    return Interval(math.sqrt(x.lo), math.sqrt(x.hi))


@dataclass(frozen=True)
class Jet:
    """A value and its partial derivatives ``d`` with respect to n variables, all intervals."""

    value: Interval
    d: tuple[Interval, ...]

    @staticmethod
    def variable(value: Interval, index: int, n: int) -> Jet:
        """Return variable ``index`` of n, ranging over ``value``."""
        return Jet(value, tuple(Interval.of(1.0 if k == index else 0.0) for k in range(n)))

    def _lift(self, other: Jet | Interval | float) -> Jet:
        if isinstance(other, Jet):
            return other
        return Jet(Interval.of(other), tuple(Interval.of(0.0) for _ in self.d))

    def __add__(self, other: Jet | Interval | float) -> Jet:
        o = self._lift(other)
        return Jet(self.value + o.value, tuple(a + b for a, b in zip(self.d, o.d)))

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.value, tuple(-a for a in self.d))

    def __sub__(self, other: Jet | Interval | float) -> Jet:
        return self + (-self._lift(other))

    def __rsub__(self, other: Jet | Interval | float) -> Jet:
        return self._lift(other) - self

    def __mul__(self, other: Jet | Interval | float) -> Jet:
        o = self._lift(other)
        return Jet(self.value * o.value, tuple(self.value * b + o.value * a for a, b in zip(self.d, o.d)))

    __rmul__ = __mul__

    def __truediv__(self, other: Jet | Interval | float) -> Jet:
        o = self._lift(other)
        q = self.value / o.value
        return Jet(q, tuple((a - q * b) / o.value for a, b in zip(self.d, o.d)))

    def __rtruediv__(self, other: Jet | Interval | float) -> Jet:
        return self._lift(other) / self

    def _chain(self, value: Interval, slope: Interval) -> Jet:
        return Jet(value, tuple(slope * a for a in self.d))


def sin(x: Jet) -> Jet:
    return x._chain(_sin(x.value), _sin(x.value + math.pi / 2))


def cos(x: Jet) -> Jet:
    return x._chain(_sin(x.value + math.pi / 2), -_sin(x.value))


def asin(x: Jet) -> Jet:
    v = x.value
    if v.lo <= -1.0 or v.hi >= 1.0:
        raise ValueError(f"asin of an interval reaching +-1: [{v.lo:g}, {v.hi:g}]")
    return x._chain(Interval(math.asin(v.lo), math.asin(v.hi)), 1.0 / _sqrt(1.0 - v.square()))
