"""Interval arithmetic on numpy arrays of lower and upper bounds, rounded outward.

An `Interval(lo, hi)` holds the elementwise boxes `[lo, hi]` of arrays of one shape. Every
operation returns an enclosure of the image: `x in X, y in Y => x op y in X op Y`, `sin(x) in
sin(X)`. Results are widened by one ulp per operation (`np.nextafter`) so that floating-point
rounding never makes an enclosure too small; sin and cos are widened by a few ulps more (libm is
not correctly rounded). Scalars and point arrays mix in as degenerate intervals.
"""

from __future__ import annotations

from collections.abc import Callable
from types import EllipsisType

import numpy as np
import numpy.typing as npt

from redax.errors import SpaceError

ArrayLike = np.ndarray | float

_Key = int | slice | EllipsisType | None | npt.NDArray[np.integer] | npt.NDArray[np.bool_]
Index = _Key | tuple[_Key, ...]
"""A numpy index: an integer, a slice, `...`, `None`, an integer or boolean array, or a tuple
of them (`x[:, 0]`)."""
_TRIG_PAD = 4 * np.finfo(float).eps


def _down(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, -np.inf)


def _up(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, np.inf)


class Interval:
    """Elementwise closed intervals `[lo, hi]` of numpy arrays (broadcasting like numpy)."""

    __slots__ = ("lo", "hi")
    __array_priority__ = 1000  # so that `ndarray + Interval` defers to Interval.__radd__

    def __init__(self, lo: ArrayLike, hi: ArrayLike | None = None) -> None:
        lo = np.asarray(lo, dtype=float)
        hi = lo if hi is None else np.asarray(hi, dtype=float)
        if np.any(lo > hi):
            raise SpaceError("an interval needs lo <= hi elementwise")
        self.lo, self.hi = np.broadcast_arrays(lo, hi)

    @staticmethod
    def of(x: Interval | ArrayLike) -> Interval:
        """`x` as an interval (points become degenerate intervals)."""
        return x if isinstance(x, Interval) else Interval(x)

    # ------------------------------------------------------------------ arithmetic
    def __add__(self, other: Interval | ArrayLike) -> Interval:
        o = Interval.of(other)
        return Interval(_down(self.lo + o.lo), _up(self.hi + o.hi))

    __radd__ = __add__

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other: Interval | ArrayLike) -> Interval:
        return self + (-Interval.of(other))

    def __rsub__(self, other: ArrayLike) -> Interval:
        return Interval.of(other) + (-self)

    def __mul__(self, other: Interval | ArrayLike) -> Interval:
        o = Interval.of(other)
        with np.errstate(invalid="ignore"):
            p = np.stack([self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi])
        # fmin and fmax skip the NaN of 0 * inf: a set times {0} is {0}, also next to infinity
        lo, hi = np.fmin.reduce(p, axis=0), np.fmax.reduce(p, axis=0)
        if np.isnan(lo).any():  # {0} times [-inf, inf]: every product was 0 * inf
            lo, hi = np.where(np.isnan(lo), 0.0, lo), np.where(np.isnan(hi), 0.0, hi)
        return Interval(_down(lo), _up(hi))

    __rmul__ = __mul__

    def __truediv__(self, other: Interval | ArrayLike) -> Interval:
        """`X / Y = X * (1 / Y)` (see `reciprocal` for a `Y` that holds 0)."""
        return self * reciprocal(other)

    def __rtruediv__(self, other: ArrayLike) -> Interval:
        return Interval.of(other) * reciprocal(self)

    def __pow__(self, n: float) -> Interval:
        """`X ** n` (see `power`)."""
        return power(self, n)

    def __getitem__(self, key: Index) -> Interval:
        """Select elements as numpy does, e.g. `x[:, 0]` is the first column of a batch."""
        return Interval(self.lo[key], self.hi[key])

    # ------------------------------------------------------------------ set operations
    def hull(self, other: Interval) -> Interval:
        """The smallest interval containing both."""
        return Interval(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def contains(self, x: ArrayLike) -> np.ndarray:
        """Elementwise `lo <= x <= hi`."""
        x = np.asarray(x, dtype=float)
        return (self.lo <= x) & (x <= self.hi)

    @property
    def width(self) -> np.ndarray:
        return self.hi - self.lo

    @property
    def mid(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    def __repr__(self) -> str:
        return f"Interval(lo={self.lo!r}, hi={self.hi!r})"


def stack(parts: list[Interval], axis: int = -1) -> Interval:
    """Stack intervals along a new axis, like `np.stack`."""
    return Interval(np.stack([p.lo for p in parts], axis), np.stack([p.hi for p in parts], axis))


def _has_point(x: Interval, phase: float, period: float = 2 * np.pi) -> np.ndarray:
    """Whether `[lo, hi]` contains a point `phase + k * period` for an integer k."""
    k = np.ceil((x.lo - phase) / period)
    return phase + k * period <= x.hi


def _periodic_extrema(x: Interval, f: Callable[[np.ndarray], np.ndarray], argmax: float,
                      argmin: float) -> Interval:
    a, b = f(x.lo), f(x.hi)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    hi = np.where(_has_point(x, argmax), 1.0, hi)
    lo = np.where(_has_point(x, argmin), -1.0, lo)
    full = x.width >= 2 * np.pi
    lo = np.where(full, -1.0, lo - _TRIG_PAD)
    hi = np.where(full, 1.0, hi + _TRIG_PAD)
    return Interval(np.maximum(lo, -1.0), np.minimum(hi, 1.0))


def sin(x: Interval | ArrayLike) -> Interval:
    """Enclosure of `sin` over each interval: endpoint values, 1 at pi/2 + 2k pi, -1 at -pi/2."""
    return _periodic_extrema(Interval.of(x), np.sin, np.pi / 2, -np.pi / 2)


def cos(x: Interval | ArrayLike) -> Interval:
    """Enclosure of `cos` over each interval: endpoint values, 1 at 2k pi, -1 at pi + 2k pi."""
    return _periodic_extrema(Interval.of(x), np.cos, 0.0, np.pi)


def square(x: Interval | ArrayLike) -> Interval:
    """Enclosure of `x**2`: `[min(lo^2, hi^2), max(lo^2, hi^2)]`, or from 0 when `0 in x`."""
    x = Interval.of(x)
    a, b = x.lo * x.lo, x.hi * x.hi
    lo = np.where((x.lo <= 0) & (x.hi >= 0), 0.0, _down(np.minimum(a, b)))
    return Interval(np.maximum(lo, 0.0), _up(np.maximum(a, b)))


def reciprocal(x: Interval | ArrayLike) -> Interval:
    """Enclosure of `1 / x`: `[1/hi, 1/lo]` where `0` is outside `[lo, hi]`; unbounded on the
    side where `0` is an end (`[1/hi, inf]` for `lo = 0`), and `[-inf, inf]` where `0` is
    inside. IEEE division rounds correctly, so one ulp outward is enough."""
    x = Interval.of(x)
    with np.errstate(divide="ignore"):
        a, b = 1.0 / x.hi, 1.0 / x.lo
    lo = np.where(x.lo >= 0, np.where(x.hi > 0, a, np.inf), np.where(x.hi >= 0, -np.inf, a))
    hi = np.where(x.hi <= 0, np.where(x.lo < 0, b, -np.inf), np.where(x.lo <= 0, np.inf, b))
    both = (x.lo == 0) & (x.hi == 0)  # 1 / 0 has no value: the whole line
    lo, hi = np.where(both, -np.inf, lo), np.where(both, np.inf, hi)
    return Interval(_down(lo), _up(hi))


def power(x: Interval | ArrayLike, n: float) -> Interval:
    """Enclosure of `x ** n`. An integer `n >= 0`: odd powers are increasing, even powers
    decrease then increase (from 0 where `0 in x`); a negative integer is `1 / x ** -n`; another
    real `n` needs `x >= 0` (increasing for `n > 0`, decreasing for `n < 0`). `pow` is not
    correctly rounded: the result is widened by `|n| + 4` ulps."""
    x = Interval.of(x)
    if float(n) == int(n) and n < 0:
        return reciprocal(power(x, -int(n)))
    if float(n) != int(n) and np.any(x.lo < 0):
        raise SpaceError(f"x ** {n} needs x >= 0 (a real power of a negative number has no real "
                         f"value), got lo = {float(np.min(x.lo))}")
    if n == 0:
        return Interval(np.ones_like(x.lo))
    with np.errstate(divide="ignore"):  # 0 ** -0.5 is inf: an unbounded end
        a, b = np.power(x.lo, n), np.power(x.hi, n)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    pad = (abs(float(n)) + 4) * np.finfo(float).eps
    lo, hi = lo - pad * np.abs(lo), hi + pad * np.abs(hi)
    if float(n) == int(n) and int(n) % 2 == 1:
        return Interval(lo, hi)
    # an even or a real power is never negative; an even one is 0 at 0
    lo = np.where((x.lo <= 0) & (x.hi >= 0), 0.0, np.maximum(lo, 0.0))
    return Interval(lo, hi)


def monotone(f: Callable[[np.ndarray], np.ndarray], x: Interval | ArrayLike,
             increasing: bool = True, ulps: int = 4) -> Interval:
    """Enclosure of a monotone function: `[f(lo), f(hi)]` (swapped when decreasing), widened
    by `ulps` units in the last place for the rounding of `f`."""
    x = Interval.of(x)
    a, b = np.asarray(f(x.lo), dtype=float), np.asarray(f(x.hi), dtype=float)
    lo, hi = (a, b) if increasing else (b, a)
    pad = ulps * np.finfo(float).eps
    return Interval(lo - pad * np.abs(lo), hi + pad * np.abs(hi))


def wrap(x: Interval | ArrayLike, lb: float, ub: float) -> Interval:
    """Shift each interval by a multiple of the period `ub - lb` so that its lower end lies in
    `[lb, ub)`; the upper end may exceed `ub` (a box across the wrap point). Intervals at least a
    period wide become `[lb, ub]`."""
    x = Interval.of(x)
    if not lb < ub:
        raise SpaceError(f"wrap needs lb < ub, got [{lb}, {ub}]")
    period = ub - lb
    shift = np.floor((x.lo - lb) / period) * period
    lo, hi = x.lo - shift, x.hi - shift
    full = x.width >= period
    return Interval(np.where(full, lb, lo), np.where(full, ub, hi))
