"""BDDs to dense numpy tables over a few variables (for figures and lookup tables).

`bits_table` expands a BDD over an ordered list of bits into a boolean array of 2^n entries by
Shannon expansion, memoized per (node, depth): the cost follows the number of BDD nodes met, not
the number of cells. `grid_table` turns such a table into one indexed by cell indices (undoing
Gray codes, dropping unused codes).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from redax.core.bdd import Manager, Node
from redax.core.spaces import Space
from redax.errors import PrecisionError

MAX_CELLS = 1 << 26


def bits_table(mgr: Manager, u: Node, bits: Sequence[str]) -> np.ndarray:
    """Boolean array of shape (2^len(bits),): entry `c` is u at the assignment whose code is c
    (bits most significant first). `u` must depend on no other bits.

    The expansion follows the manager's variable order (cofactors along the order stay small)
    and the result is transposed to the order of `bits`.
    """
    n = len(bits)
    if n > 26:
        raise PrecisionError(f"a dense table over {n} bits ({2 ** n} cells) is too large")
    extra = mgr.support(u) - set(bits)
    if extra:
        raise PrecisionError(f"the set depends on bits {sorted(extra)} outside the table")
    order = sorted(bits, key=mgr.level_of)
    flat = _expand(mgr, u, tuple(order), 0, {})
    if n == 0:
        return flat
    pos = {b: k for k, b in enumerate(order)}
    return flat.reshape((2,) * n).transpose([pos[b] for b in bits]).reshape(-1)


def _expand(mgr: Manager, v: Node, bits: tuple[str, ...], k: int,
            memo: dict[tuple[Node, int], np.ndarray]) -> np.ndarray:
    """Shannon expansion of `v` over bits[k:] (a plain function: a recursive closure holding
    nodes would be a reference cycle, which garbage collection may free after the manager)."""
    key = (v, k)
    hit = memo.get(key)
    if hit is not None:
        return hit
    size = 1 << (len(bits) - k)
    if v == mgr.true:
        out = np.ones(size, dtype=bool)
    elif v == mgr.false:
        out = np.zeros(size, dtype=bool)
    else:
        lo = _expand(mgr, mgr.let({bits[k]: False}, v), bits, k + 1, memo)
        hi = _expand(mgr, mgr.let({bits[k]: True}, v), bits, k + 1, memo)
        out = np.concatenate([lo, hi])
    memo[key] = out
    return out


def grid_table(mgr: Manager, u: Node, variables: Sequence[tuple[str, Space, int]]) -> np.ndarray:
    """Boolean array indexed by cell indices of `variables` [(name, space, bits), ...].

    Entry `[i_1, ..., i_k]` says whether the cell with those indices satisfies `u`; the BDD must
    depend on no other bits.
    """
    bits: list[str] = []
    shape_codes: list[int] = []
    for name, _space, nb in variables:
        bits += mgr.bits(name, nb)
        shape_codes.append(1 << nb)
    total = int(np.prod(shape_codes)) if shape_codes else 1
    if total > MAX_CELLS:
        raise PrecisionError(f"a dense table of {total} cells is too large (limit {MAX_CELLS})")
    table = bits_table(mgr, u, bits).reshape(shape_codes) if bits else np.array(u == mgr.true)
    for axis, (_name, space, nb) in enumerate(variables):
        m = space.ncells(nb)
        codes = np.asarray(space.code_of_index(np.arange(m), nb))
        table = np.take(table, codes, axis=axis)
    return table
