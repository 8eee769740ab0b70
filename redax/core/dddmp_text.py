"""A node table as the text of an ASCII DDDMP file, for an engine that imports DDDMP natively.

A `NodeTable` row k is `ite(bits[var], high, low)` with references `2 row + complemented`
(row 0 the constant true). DDDMP numbers the constant 1 and row k as node k + 1, and writes a
complemented reference as the negative node number, so the reference r is
`(-1)^(r & 1) ((r >> 1) + 1)`. Each node line is `id var then else`, the variable an index into
the support in level order. The numbers are written right-aligned in fixed-width fields (DDDMP
readers split on white space), digit by digit with numpy, a block of rows at a time: no Python
work per node.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import BinaryIO

import numpy as np
import numpy.typing as npt

from redax.errors import EngineError

BLOCK_ROWS = 1 << 20
"""Rows formatted at once (about 50 MB of text and digits)."""
_SPACE, _MINUS, _ZERO = ord(" "), ord("-"), ord("0")


def dddmp_references(refs: npt.ArrayLike) -> np.ndarray:
    """DDDMP node numbers of table references (negative where complemented)."""
    r = np.asarray(refs, dtype=np.int64)
    node = (r >> 1) + 1
    return np.where(r & 1, -node, node)


def _field_width(values: np.ndarray) -> int:
    """Characters that every value of `values` fits in, a sign and one leading space."""
    biggest = int(np.abs(values).max()) if len(values) else 0
    if biggest >= 2 ** 32:
        raise EngineError(f"a DDDMP field of {biggest} exceeds the 32-bit node numbers")
    return len(str(biggest)) + 2


def ascii_columns(columns: Sequence[np.ndarray], widths: Sequence[int]) -> bytes:
    """The rows of equal-length integer `columns` as lines of right-aligned fields."""
    n = len(columns[0])
    parts = []
    for col, width in zip(columns, widths, strict=True):
        v = np.abs(col).astype(np.uint32)
        chars = np.empty((n, width), np.uint8)
        first = np.full(n, width - 1, np.int64)  # the column of the first digit
        for k in range(width - 1, -1, -1):
            chars[:, k] = v % 10 + _ZERO
            v //= 10
            first[v > 0] = k - 1
        chars[np.arange(width)[None, :] < first[:, None]] = _SPACE
        neg = np.flatnonzero(col < 0)
        chars[neg, first[neg] - 1] = _MINUS
        parts.append(chars)
    parts.append(np.full((n, 1), ord("\n"), np.uint8))
    return np.hstack(parts).tobytes()


def write_dddmp(fh: BinaryIO, var: npt.ArrayLike, low: npt.ArrayLike, high: npt.ArrayLike,
                roots: Sequence[int], support: int) -> None:
    """Write the table's rows and the references `roots` as an ASCII DDDMP file to `fh`; the
    support variables are numbered 0 .. `support` - 1 in level order."""
    v = np.asarray(var, dtype=np.int64)
    n = len(v)
    ids = np.arange(2, n + 2, dtype=np.int64)
    then, other = dddmp_references(high), dddmp_references(low)
    widths = [_field_width(ids), _field_width(v), _field_width(then), _field_width(other)]
    order = " ".join(map(str, range(support)))
    head = [".ver DDDMP-2.0", ".mode A", ".varinfo 4", f".nnodes {n + 1}",
            f".nvars {support}", f".nsuppvars {support}", f".ids {order}", f".permids {order}",
            f".nroots {len(roots)}",
            ".rootids " + " ".join(map(str, dddmp_references(roots).tolist())), ".nodes",
            "1 T 0 0", ""]
    fh.write("\n".join(head).encode())
    for s in range(0, n, BLOCK_ROWS):
        e = min(n, s + BLOCK_ROWS)
        fh.write(ascii_columns([ids[s:e], v[s:e], then[s:e], other[s:e]], widths))
    fh.write(b".end\n")


def regular_then(low: npt.ArrayLike, high: npt.ArrayLike, roots: npt.ArrayLike
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same functions with every then-edge regular, as DDDMP and complement-edge engines
    keep them: row k is stored complemented, `ite(x, ~high, ~low)`, when its then-edge is
    complemented after the rows below are fixed, `flip[k] = (high_k & 1) ^ flip[high_k >> 1]`
    (the parity of the complements along the then-path to the constant). Pointer jumping finds
    every parity in log(depth) numpy passes. Returns `(low, high, roots)` as references to the
    stored rows (row 0, the constant, is never flipped)."""
    lo, hi = np.asarray(low, np.int64), np.asarray(high, np.int64)
    r = np.asarray(roots, np.int64)
    if not (hi & 1).any():  # as oxidd and CUDD write them
        return lo, hi, r
    n = len(hi) + 1
    flip = np.zeros(n, np.int64)  # parity of the then-path from row k (k = 0: the constant)
    nxt = np.zeros(n, np.int64)
    flip[1:], nxt[1:] = hi & 1, hi >> 1
    for _ in range(n.bit_length() + 1):  # flip[k] ^= flip[nxt[k]], nxt[k] jumps twice as far
        if not nxt.any():
            break
        flip ^= flip[nxt]
        nxt = nxt[nxt]
    else:
        raise EngineError("the node table's then-edges form a cycle: it is not children first")

    def fixed(refs: np.ndarray) -> np.ndarray:
        return refs ^ flip[refs >> 1]

    own = flip[1:]
    return fixed(lo) ^ own, fixed(hi) ^ own, fixed(r)
