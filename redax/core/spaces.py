"""Quantizers: the finite spaces a variable's bit-vector names cells of.

- `DynamicCover(lb, ub, periodic)`: n bits name one of 2^n equal cells of [lb, ub]; a prefix of k
  bits names the union of the 2^(n-k) cells below it (dynamic precision). Periodic covers wrap
  [lb, ub) around and use reflected Gray code, so neighbouring cells differ in one bit.
- `FixedCover(lb, ub, bins, periodic)`: `bins` equal cells in ceil(log2 bins) bits; codes past the
  last cell lie outside the space and `space_bdd` excludes them.
- `EmbeddedGrid(num, lb, ub)`: `num` evenly spaced points of [lb, ub] (e.g. control inputs).
- `DiscreteSet(n, values)`: the integers 0..n-1 (element i standing for `values[i]`, if given).

Cell i of a cover by m cells is bounded by the faces `f(i) = min(lb + i ((ub - lb) / m), ub)`,
`f(m) = ub`: one floating-point formula that both `cell_bounds` and `index` use, so a point lies
in the closed box of its own cell exactly. `index(v)` is the last cell with `f(i) <= v`, i.e. cells
are half-open `[f(i), f(i + 1))`, the last one closed on non-periodic spaces: a point lies in
exactly one cell and `index` is monotone in the point. Boxes become sets of cells by one of three
rules (`box_bdd`): the cells holding a point of the box, the cells whose closed box meets it
(avoided sets), or the cells inside it.

Methods are named by what they map: `bits_of_point`, `index_of_bits`, `box_of_bits`, `box_bdd`,
`code_of_index`, `index_of_code`. The abbreviations of earlier releases (`pt2bv`, `bv2index`,
`bv2box`, `box2bdd`) remain as aliases.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from redax.core.bdd import Manager, Node
from redax.core.bitvec import IntervalBDDs, code_bdd, from_bits, gray, to_bits, ungray
from redax.errors import OutOfDomainError, PrecisionError, SpaceError

Box = tuple[float, float]


def _ceil_log2(n: int) -> int:
    return 0 if n <= 1 else int(math.ceil(math.log2(n)))


class Space(ABC):
    """A finite space whose elements are named by bit-vectors, most significant bit first."""

    periodic: bool = False
    dynamic: ClassVar[bool] = False

    # -- precision ---------------------------------------------------------------------------
    @property
    @abstractmethod
    def num_bits(self) -> int | None:
        """The fixed number of bits, or None when the precision is chosen per interface."""

    def resolve_bits(self, nbits: int | None) -> int:
        """Check a requested precision and return it (the fixed one when `nbits` is None)."""
        fixed = self.num_bits
        if fixed is None:
            if nbits is None:
                raise PrecisionError(f"{self!r} has dynamic precision: give the number of bits")
            if not 0 <= int(nbits) <= 62:
                raise PrecisionError(f"{self!r}: precision must be in 0..62 bits, got {nbits}")
            return int(nbits)
        if nbits is not None and int(nbits) != fixed:
            raise PrecisionError(f"{self!r} has exactly {fixed} bits, not {nbits}")
        return fixed

    @abstractmethod
    def ncells(self, nbits: int | None = None) -> int:
        """Number of elements of the space at a precision."""

    # -- points ------------------------------------------------------------------------------
    @abstractmethod
    def index(self, values: np.ndarray | float, nbits: int | None = None, name: str = "value"
              ) -> np.ndarray:
        """Element index of each value; `OutOfDomainError` naming `name` outside the space."""

    @abstractmethod
    def contains(self, values: np.ndarray | float) -> np.ndarray:
        """Whether each value lies in the space (where `index` does not raise)."""

    def quantize(self, values: np.ndarray | float, nbits: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """`(index(v), contains(v))` of each value, without raising: index 0 outside the space.

        The one quantizer of points: the abstraction's sets (`box_bdd`, `cell_bounds`) and the
        policies that refine a controller (`controllers.ControllerPolicy`) use this formula."""
        n = self.resolve_bits(nbits)
        v = np.asarray(values, dtype=float)
        inside = self.contains(v)
        anchor = self.cell_bounds(np.int64(0), n)[0]  # a value of the first cell
        return np.where(inside, self.index(np.where(inside, v, anchor), n), 0), inside

    def _code_of_index(self, idx: np.ndarray, nbits: int) -> np.ndarray:
        return idx

    def _index_of_code(self, code: np.ndarray, nbits: int) -> np.ndarray:
        return code

    def code_of_index(self, idx: np.ndarray | int, nbits: int | None = None) -> np.ndarray:
        """The code (bit-vector as an integer) of each element index."""
        n = self.resolve_bits(nbits)
        return self._code_of_index(np.asarray(idx, dtype=np.int64), n)

    def index_of_code(self, code: np.ndarray | int, nbits: int | None = None) -> np.ndarray:
        """The element index of each code (inverse of `code_of_index`; an unused code of a
        fixed space gives an index outside 0..ncells-1)."""
        n = self.resolve_bits(nbits)
        return self._index_of_code(np.asarray(code, dtype=np.int64), n)

    def codes(self, values: np.ndarray | float, nbits: int | None = None, name: str = "value"
              ) -> np.ndarray:
        """The code (bit-vector as an integer) of each value."""
        n = self.resolve_bits(nbits)
        return self._code_of_index(self.index(values, n, name), n)

    def bits_of_point(self, value: float, nbits: int | None = None, name: str = "value"
              ) -> tuple[bool, ...]:
        """The bit-vector of the cell (or point) that contains `value`."""
        n = self.resolve_bits(nbits)
        return tuple(bool(b) for b in to_bits(self.codes(value, n, name), n).reshape(-1))

    def index_of_bits(self, bv: tuple[bool, ...] | list[bool]) -> int:
        """Index of the element named by a full-precision bit-vector."""
        n = len(bv)
        idx = int(self._index_of_code(np.asarray(from_bits(bv) if n else 0, dtype=np.int64), n))
        if idx >= self.ncells(n):
            raise OutOfDomainError(f"bit-vector {tuple(bv)} is an unused code of {self!r}")
        return idx

    @abstractmethod
    def box_of_bits(self, bv: tuple[bool, ...] | list[bool]) -> Box:
        """The box (interval) named by a bit-vector."""

    @abstractmethod
    def cell_bounds(self, idx: np.ndarray | int | np.integer, nbits: int | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper ends of the elements with indices `idx` (vectorized)."""

    # -- sets --------------------------------------------------------------------------------
    @abstractmethod
    def index_ranges(self, box: Box, nbits: int, inner: bool, clip: bool, name: str,
                     closed: bool = False) -> list[tuple[int, int]]:
        """The element indices whose cells lie inside a box (`inner`), whose closed boxes meet
        it (`closed`), or that hold one of its points (neither: half-open cells)."""

    def intervals(self, mgr: Manager, bits: list[str]) -> IntervalBDDs:
        """The memo of code intervals over `bits` in this space's code (`ranges_bdd` uses it)."""
        return IntervalBDDs(mgr, bits, use_gray=self.periodic)

    def _code_ranges(self, ranges: list[tuple[int, int]], nbits: int) -> list[tuple[int, int]]:
        """Index ranges as ranges of the positions that `intervals` encodes."""
        return ranges

    def ranges_bdd(self, mgr: Manager, bits: list[str], ranges: list[tuple[int, int]],
                   intervals: IntervalBDDs | None = None) -> Node:
        """BDD over `bits` of the elements with indices in the `ranges` (inclusive); pass the
        same `intervals(mgr, bits)` to many calls to share their sub-interval BDDs."""
        memo = self.intervals(mgr, bits) if intervals is None else intervals
        out = mgr.false
        for lo, hi in self._code_ranges(ranges, len(bits)):
            out |= memo(lo, hi)
        return out

    def box_bdd(self, mgr: Manager, name: str, box: Box, nbits: int | None = None,
                inner: bool = False, clip: bool = False, closed: bool = False) -> Node:
        """BDD over `name`'s bits of the cells of the closed box `box`, by one of three rules:

        - default: the cells holding a point of the box (half-open cells `[face_i, face_i+1)`,
          the last one closed): what a point in the box can be quantized to;
        - `closed`: the cells whose closed box meets the box, also those touching it at a face
          from below (for avoided sets: obstacles, unsafe regions);
        - `inner`: the cells whose closed box lies inside the box (targets, sample inputs).

        A box reaching outside a bounded space raises `OutOfDomainError` unless `clip` is set.
        Costs O(nbits) BDD operations: the set is built from index intervals, not cell by cell.
        """
        n = self.resolve_bits(nbits)
        ranges = self.index_ranges((float(box[0]), float(box[1])), n, inner, clip, name, closed)
        return self.ranges_bdd(mgr, mgr.bits(name, n), ranges)

    # -- the earlier, abbreviated names (kept for code written against them) ------------------
    def pt2bv(self, value: float, nbits: int | None = None, name: str = "value"
              ) -> tuple[bool, ...]:
        """Alias of `bits_of_point`."""
        return self.bits_of_point(value, nbits, name)

    def bv2index(self, bv: tuple[bool, ...] | list[bool]) -> int:
        """Alias of `index_of_bits`."""
        return self.index_of_bits(bv)

    def bv2box(self, bv: tuple[bool, ...] | list[bool]) -> Box:
        """Alias of `box_of_bits`."""
        return self.box_of_bits(bv)

    def box2bdd(self, mgr: Manager, name: str, box: Box, nbits: int | None = None,
                inner: bool = False, clip: bool = False, closed: bool = False) -> Node:
        """Alias of `box_bdd`."""
        return self.box_bdd(mgr, name, box, nbits, inner, clip, closed)

    def space_bdd(self, mgr: Manager, name: str, nbits: int | None = None) -> Node:
        """BDD of every valid code of `name` at a precision (unused codes excluded)."""
        n = self.resolve_bits(nbits)
        m = self.ncells(n)
        if m == 1 << n:
            return mgr.true
        return self.ranges_bdd(mgr, mgr.bits(name, n), [(0, m - 1)])

    def point_bdd(self, mgr: Manager, name: str, value: float, nbits: int | None = None) -> Node:
        """BDD of the one cell containing `value`."""
        n = self.resolve_bits(nbits)
        return code_bdd(mgr, mgr.bits(name, n), int(self.codes(value, n, name).reshape(-1)[0]))


# ---------------------------------------------------------------------------------------------
class _Interval(Space):
    """Shared arithmetic of the covers of an interval [lb, ub] by equal cells."""

    lb: float
    ub: float
    periodic: bool

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lb) and math.isfinite(self.ub)) or not self.lb < self.ub:
            raise SpaceError(
                f"{type(self).__name__} needs finite lb < ub, got [{self.lb}, {self.ub}]"
            )

    @property
    def period(self) -> float:
        return self.ub - self.lb

    def _t(self, v: np.ndarray, m: int) -> np.ndarray:
        """Continuous cell coordinate: (v - lb) / (ub - lb) * m (monotone in v)."""
        return (v - self.lb) / (self.ub - self.lb) * m

    def faces(self, idx: np.ndarray | int, m: int) -> np.ndarray:
        """Face i of the cover by m cells: `min(lb + i * ((ub - lb) / m), ub)`, exactly ub at
        i = m, and one period further per turn past m on periodic covers.

        The one formula of both `cell_bounds` and `index`. It is non-decreasing in i, and at
        m = 2^n the faces of a coarser precision are faces of the finer one (the division is
        exact), so a prefix of a bit-vector names the union of the finer cells below it.
        """
        i = np.asarray(idx, dtype=np.int64)
        if i.size and 0 <= i.min() and i.max() < m:  # no turns: skip the integer division
            return np.minimum(self.lb + i * (self.period / m), self.ub)[()]
        turns, k = np.divmod(i, m)
        face = np.minimum(self.lb + k * (self.period / m), self.ub) + turns * self.period
        return np.where(i == m, self.ub, face)[()]

    def _last_face(self, v: np.ndarray, m: int) -> np.ndarray:
        """The largest i in 0..m with `faces(i) <= v`, for v in [lb, ub]: the float guess
        floor(t(v)), checked against the faces and bisected where it is off."""
        guess = np.clip(np.floor(self._t(v, m)), 0, m).astype(np.int64)
        nxt = np.minimum(guess + 1, m)
        ok = (self.faces(guess, m) <= v) & ((guess == m) | (self.faces(nxt, m) > v))
        if np.all(ok):
            return guess
        lo = np.where(ok, guess, 0)  # invariant: faces(lo) <= v < faces(hi) (or hi = m + 1)
        hi = np.where(ok, guess + 1, m + 1)
        while np.any(hi - lo > 1):
            mid = lo + (hi - lo) // 2
            below = self.faces(np.minimum(mid, m), m) <= v
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return lo

    def _wrap(self, v: np.ndarray) -> np.ndarray:
        """v moved into [lb, ub) by whole periods; values already there are kept exactly."""
        inside = (v >= self.lb) & (v < self.ub)
        w = self.lb + np.mod(v - self.lb, self.period)
        w = np.where(w >= self.ub, np.nextafter(self.ub, self.lb), w)
        return np.where(inside, v, w)

    def contains(self, values):
        """Finite values, inside [lb, ub] unless the cover is periodic (which wraps them)."""
        v = np.asarray(values, dtype=float)
        return np.isfinite(v) & (self.periodic | ((v >= self.lb) & (v <= self.ub)))

    def _check_values(self, v: np.ndarray, name: str) -> None:
        if not np.all(np.isfinite(v)):
            raise OutOfDomainError(f"{name} = {v[~np.isfinite(v)][:3].tolist()} is not finite")
        if not self.periodic:
            bad = ~self.contains(v)
            if np.any(bad):
                raise OutOfDomainError(
                    f"{name} = {v[bad][:3].tolist()} lies outside [{self.lb}, {self.ub}]"
                )

    def index(self, values, nbits=None, name="value"):
        """The cell i with `faces(i) <= v <= faces(i + 1)` (the highest one on a face), after
        wrapping on periodic covers: v lies in the closed box `cell_bounds(i)`, exactly."""
        n = self.resolve_bits(nbits)
        m = self.ncells(n)
        v = np.asarray(values, dtype=float)
        self._check_values(v, name)
        if self.periodic:
            v = self._wrap(v)
        return np.minimum(self._last_face(v, m), m - 1)

    def cell_bounds(self, idx, nbits=None):
        """`(faces(i), faces(i + 1))` (past the last cell of a periodic cover: a period on)."""
        m = self.ncells(self.resolve_bits(nbits))
        i = np.asarray(idx, dtype=np.int64)
        return self.faces(i, m), self.faces(i + 1, m)

    def box_of_bits(self, bv):
        lo, hi = self.cell_bounds(self.index_of_bits(bv), len(bv))
        return float(lo), float(hi)

    def _first_face(self, a: float, m: int) -> int:
        """The smallest i in 0..m with `faces(i) >= a`, for a in [lb, ub]."""
        if a <= self.lb:
            return 0
        return int(self._last_face(np.nextafter(a, -math.inf), m)) + 1

    def _piece(self, a: float, b: float, m: int, inner: bool, closed: bool
               ) -> list[tuple[int, int]]:
        """The cells of a box lb <= a <= b <= ub, within 0..m-1: inside it (`inner`), whose
        closed box meets it (`closed`), or holding one of its points (half-open cells)."""
        # cells i <= last_b start at or below b
        last_b = int(self._last_face(np.asarray(b, dtype=np.float64), m))
        if inner:
            lo, hi = self._first_face(a, m), last_b - 1
        elif closed:
            lo, hi = max(self._first_face(a, m) - 1, 0), min(last_b, m - 1)
        else:
            lo, hi = min(int(self._last_face(np.asarray(a, dtype=np.float64), m)), m - 1), \
                min(last_b, m - 1)
        if self.periodic and not inner:  # ub and lb are one point of the circle
            extra = [(0, 0)] if b == self.ub else []
            extra += [(m - 1, m - 1)] if closed and a == self.lb else []
            return ([(lo, hi)] if lo <= hi else []) + extra
        return [(lo, hi)] if lo <= hi else []

    def index_ranges(self, box, nbits, inner, clip, name, closed=False):
        a, b = box
        m = self.ncells(nbits)
        if not (math.isfinite(a) and math.isfinite(b)):
            if self.periodic or not clip:
                raise OutOfDomainError(f"box of {name} [{a}, {b}] is not finite")
        if self.periodic:
            from fractions import Fraction  # here: fractions pulls decimal

            # b < a writes a wrap-around box; b - a >= ub - lb (exactly) covers the circle
            if b >= a and Fraction(b) - Fraction(a) >= Fraction(self.ub) - Fraction(self.lb):
                return [(0, m - 1)]
            a_w, b_w = (float(self._wrap(np.float64(x))) for x in (a, b))
            if b_w >= a_w:
                return self._piece(a_w, b_w, m, inner, closed)
            return (self._piece(a_w, self.ub, m, inner, closed)
                    + self._piece(self.lb, b_w, m, inner, closed))
        if b < a:
            raise OutOfDomainError(f"box of {name} [{a}, {b}] is empty (lower end above upper end)")
        if a < self.lb or b > self.ub:
            if not clip:
                raise OutOfDomainError(
                    f"box of {name} [{a}, {b}] reaches outside the space [{self.lb}, {self.ub}]"
                )
            a, b = max(a, self.lb), min(b, self.ub)
            if b < a:
                return []
        return self._piece(a, b, m, inner, closed)


@dataclass(frozen=True)
class DynamicCover(_Interval):
    """[lb, ub] split into 2^n equal cells by n bits; periodic covers use Gray code."""

    lb: float
    ub: float
    periodic: bool = False
    dynamic: ClassVar[bool] = True

    @property
    def num_bits(self) -> None:
        return None

    def ncells(self, nbits=None):
        return 1 << self.resolve_bits(nbits)

    def _code_of_index(self, idx, nbits):
        return gray(idx) if self.periodic else idx

    def _index_of_code(self, code, nbits):
        return ungray(code, nbits) if self.periodic else code


@dataclass(frozen=True)
class FixedCover(_Interval):
    """[lb, ub] split into `bins` equal cells, encoded in ceil(log2 bins) bits.

    Periodic fixed covers use a cyclic Gray code: cell i < bins/2 gets gray(i) and cell
    i >= bins/2 gets gray(i + 2^n - bins), so cells 0 and bins-1 are neighbours too. That needs
    an even number of bins.
    """

    lb: float
    ub: float
    bins: int
    periodic: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if int(self.bins) != self.bins or self.bins < 1:
            raise SpaceError(f"FixedCover needs a positive whole number of bins, got {self.bins}")
        if self.periodic and self.bins % 2 and self.bins > 1:
            raise SpaceError(
                f"a periodic FixedCover needs an even number of bins for a cyclic Gray code, "
                f"got {self.bins}"
            )

    @property
    def num_bits(self) -> int:
        return _ceil_log2(self.bins)

    def ncells(self, nbits=None):
        self.resolve_bits(nbits)
        return self.bins

    def _shift(self, n: int) -> int:
        return (1 << n) - self.bins

    def _code_of_index(self, idx, nbits):
        if not self.periodic:
            return idx
        j = np.where(idx < self.bins // 2, idx, idx + self._shift(nbits))
        return gray(j)

    def _index_of_code(self, code, nbits):
        if not self.periodic:
            return code
        j = ungray(code, nbits)
        half, shift = self.bins // 2, self._shift(nbits)
        inner_gap = (j >= half) & (j < half + shift)
        return np.where(j < half, j, np.where(inner_gap, self.bins + j, j - shift))

    def _code_ranges(self, ranges, nbits):
        """Periodic: cells from bins/2 on sit `_shift` positions further in the Gray cycle."""
        if not self.periodic:
            return ranges
        half, shift = self.bins // 2, self._shift(nbits)
        pieces: list[tuple[int, int]] = []
        for lo, hi in ranges:
            if lo < half:
                pieces.append((lo, min(hi, half - 1)))
            if hi >= half:
                pieces.append((max(lo, half) + shift, hi + shift))
        return pieces

    def box_of_bits(self, bv):
        if len(bv) != self.num_bits:
            raise PrecisionError(
                f"{self!r} names cells with exactly {self.num_bits} bits, got {len(bv)}"
            )
        return super().box_of_bits(bv)


@dataclass(frozen=True)
class EmbeddedGrid(Space):
    """`num` evenly spaced points lb, lb + s, ..., ub of the reals, indexed 0..num-1 in binary."""

    num: int
    lb: float
    ub: float

    def __post_init__(self) -> None:
        if int(self.num) != self.num or self.num < 1:
            raise SpaceError(
                f"EmbeddedGrid needs a positive whole number of points, got {self.num}"
            )
        if not (math.isfinite(self.lb) and math.isfinite(self.ub)) or self.lb > self.ub:
            raise SpaceError(f"EmbeddedGrid needs finite lb <= ub, got [{self.lb}, {self.ub}]")
        if self.num > 1 and self.lb == self.ub:
            raise SpaceError(f"EmbeddedGrid of {self.num} points needs lb < ub")

    @property
    def num_bits(self) -> int:
        return _ceil_log2(self.num)

    def ncells(self, nbits=None):
        self.resolve_bits(nbits)
        return self.num

    @property
    def step(self) -> float:
        return (self.ub - self.lb) / (self.num - 1) if self.num > 1 else 0.0

    def point(self, idx: np.ndarray | int) -> np.ndarray:
        """Point i: `lb + i * step`, exactly ub at i = num - 1 (as `np.linspace`)."""
        i = np.asarray(idx, dtype=np.int64)
        return np.where(i == self.num - 1, self.ub, self.lb + i * self.step)[()]

    @property
    def points(self) -> np.ndarray:
        """All points of the grid, in index order."""
        return self.point(np.arange(self.num))

    def _tol(self) -> float:
        return 1e-9 * max(abs(self.lb), abs(self.ub), self.step, 1.0)

    def contains(self, values):
        """Finite values within a tolerance of [lb, ub] (they round to the nearest point)."""
        v = np.asarray(values, dtype=float)
        tol = self._tol()
        return np.isfinite(v) & (v >= self.lb - tol) & (v <= self.ub + tol)

    def index(self, values, nbits=None, name="value"):
        self.resolve_bits(nbits)
        v = np.asarray(values, dtype=float)
        bad = ~self.contains(v)
        if np.any(bad):
            raise OutOfDomainError(
                f"{name} = {v[bad][:3].tolist()} lies outside the grid [{self.lb}, {self.ub}]"
            )
        if self.num == 1:
            return np.zeros(v.shape, dtype=np.int64)
        return np.clip(np.rint((v - self.lb) / self.step), 0, self.num - 1).astype(np.int64)

    def cell_bounds(self, idx, nbits=None):
        p = self.point(idx)
        return p, p

    def box_of_bits(self, bv):
        p = float(self.point(self.index_of_bits(bv)))
        return p, p

    def index_ranges(self, box, nbits, inner, clip, name, closed=False):
        a, b = box
        if b < a:
            raise OutOfDomainError(f"box of {name} [{a}, {b}] is empty (lower end above upper end)")
        tol = self._tol()
        if (a < self.lb - tol or b > self.ub + tol) and not clip:
            raise OutOfDomainError(
                f"box of {name} [{a}, {b}] reaches outside the grid [{self.lb}, {self.ub}]"
            )
        if self.num == 1:
            return [(0, 0)] if a - tol <= self.lb <= b + tol else []
        lo = max(math.ceil((a - self.lb) / self.step - 1e-9), 0)
        hi = min(math.floor((b - self.lb) / self.step + 1e-9), self.num - 1)
        return [(lo, hi)] if lo <= hi else []


@dataclass(frozen=True)
class DiscreteSet(Space):
    """The integers 0..n-1 in ceil(log2 n) bits; `values`, if given, names the value of each
    element (a control's unevenly spaced values, `redax.pipeline.system.Control`).

    The space stays index-based (`points`, `index`, `contains`, the codes and the boxes are
    those of the indices 0..n-1); `values` only says what a controller hands back for an
    element (`value_of_index`)."""

    n: int
    values: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if int(self.n) != self.n or self.n < 1:
            raise SpaceError(f"DiscreteSet needs a positive whole size, got {self.n}")
        if self.values is None:
            return
        try:
            vals = tuple(float(v) for v in self.values)
        except (TypeError, ValueError) as exc:
            raise SpaceError(f"DiscreteSet values must be numbers, got {self.values!r}") from exc
        if len(vals) != self.n:
            raise SpaceError(f"DiscreteSet({self.n}) needs {self.n} values, got {len(vals)}: "
                             f"{list(vals)}")
        if not all(math.isfinite(v) for v in vals) or len(set(vals)) != len(vals):
            raise SpaceError(f"DiscreteSet values must be distinct and finite, got {list(vals)}")
        object.__setattr__(self, "values", vals)

    def __repr__(self) -> str:
        extra = "" if self.values is None else f", values={self.values!r}"
        return f"DiscreteSet(n={self.n!r}{extra})"

    def value_of_index(self, idx: np.ndarray | int) -> np.ndarray:
        """The value of each element index: `values[idx]`, or the index itself (as a float)
        without values."""
        i = np.asarray(idx, dtype=np.int64)
        flat = np.atleast_1d(i)
        bad = flat[(flat < 0) | (flat >= self.n)]
        if len(bad):
            raise OutOfDomainError(f"element indices {bad[:3].tolist()} are outside "
                                   f"0..{self.n - 1}")
        return i.astype(float) if self.values is None else np.asarray(self.values)[i]

    def index_of_value(self, values: np.ndarray | float, name: str = "value") -> np.ndarray:
        """The element index of each value (inverse of `value_of_index`; `index` without
        values); `OutOfDomainError` naming `name` for a value that is not one of them."""
        if self.values is None:
            return self.index(values, name=name)
        v = np.asarray(values, dtype=float)
        hit = v[..., None] == np.asarray(self.values)
        ok = hit.any(axis=-1)
        if not np.all(ok):
            raise OutOfDomainError(f"{name} = {np.atleast_1d(v)[~np.atleast_1d(ok)][:3].tolist()}"
                                   f" is not one of the values {list(self.values)}")
        return np.argmax(hit, axis=-1).astype(np.int64)

    @property
    def num_bits(self) -> int:
        return _ceil_log2(self.n)

    def ncells(self, nbits=None):
        self.resolve_bits(nbits)
        return self.n

    @property
    def points(self) -> np.ndarray:
        return np.arange(self.n, dtype=float)

    def contains(self, values):
        """The integers 0..n-1 (as floats or ints)."""
        v = np.asarray(values, dtype=float)
        return np.isfinite(v) & (v == np.round(v)) & (v >= 0) & (v <= self.n - 1)

    def index(self, values, nbits=None, name="value"):
        self.resolve_bits(nbits)
        v = np.asarray(values, dtype=float)
        bad = ~self.contains(v)
        if np.any(bad):
            raise OutOfDomainError(
                f"{name} = {v[bad][:3].tolist()} is not an integer in 0..{self.n - 1}"
            )
        return v.astype(np.int64)

    def cell_bounds(self, idx, nbits=None):
        p = np.asarray(idx, dtype=float)
        return p, p

    def box_of_bits(self, bv):
        k = float(self.index_of_bits(bv))
        return k, k

    def index_ranges(self, box, nbits, inner, clip, name, closed=False):
        a, b = box
        if b < a:
            raise OutOfDomainError(f"box of {name} [{a}, {b}] is empty (lower end above upper end)")
        if (a < 0 or b > self.n - 1) and not clip:
            raise OutOfDomainError(f"box of {name} [{a}, {b}] reaches outside 0..{self.n - 1}")
        lo, hi = max(math.ceil(a), 0), min(math.floor(b), self.n - 1)
        return [(lo, hi)] if lo <= hi else []
