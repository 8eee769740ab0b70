"""Merging sampled boxes into one BDD: the shared refinement of many samples, fast.

Sample j is `S_j = I_j & O_j` with `I_j` a product of input index ranges and `O_j` a non-empty
product of output index ranges. Their shared refinement is

    refine_all(S_j) = (OR_j I_j) & AND_j (I_j => O_j).

- `merge_tree` builds it with two balanced trees of BDD operations over memoized range BDDs.
- `merge_table` computes, per fine input cell, the intersection of the output ranges of the
  samples that cover it in numpy (`np.maximum.at` / `np.minimum.at`), then, per output, builds
  the BDD of that output's table bottom-up by Shannon expansion over the input bits, one `ite`
  per distinct sub-table (a multi-terminal diagram whose leaves are range BDDs of that output),
  and conjoins the outputs' BDDs.

Both give the same BDD (BDDs are canonical). A fine cell whose covering samples have disjoint
output ranges (shared refinability fails: an unsound over-approximation) blocks; both report
whether that happened.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from redax.bdd import Manager, Node
from redax.samplers import Axis

MAX_TABLE_BITS = 24
_BIG = np.int64(1) << 40


def _split(lo: int, hi: int, m: int) -> list[tuple[int, int]]:
    return [(lo, hi)] if hi < m else [(lo, m - 1), (0, hi - m)]


def balanced(items: list[Node], op: Callable[[Node, Node], Node], unit: Node) -> Node:
    """Fold an associative operation as a balanced tree."""
    if not items:
        return unit
    while len(items) > 1:
        nxt = [op(items[k], items[k + 1]) for k in range(0, len(items) - 1, 2)]
        if len(items) % 2:
            nxt.append(items[-1])
        items = nxt
    return items[0]


class RangeBDDs:
    """Memoized BDDs of index ranges `lo..hi` (cyclic on periodic covers) of one variable,
    sharing their sub-interval BDDs (`Space.intervals`)."""

    def __init__(self, mgr: Manager, axis: Axis) -> None:
        self.mgr, self.axis = mgr, axis
        self.bits = mgr.bits(axis.name, axis.bits)
        self.memo: dict[tuple[int, int], Node] = {}
        self.intervals = axis.space.intervals(mgr, self.bits)

    def __call__(self, lo: int, hi: int) -> Node:
        key = (lo, hi)
        node = self.memo.get(key)
        if node is None:
            pieces = _split(lo, hi, self.axis.ncells)
            node = self.axis.space.ranges_bdd(self.mgr, self.bits, pieces, self.intervals)
            self.memo[key] = node
        return node


def product_bdds(mgr: Manager, axes: Sequence[Axis], lo: np.ndarray, hi: np.ndarray
                 ) -> list[Node]:
    """Per row, the conjunction over the variables of its range BDDs (memoized per row)."""
    if not axes:
        return [mgr.true] * len(lo)
    rows, inverse = unique_rows(np.concatenate([lo, hi], axis=1))
    k = len(axes)
    ranges = [RangeBDDs(mgr, a) for a in axes]
    distinct = []
    for row in rows.tolist():
        node = mgr.true
        for v in range(k):
            node = node & ranges[v](row[v], row[k + v])
        distinct.append(node)
    return [distinct[i] for i in inverse.reshape(-1)]


def merge_tree(mgr: Manager, ins: Sequence[Axis], outs: Sequence[Axis], in_lo: np.ndarray,
               in_hi: np.ndarray, out_lo: np.ndarray, out_hi: np.ndarray
               ) -> tuple[Node, bool]:
    """`(OR I_j) & AND (I_j => O_j)` by balanced trees; also whether some accepted input has
    no output left (a shared refinability violation, where the result blocks)."""
    i_nodes = product_bdds(mgr, ins, in_lo, in_hi)
    o_nodes = product_bdds(mgr, outs, out_lo, out_hi)
    accepted = balanced(list(i_nodes), lambda x, y: x | y, mgr.false)
    implied = balanced([~i | o for i, o in zip(i_nodes, o_nodes, strict=True)],
                       lambda x, y: x & y, mgr.true)
    pred = accepted & implied
    obits = mgr.bits_of([a.name for a in outs])
    gap = accepted & ~mgr.exist(obits, pred) if obits else mgr.false
    return pred, gap != mgr.false


def table_fits(ins: Sequence[Axis], outs: Sequence[Axis], out_lo: np.ndarray,
               out_hi: np.ndarray) -> bool:
    """Whether `merge_table` applies: a small enough input code space, and periodic output
    ranges either full or shorter than half a turn (their intersections are then ranges)."""
    if sum(a.bits for a in ins) > MAX_TABLE_BITS:
        return False
    for w, a in enumerate(outs):
        if a.periodic:
            span = out_hi[:, w] - out_lo[:, w] + 1
            if np.any((span < a.ncells) & (2 * span >= a.ncells)):
                return False
    return True


def _cover(ins: Sequence[Axis], in_lo: np.ndarray, in_hi: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """All (sample, fine cell) pairs: sample ids and flat cell indices (C order over ins)."""
    n = len(in_lo)
    m = [a.ncells for a in ins]
    strides = [math.prod(m[v + 1:]) for v in range(len(ins))]
    length = in_hi - in_lo + 1
    count = np.prod(length, axis=1) if len(ins) else np.ones(n, np.int64)
    sid = np.repeat(np.arange(n), count)
    base = in_lo @ np.array(strides, dtype=np.int64) if len(ins) else np.zeros(n, np.int64)
    flat = base[sid]
    varying = [v for v in range(len(ins)) if np.any(length[:, v] > 1)]
    if varying:
        r = np.arange(len(sid), dtype=np.int64) - np.repeat(np.cumsum(count) - count, count)
        for v in reversed(varying):
            r, digit = np.divmod(r, length[sid, v])
            if ins[v].periodic:  # lo + digit < 2m: wrap by one subtraction
                digit = np.where(in_lo[sid, v] + digit >= m[v], digit - m[v], digit)
            flat += digit * strides[v]
    return sid, flat


def unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`np.unique(rows, axis=0, return_inverse=True)` for small integers, through one int64
    key per row (much faster than sorting rows), ranked without sorting when the keys are
    dense (at most 4 per row)."""
    if rows.shape[1] == 0 or len(rows) == 0:
        distinct, inverse = np.unique(rows, axis=0, return_inverse=True)
        return distinct, inverse.reshape(-1)
    base = rows.min(axis=0)
    span = rows.max(axis=0) - base + 1
    if np.sum(np.log2(span.astype(float))) > 62:
        distinct, inverse = np.unique(rows, axis=0, return_inverse=True)
        return distinct, inverse.reshape(-1)
    key = np.zeros(len(rows), dtype=np.int64)
    for c in range(rows.shape[1]):
        key = key * span[c] + (rows[:, c] - base[c])
    size = int(np.prod(span.astype(float)))
    if size > 4 * len(rows):
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        return rows[first], inverse.reshape(-1)
    seen = np.zeros(size, dtype=bool)  # a dense key space: mark and rank, no sort
    seen[key] = True
    keys = np.flatnonzero(seen)
    inverse = (np.cumsum(seen) - 1)[key]
    cols = []
    for c in reversed(range(rows.shape[1])):
        keys, digit = np.divmod(keys, span[c])
        cols.append(digit + base[c])
    return np.stack(cols[::-1], axis=1).astype(rows.dtype), inverse


def _intersect(axis: Axis, sid: np.ndarray, flat: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               ncells: int) -> tuple[np.ndarray, np.ndarray]:
    """Per fine cell, the intersection of the output ranges of the samples covering it."""
    lo_s, hi_s = lo[sid], hi[sid]
    if axis.periodic:
        m = axis.ncells
        full = hi_s - lo_s + 1 >= m
        ref = np.zeros(ncells, dtype=np.int64)
        ref[flat[~full]] = lo_s[~full]
        shift = np.round((lo_s - ref[flat]) / m).astype(np.int64) * m
        lo_s = np.where(full, -_BIG, lo_s - shift)
        hi_s = np.where(full, _BIG, hi_s - shift)
    out_lo = np.full(ncells, -_BIG)
    out_hi = np.full(ncells, _BIG)
    np.maximum.at(out_lo, flat, lo_s)
    np.minimum.at(out_hi, flat, hi_s)
    if axis.periodic:
        m = axis.ncells
        full = out_lo == -_BIG
        shift = (out_lo // m) * m
        out_lo, out_hi = out_lo - shift, out_hi - shift
        full |= out_hi - out_lo + 1 >= m
        out_lo, out_hi = np.where(full, 0, out_lo), np.where(full, m - 1, out_hi)
    return out_lo, out_hi


def _code_order(mgr: Manager, ins: Sequence[Axis], table: np.ndarray, below: int
                ) -> tuple[np.ndarray, list[str]]:
    """Re-index a table over cell indices (C order over ins) by input codes (unused codes get
    leaf 0), flattened so that the last axis is the bit to expand first.

    Any expansion order gives the same BDD (`ite` is exact whatever the variable order); the
    cost is one `ite` per distinct sub-table, and an `ite` on a bit above level `below` (the
    deepest bit of the leaves) merges through the leaves' levels. So the bits below it go first,
    those on which the table rarely depends first (then the deepest first), and the bits above
    it last, deepest first.
    """
    shape = [a.ncells for a in ins]
    t = np.pad(table.reshape(shape).astype(np.int32),  # < 2^24 leaves: half the bytes to move
               [(0, 1)] * len(ins))  # a slab of zeros for unused codes
    gather = []
    for a in ins:
        codes = np.arange(1 << a.bits, dtype=np.int64)
        idx = np.asarray(a.space.index_of_code(codes, a.bits), dtype=np.int64)
        gather.append(np.where((idx >= 0) & (idx < a.ncells), idx, a.ncells))
    t = t[np.ix_(*gather)] if ins else t
    bits = [b for a in ins for b in mgr.bits(a.name, a.bits)]
    t = t.reshape((2,) * len(bits))
    halves = [t.reshape(1 << k, 2, -1) for k in range(len(bits))]  # views: bit k in the middle
    level = [mgr.level_of(b) for b in bits]
    same = [0 if level[k] < below else np.count_nonzero(h[:, 0] == h[:, 1])
            for k, h in enumerate(halves)]
    first = sorted(range(len(bits)), key=lambda k: (level[k] < below, -same[k], -level[k]))
    order = first[::-1]
    return t.transpose(order).reshape(-1), [bits[k] for k in order]


def _expand(mgr: Manager, ins: Sequence[Axis], leaves: np.ndarray, nodes: list[Node],
            below: int = -1) -> Node:
    """The BDD of a table over the fine input cells whose entries index `nodes` (BDDs over bits
    no deeper than level `below`): Shannon expansion bottom-up, one `ite` per distinct pair of
    different halves of each level (a pair of equal halves is that half's node)."""
    table, bits = _code_order(mgr, ins, leaves, below)
    ite = mgr.raw.ite  # the hot loop: one call per distinct sub-table
    for bit in reversed(bits):  # Shannon expansion on the last axis
        low, high = table[0::2], table[1::2]
        split = low != high
        n = len(nodes)
        uniq, inverse = np.unique(low[split].astype(np.int64) * n + high[split],
                                  return_inverse=True)
        var = mgr.var(bit)
        nodes = nodes + [ite(var, nodes[b], nodes[a])
                         for a, b in zip((uniq // n).tolist(), (uniq % n).tolist(), strict=True)]
        table = low.copy()
        table[split] = n + inverse.reshape(-1)
        used = np.zeros(len(nodes), dtype=bool)  # renumber the nodes still referenced
        used[table] = True
        keep = np.flatnonzero(used)
        rank = np.cumsum(used, dtype=np.int32) - 1
        table = rank[table]
        nodes = [nodes[k] for k in keep.tolist()]
    return nodes[int(table[0])]


def merge_table(mgr: Manager, ins: Sequence[Axis], outs: Sequence[Axis], in_lo: np.ndarray,
                in_hi: np.ndarray, out_lo: np.ndarray, out_hi: np.ndarray
                ) -> tuple[Node, bool]:
    """The same BDD as `merge_tree`, through tables over the fine input cells.

    The relation is a conjunction over the outputs: cell `i` goes to the product of the
    intersected ranges `[lo_w(i), hi_w(i)]`, so `F = AND_w R_w(i, o_w)` with one table and one
    expansion per output (a few thousand distinct leaves each, where the product of the ranges
    has one leaf per fine cell). Cells that no sample covers, or where some intersection is
    empty, are leaf 0 (false) in every table."""
    ncells = math.prod(a.ncells for a in ins)
    sid, flat = _cover(ins, in_lo, in_hi)
    covered = np.zeros(ncells, dtype=bool)
    covered[flat] = True
    cols = [_intersect(a, sid, flat, out_lo[:, w], out_hi[:, w], ncells)
            for w, a in enumerate(outs)]
    empty = np.zeros(ncells, dtype=bool)
    for lo, hi in cols:
        empty |= lo > hi
    live = covered & ~empty
    if not outs:
        return _expand(mgr, ins, live.astype(np.int64), [mgr.false, mgr.true]), False
    pred = mgr.true
    for axis, (lo, hi) in zip(outs, cols, strict=True):
        leaves = np.zeros(ncells, dtype=np.int64)
        nodes = [mgr.false]
        if live.any():
            distinct, inverse = unique_rows(np.stack([lo[live], hi[live]], axis=1))
            leaves[live] = inverse + 1
            ranges = RangeBDDs(mgr, axis)
            nodes += [ranges(a, b) for a, b in distinct.tolist()]
        below = max(mgr.level_of(b) for b in mgr.bits(axis.name, axis.bits))
        pred = pred & _expand(mgr, ins, leaves, nodes, below)
    return pred, bool((covered & empty).any())
