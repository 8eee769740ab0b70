"""BDDs to dense numpy tables over a few variables (for figures and lookup tables).

`bits_tables` expands BDDs over an ordered list of bits into boolean arrays of 2^n entries: it
exports their shared nodes once (`Manager.node_table`) and sweeps the manager's variable order
top down, keeping for each prefix of the code the node it reaches (the node's cofactors where
the node reads that bit, the node itself where it skips it). That is one numpy step per bit,
2^(n+1) entries in all per BDD, and no BDD operation. `grid_tables` turns such tables into
ones indexed by cell indices (undoing Gray codes, dropping unused codes).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from redax.core.bdd import Manager, Node, NodeTable
from redax.core.spaces import Space
from redax.errors import PrecisionError

MAX_CELLS = 1 << 26


def bits_table(mgr: Manager, u: Node, bits: Sequence[str]) -> np.ndarray:
    """Boolean array of shape (2^len(bits),): entry `c` is u at the assignment whose code is c
    (bits most significant first). `u` must depend on no other bits."""
    return bits_tables(mgr, [u], bits)[0]


def bits_tables(mgr: Manager, nodes: Sequence[Node], bits: Sequence[str]) -> list[np.ndarray]:
    """`bits_table` of each of `nodes`, from one export of their shared nodes (which also
    gives their support: no traversal per BDD)."""
    flats, perm = _sweeps(mgr, nodes, bits)
    n = len(bits)
    return [f.reshape((2,) * n).transpose(perm).reshape(-1) if n else f for f in flats]


def _sweeps(mgr: Manager, nodes: Sequence[Node], bits: Sequence[str]
            ) -> tuple[Iterator[np.ndarray], list[int]]:
    """The sweep of each node (`_References.sweep`, its code listing the bits in the manager's
    order, the first least significant) and the axes' permutation to the order of `bits`."""
    n = len(bits)
    if n > 26:
        raise PrecisionError(f"a dense table over {n} bits ({2 ** n} cells) is too large")
    order = sorted(bits, key=mgr.level_of)
    pos = {b: k for k, b in enumerate(order)}
    table = mgr.node_table({str(k): u for k, u in enumerate(nodes)})
    extra = {table.bits[v] for v in set(table.var)} - set(bits)
    if extra:
        raise PrecisionError(f"the set depends on bits {sorted(extra)} outside the table")
    refs = _References(table, [pos[table.bits[v]] for v in table.var])
    flats = (refs.sweep(table.roots[str(k)], n) for k in range(len(nodes)))
    return flats, [n - 1 - pos[b] for b in bits]


class _References:
    """The references of a `NodeTable` (row r >> 1, complemented when r & 1, row 0 true) as
    arrays indexed by reference: the position of the node's bit in the sweep (-1 for the
    constants) and its two cofactors, the complement pushed into them."""

    def __init__(self, table: NodeTable, positions: list[int]) -> None:
        n = 2 * (len(positions) + 1)
        dtype = np.int32 if n < 2**31 else np.int64
        self.pos = np.repeat(np.array([-1, *positions], dtype=np.int16), 2)
        self.low = np.empty(n, dtype=dtype)
        self.high = np.empty(n, dtype=dtype)
        for out, children in ((self.low, table.low), (self.high, table.high)):
            out[0:2] = (0, 1)
            out[2::2] = children
            out[3::2] = np.bitwise_xor(np.asarray(children, dtype=dtype), 1)

    def sweep(self, root: int, n: int) -> np.ndarray:
        """The value of `root` at every code of the n bits: after bit k the array holds, per
        k-bit code p, the reference reached; its cofactors go to p and p + 2^k where its node
        reads bit k, and the reference itself to both where it skips it."""
        cur = np.array([root], dtype=self.low.dtype)
        for k in range(n):
            pos = self.pos[cur]
            if pos.max() < 0:  # only constants left: the other bits change nothing
                cur = np.tile(cur, 1 << (n - k))
                break
            at = np.flatnonzero(pos == k)
            there = cur[at]
            nxt = np.concatenate([cur, cur])
            nxt[at], nxt[at + len(cur)] = self.low[there], self.high[there]
            cur = nxt
        return cur == 0


def grid_table(mgr: Manager, u: Node, variables: Sequence[tuple[str, Space, int]]) -> np.ndarray:
    """Boolean array indexed by cell indices of `variables` [(name, space, bits), ...].

    Entry `[i_1, ..., i_k]` says whether the cell with those indices satisfies `u`; the BDD must
    depend on no other bits.
    """
    return grid_tables(mgr, [u], variables)[0]


def grid_tables(mgr: Manager, nodes: Sequence[Node],
                variables: Sequence[tuple[str, Space, int]]) -> list[np.ndarray]:
    """`grid_table` of each of `nodes`, from one export of their shared nodes."""
    grid = _Grid(mgr, variables)
    if not grid.bits:
        return [np.array(u == mgr.true) for u in nodes]
    flats, perm = _sweeps(mgr, nodes, grid.bits)
    return [grid.cells(f, perm) for f in flats]


def grid_first(mgr: Manager, nodes: Sequence[Node],
               variables: Sequence[tuple[str, Space, int]]) -> np.ndarray:
    """Int array indexed by cell indices of `variables`: the index of the first of `nodes`
    true at the cell, -1 where none is (for nested sets B_0 ⊆ B_1 ⊆ ..., the cell's level)."""
    grid = _Grid(mgr, variables)
    if not grid.bits:
        hits = [k for k, u in enumerate(nodes) if u == mgr.true]
        return np.array(hits[0] if hits else -1, dtype=np.int32)
    flats, perm = _sweeps(mgr, nodes, grid.bits)
    first = np.full(1 << len(grid.bits), -1, dtype=np.int32)
    for k, flat in enumerate(flats):
        first[flat & (first < 0)] = k
    return grid.cells(first, perm)


class _Grid:
    """The bits of `variables` (name, space, bits), and the map from a sweep's table over
    their codes to the table over their cells (undoing Gray codes, dropping unused codes)."""

    def __init__(self, mgr: Manager, variables: Sequence[tuple[str, Space, int]]) -> None:
        self.bits: list[str] = []
        self.shape: list[int] = []
        for name, _space, nb in variables:
            self.bits += mgr.bits(name, nb)
            self.shape.append(1 << nb)
        total = int(np.prod(self.shape)) if self.shape else 1
        if total > MAX_CELLS:
            raise PrecisionError(f"a dense table of {total} cells is too large (limit "
                                 f"{MAX_CELLS})")
        self.codes = [np.asarray(space.code_of_index(np.arange(space.ncells(nb)), nb))
                      for _name, space, nb in variables]

    def cells(self, flat: np.ndarray, perm: list[int]) -> np.ndarray:
        table = flat.reshape((2,) * len(self.bits)).transpose(perm).reshape(self.shape)
        for axis, c in enumerate(self.codes):
            table = np.take(table, c, axis=axis)
        return table
