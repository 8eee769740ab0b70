"""Bit-vector encodings and intervals of bit-vectors as BDDs.

Codes are unsigned integers written most significant bit first. Binary codes name a cell by its
index; reflected Gray codes `g(i) = i ^ (i >> 1)` make neighbouring cells differ in one bit, and
their prefixes are the Gray codes of the enclosing coarser cells:
`g_n(i) >> (n - k) = g_k(i >> (n - k))`.

`interval_bdd` builds the set `{code(i) : lo <= i <= hi}` directly from the comparator recursion on
the most significant bit, so it costs O(n) BDD operations for n bits, whatever the number of cells;
`IntervalBDDs` memoizes that recursion across many intervals over the same bits.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from redax.core.bdd import Manager, Node


def gray(i: np.ndarray | int) -> np.ndarray | int:
    """The reflected Gray code of index `i`."""
    return i ^ (i >> 1)


def ungray(g: np.ndarray | int, nbits: int) -> np.ndarray | int:
    """Inverse of `gray` for codes of `nbits` bits."""
    i = g
    shift = 1
    while shift < max(nbits, 1):
        i = i ^ (i >> shift)
        shift <<= 1
    return i


def to_bits(codes: np.ndarray | int, nbits: int) -> np.ndarray:
    """Codes -> boolean array of shape (..., nbits), most significant bit first."""
    codes = np.asarray(codes, dtype=np.int64)
    shifts = np.arange(nbits - 1, -1, -1, dtype=np.int64)
    return ((codes[..., None] >> shifts) & 1).astype(bool)


def from_bits(bits: Sequence[bool] | np.ndarray) -> np.ndarray | int:
    """Boolean array (..., nbits), most significant bit first -> codes."""
    b = np.asarray(bits, dtype=np.int64)
    n = b.shape[-1]
    weights = np.int64(1) << np.arange(n - 1, -1, -1, dtype=np.int64)
    out = (b * weights).sum(axis=-1)
    return int(out) if out.ndim == 0 else out


def interval_bdd(mgr: Manager, bits: Sequence[str], lo: int, hi: int, use_gray: bool = False
                 ) -> Node:
    """BDD over `bits` (MSB first) of the codes of the indices `lo..hi` (inclusive).

    With `use_gray` the code of index i is `gray(i)`, otherwise i itself. Indices are clamped to
    [0, 2^n - 1]; an empty range gives false.
    """
    return IntervalBDDs(mgr, bits, use_gray)(lo, hi)


class IntervalBDDs:
    """`interval_bdd` over fixed bits, memoized: the BDDs of many intervals share the BDDs of
    their sub-intervals on the lower bits, and each is built once.

    The comparator recursion on the most significant bit b of n bits, `half = 2^(n-1)`:
    `[lo, hi] = ite(b, [max(lo, half) - half, hi - half], [lo, min(hi, half - 1)])`, where the
    upper half of a reflected Gray code runs backwards (`[a, c] -> [half-1-c, half-1-a]`).
    """

    def __init__(self, mgr: Manager, bits: Sequence[str], use_gray: bool = False) -> None:
        self.mgr, self.bits, self.gray = mgr, tuple(bits), bool(use_gray)
        self.memo: dict[tuple[int, int, int], Node] = {}

    def __call__(self, lo: int, hi: int) -> Node:
        """The codes of the indices `lo..hi`, clamped to [0, 2^n - 1]."""
        top = (1 << len(self.bits)) - 1
        return self._interval(0, max(int(lo), 0), min(int(hi), top))

    def _interval(self, k: int, lo: int, hi: int) -> Node:
        """Codes of the indices lo..hi over bits[k:] (0 <= lo, hi < 2^(n-k))."""
        mgr = self.mgr
        n = len(self.bits) - k
        if lo > hi:
            return mgr.false
        if lo == 0 and hi == (1 << n) - 1:
            return mgr.true
        key = (k, lo, hi)
        node = self.memo.get(key)
        if node is None:
            half = 1 << (n - 1)
            low = self._interval(k + 1, lo, min(hi, half - 1)) if lo < half else mgr.false
            if hi >= half:
                a, c = max(lo, half) - half, hi - half
                if self.gray:
                    a, c = half - 1 - c, half - 1 - a
                high = self._interval(k + 1, a, c)
            else:
                high = mgr.false
            node = self.memo[key] = mgr.ite(mgr.var(self.bits[k]), high, low)
        return node


def code_bdd(mgr: Manager, bits: Sequence[str], code: int) -> Node:
    """The minterm over `bits` of one code."""
    n = len(bits)
    return mgr.cube({b: bool((code >> (n - 1 - k)) & 1) for k, b in enumerate(bits)})
