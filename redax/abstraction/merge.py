"""Merging sampled boxes into one BDD: the shared refinement of many samples, fast.

Sample j is `S_j = I_j & O_j` with `I_j` a product of input index ranges and `O_j` a non-empty
product of output index ranges. Their shared refinement is

    refine_all(S_j) = (OR_j I_j) & AND_j (I_j => O_j).

- `merge_tree` builds it with two balanced trees of BDD operations over memoized range BDDs.
- `merge_table` computes, per fine input cell, the intersection of the output ranges of the
  samples that cover it in numpy (`np.maximum.at` / `np.minimum.at`, or one assignment where
  no cell is covered twice), then, per output, builds the BDD of the relation "the output lies
  in the cell's range" node by node in the variable order (`range_relation`: one `ite` per
  node of the result, none of which merges), and conjoins the outputs' BDDs. Where the bitsets
  of `range_relation` would not fit, the output's table is expanded bottom-up over the input
  bits instead, one `ite` per distinct sub-table (a multi-terminal diagram whose leaves are
  range BDDs of that output).

Both give the same BDD (BDDs are canonical). A fine cell whose covering samples have disjoint
output ranges (shared refinability fails: an unsound over-approximation) blocks; both report
whether that happened.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from redax.abstraction.samplers import Axis
from redax.core.bdd import Manager, Node, NodeTable, balanced

MAX_TABLE_BITS = 24
_BIG = np.int64(1) << 40


def _split(lo: int, hi: int, m: int) -> list[tuple[int, int]]:
    return [(lo, hi)] if hi < m else [(lo, m - 1), (0, hi - m)]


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
           ) -> tuple[np.ndarray | None, np.ndarray]:
    """All (sample, fine cell) pairs: sample ids and flat cell indices (C order over ins); no
    ids (None) where sample j is the one cell `flat[j]`."""
    n = len(in_lo)
    m = [a.ncells for a in ins]
    strides = [math.prod(m[v + 1:]) for v in range(len(ins))]
    base = in_lo @ np.array(strides, dtype=np.int64) if ins else np.zeros(n, np.int64)
    if in_lo is in_hi:  # one cell per sample: `Exhaustive` gives one array for both
        return None, base
    length = in_hi - in_lo + 1
    varying = [v for v in range(len(ins)) if np.any(length[:, v] > 1)]
    if not varying:  # one cell per sample
        return None, base
    count = np.prod(length, axis=1)
    sid = np.repeat(np.arange(n), count)
    flat = base[sid]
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


def _intersect(axis: Axis, sid: np.ndarray | None, flat: np.ndarray, lo: np.ndarray,
               hi: np.ndarray, ncells: int, single: bool = False
               ) -> tuple[np.ndarray, np.ndarray]:
    """Per fine cell, the intersection of the output ranges of the samples covering it (`sid`,
    `flat`: `_cover`'s pairs); `single`: no cell is covered twice (`flat` has no repeats), so
    nothing is intersected."""
    lo_s, hi_s = (lo, hi) if sid is None else (lo[sid], hi[sid])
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
    if single:
        out_lo[flat], out_hi[flat] = lo_s, hi_s
    else:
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


def _range_bounds(axis: Axis, lo: np.ndarray, hi: np.ndarray) -> tuple[int, int, int, int]:
    """Bounds on the intersected ranges of the samples' output ranges `lo..hi` (an
    intersection lies between their least and largest ends; on a periodic cover `_intersect`
    puts every range at 0 <= lo < m, hi < lo + m)."""
    if axis.periodic or not len(lo):
        return 0, axis.ncells - 1, 0, 2 * axis.ncells - 1
    return int(lo.min()), int(lo.max()), int(hi.min()), int(hi.max())


def _code_table(ins: Sequence[Axis], table: np.ndarray) -> np.ndarray:
    """A table over cell indices (C order over ins) as an int32 array over the input codes
    (one axis per input), 0 at unused codes. Inputs whose codes are their indices (then
    unused codes) are copied into place; others are gathered by `index_of_code`."""
    shape = [a.ncells for a in ins]
    gather, identity = [], True
    for a in ins:
        codes = np.arange(1 << a.bits, dtype=np.int64)
        idx = np.asarray(a.space.index_of_code(codes, a.bits), dtype=np.int64)
        idx = np.where((idx >= 0) & (idx < a.ncells), idx, a.ncells)
        gather.append(idx)
        identity &= bool(np.array_equal(idx[:a.ncells], codes[:a.ncells])) \
            and bool(np.all(idx[a.ncells:] == a.ncells))
    cells = table.reshape(shape).astype(np.int32)  # < 2^24 leaves: half the bytes to move
    if identity:
        t = np.zeros([1 << a.bits for a in ins], dtype=np.int32)
        t[tuple(slice(0, m) for m in shape)] = cells
        return t
    t = np.pad(cells, [(0, 1)] * len(ins))  # a slab of zeros for unused codes
    return t[np.ix_(*gather)] if ins else t


def _range_leaves(lo: np.ndarray, hi: np.ndarray, live: np.ndarray,
                  bounds: tuple[int, int, int, int] | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ranges `[lo, hi]` of the live cells (K, 2), in ascending order, and per
    cell 1 + the index of its range (0 where not live): `unique_rows` of the live rows, ranked
    in place over all cells (no gathering) when their keys are dense. `bounds`: the least and
    largest `lo`, then `hi`, of any live cell, if known (else the live cells are scanned)."""
    n_live = int(np.count_nonzero(live))
    if n_live == 0:
        return np.zeros((0, 2), np.int64), np.zeros(len(lo), np.int64)
    if bounds is None:
        bounds = (int(np.min(lo, where=live, initial=_BIG)),
                  int(np.max(lo, where=live, initial=-_BIG)),
                  int(np.min(hi, where=live, initial=_BIG)),
                  int(np.max(hi, where=live, initial=-_BIG)))
    base_lo, base_hi = bounds[0], bounds[2]
    span_lo, span_hi = bounds[1] - base_lo + 1, bounds[3] - base_hi + 1
    size = span_lo * span_hi
    leaves = np.zeros(len(lo), np.int64)
    if size > 4 * n_live:
        distinct, inverse = unique_rows(np.stack([lo[live], hi[live]], axis=1))
        leaves[live] = inverse + 1
        return distinct, leaves
    key = lo - base_lo  # (lo - base_lo) * span_hi + (hi - base_hi), in place
    key *= span_hi
    key += hi
    key -= base_hi
    key[~live] = size  # a slot of its own for the cells that are not live
    seen = np.zeros(size + 1, dtype=bool)
    seen[key] = True
    seen[size] = False
    rank = np.cumsum(seen, dtype=np.int64)  # the 1-based rank of each key present
    rank[size] = 0
    keys = np.flatnonzero(seen)
    distinct = np.stack([keys // span_hi + base_lo, keys % span_hi + base_hi], axis=1)
    return distinct.astype(lo.dtype), rank[key]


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
    t = _code_table(ins, table)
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
    return _shannon(mgr, table, bits, nodes)


DENSE_PAIRS = 1 << 24
"""`_distinct_pairs` ranks pairs in a bitmap (no sort) of at most this many bits, and only
when it is not much larger than the pairs."""


HASHED_KEYS = 1 << 16
"""`_distinct_pairs` groups more keys than this by hashing, fewer by sorting."""

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def hash_unique(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`(distinct, inverse)` of int64 keys, `distinct[inverse] == keys`, by an open-addressing
    hash table filled in vectorized rounds (no sort; the distinct keys come in no particular
    order): each round the keys still unplaced claim their slot (the last writer of an empty
    slot wins), join the key that holds it if equal, or probe the next slot."""
    n = len(keys)
    bits = max(4, (2 * n).bit_length())
    mask = (1 << bits) - 1
    owner_of = np.full(1 << bits, -1, dtype=np.int64)
    slot = ((keys.view(np.uint64) * _GOLDEN) >> np.uint64(64 - bits)).astype(np.int64)
    owner = np.empty(n, dtype=np.int64)
    todo = np.arange(n)
    while len(todo):
        s = slot[todo]
        free = owner_of[s] < 0
        owner_of[s[free]] = todo[free]
        held = owner_of[s]
        same = keys[held] == keys[todo]
        owner[todo[same]] = held[same]
        todo = todo[~same]
        slot[todo] = (slot[todo] + 1) & mask
    first = owner == np.arange(n)
    rank = np.cumsum(first) - 1
    return keys[first], rank[owner]


def _distinct_pairs(low: np.ndarray, high: np.ndarray, n: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The distinct keys `low * n + high` and each pair's index among them, `distinct[inverse]
    == keys`: by a bitmap when the key space is small (ascending), else by sorting or, for
    many keys, hashing (`hash_unique`, in no particular order)."""
    key = low.astype(np.int64) * n + high
    if n * n > min(DENSE_PAIRS, 8 * len(key) + 4096):  # a bitmap no larger than the pairs
        if len(key) > HASHED_KEYS:
            return hash_unique(key)
        uniq, inverse = np.unique(key, return_inverse=True)
        return uniq, inverse.reshape(-1)
    seen = np.zeros(n * n, dtype=bool)
    seen[key] = True
    return np.flatnonzero(seen), (np.cumsum(seen, dtype=np.int32) - 1)[key]


def _shannon(mgr: Manager, table: np.ndarray, bits: list[str], nodes: list[Node]) -> Node:
    """The BDD of a flat table over `bits` (the last bit varying fastest) whose entries index
    `nodes`, expanded bottom-up from the last bit."""
    ite = mgr.raw.ite  # the hot loop: one call per distinct sub-table
    for bit in reversed(bits):  # Shannon expansion on the last axis
        low, high = table[0::2], table[1::2]
        split = low != high
        n = len(nodes)
        uniq, inverse = _distinct_pairs(low[split], high[split], n)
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


# ------------------------------------------------------------------ range relations, directly
RELATION_MAX_BYTES = 1 << 28
"""`range_relation` is used while the bitsets of output codes below its diagram nodes take at
most this many bytes (twice, while they are made); beyond, `merge_table` expands the table
with `ite` over range leaves."""


def _diagram(table: np.ndarray, n_leaves: int, levels: list[int]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The reduced multi-terminal diagram of a flat table over bits at `levels` (shallowest
    first, the last varying fastest) whose entries are leaves 0 .. n_leaves - 1: per node
    (leaves first, children before parents) its level (leaves: a level past every bit), low
    and high child, and the root."""
    lvl = [np.full(n_leaves, np.iinfo(np.int64).max)]
    low_c, high_c = [np.zeros(n_leaves, np.int64)], [np.zeros(n_leaves, np.int64)]
    n = n_leaves
    table = table.astype(np.int32)  # ids: at most the leaves and twice the entries, < 2^26
    for level in reversed(levels):
        low, high = table[0::2], table[1::2]
        split = low != high
        uniq, inverse = _distinct_ids(low[split], high[split], n)
        lvl.append(np.full(len(uniq), level, np.int64))
        low_c.append(uniq // n)
        high_c.append(uniq % n)
        table = low.copy()
        table[split] = n + inverse
        n += len(uniq)
    return np.concatenate(lvl), np.concatenate(low_c), np.concatenate(high_c), int(table[0])


def _distinct_ids(c0: np.ndarray, c1: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """`_distinct_pairs(c0, c1, n)`, the ids first ranked among those present when n^2 is too
    large for a bitmap (the keys come back in base n)."""
    limit = min(DENSE_PAIRS, 8 * len(c0) + 4096)
    if n * n <= limit or min(n, 2 * len(c0)) ** 2 > limit:  # ranking cannot make it dense
        return _distinct_pairs(c0, c1, n)
    used = np.zeros(n, dtype=bool)
    used[c0] = True
    used[c1] = True
    ids = np.flatnonzero(used)
    rank = np.cumsum(used, dtype=np.int64) - 1
    uniq, inverse = _distinct_pairs(rank[c0], rank[c1], len(ids))
    return ids[uniq // len(ids)] * n + ids[uniq % len(ids)], inverse


def _leaf_words(axis: Axis, ranges: np.ndarray, nwords: int) -> np.ndarray:
    """Per range `[lo, hi]` of output indices (cyclic on periodic covers), the bitset of its
    codes in `nwords` 64-bit words; row 0 (the false leaf) is empty."""
    k = len(ranges)
    out = np.zeros((k + 1) * nwords, dtype=np.uint64)
    if k:
        size = ranges[:, 1] - ranges[:, 0] + 1
        row = np.repeat(np.arange(1, k + 1), size)
        idx = np.repeat(ranges[:, 0], size) + np.arange(len(row)) \
            - np.repeat(np.cumsum(size) - size, size)
        if axis.periodic:
            idx %= axis.ncells
        code = np.asarray(axis.space.code_of_index(idx, axis.bits), dtype=np.int64)
        np.bitwise_or.at(out, row * nwords + (code >> 6),
                         np.left_shift(_ONE, (code & 63).astype(np.uint64)))
    return out.reshape(k + 1, nwords)


_EVEN = [np.uint64(m) for m in (0x5555555555555555, 0x3333333333333333, 0x0F0F0F0F0F0F0F0F,
                               0x00FF00FF00FF00FF, 0x0000FFFF0000FFFF, 0x00000000FFFFFFFF)]
_ONE = np.uint64(1)


def _pair_or(x: np.ndarray) -> np.ndarray:
    """Per 64-bit word, the 32-bit word whose bit j is bit 2j | bit 2j + 1 (bit compaction)."""
    y = (x | (x >> _ONE)) & _EVEN[0]
    for s, mask in zip((1, 2, 4, 8, 16), _EVEN[1:], strict=True):
        y = (y | (y >> np.uint64(s))) & mask
    return y


class _Prefixes:
    """Per row (a diagram node), the set of its k-bit output prefixes, a bitset of 2^k bits in
    64-bit words kept by its nonzero words, the slots: `first` and `count` per row, `row`,
    `word` and `value` per slot (by row, then word); `marks` per row has bit w set where
    word w is nonzero (at most 64 words)."""

    def __init__(self, n: int, nwords: int, row: np.ndarray, word: np.ndarray,
                 value: np.ndarray) -> None:
        self.nwords, self.row, self.word, self.value = nwords, row, word, value
        self.count = np.bincount(row, minlength=n)
        self.first = np.cumsum(self.count) - self.count
        self.marks = np.zeros(n, dtype=np.uint64)
        if len(row):
            starts = np.flatnonzero(np.concatenate([[True], row[1:] != row[:-1]]))
            bits = np.left_shift(_ONE, word.astype(np.uint64))
            self.marks[row[starts]] = np.bitwise_or.reduceat(bits, starts)

    @staticmethod
    def of_words(words: np.ndarray) -> _Prefixes:
        row, word = np.nonzero(words)
        return _Prefixes(len(words), words.shape[1], row, word, words[row, word])

    def take(self, rows: np.ndarray) -> _Prefixes:
        """The prefixes of `rows`, as rows 0, 1, ... in that order."""
        cnt = self.count[rows]
        start = np.cumsum(cnt) - cnt
        slots = np.repeat(self.first[rows] - start, cnt) + np.arange(int(cnt.sum()))
        return _Prefixes(len(rows), self.nwords, np.repeat(np.arange(len(rows)), cnt),
                         self.word[slots], self.value[slots])

    def fold(self) -> _Prefixes:
        """The prefixes one bit shorter: bit j is the OR of bits 2j and 2j + 1."""
        half = _pair_or(self.value)
        if self.nwords == 1:
            return _Prefixes(len(self.count), 1, self.row, self.word, half)
        word = self.word >> 1
        value = half << ((self.word & 1) * 32).astype(np.uint64)
        new = np.ones(len(word), dtype=bool)
        new[1:] = (self.row[1:] != self.row[:-1]) | (word[1:] != word[:-1])
        starts = np.flatnonzero(new)
        if len(starts):
            value = np.bitwise_or.reduceat(value, starts)
        return _Prefixes(len(self.count), self.nwords // 2, self.row[starts], word[starts],
                         value)

    def slot(self, rows: np.ndarray, word: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The slot of word `word` of each row, and whether that word is nonzero."""
        w = word.astype(np.uint64)
        mark = self.marks[rows]
        present = ((mark >> w) & _ONE).astype(bool)
        rank = np.bitwise_count(mark & ((_ONE << w) - _ONE)).astype(np.int64)
        return self.first[rows] + rank, present


class _Boundary:
    """The states `(node, prefix)` between two levels of `range_relation`: for each pending
    diagram node (row r: node `pending[r]`) the prefixes of `prefixes` (its row r), in row
    order then prefix order, with their canonical ids `can`."""

    def __init__(self, pending: np.ndarray, prefixes: _Prefixes, rowmap: np.ndarray) -> None:
        self.pending, self.prefixes, self.rowmap = pending, prefixes, rowmap
        ones = np.bitwise_count(prefixes.value).astype(np.int64)
        self.soff = np.cumsum(ones) - ones
        self.size = int(ones.sum())  # the number of states
        self.can = np.zeros(0, np.int64)

    def states(self) -> tuple[np.ndarray, np.ndarray]:
        """`(row, prefix)` of every state, in the order of `can`."""
        octets = self.prefixes.value.astype("<u8").view(np.uint8).reshape(-1, 8)
        s, byte = np.nonzero(octets)  # the nonzero bytes, then their set bits
        bits = np.unpackbits(octets[s, byte][:, None], axis=1, bitorder="little")
        i, bit = np.nonzero(bits)
        s = s[i]
        return self.prefixes.row[s], self.prefixes.word[s].astype(np.int64) * 64 \
            + byte[i] * 8 + bit

    def lookup(self, nodes: np.ndarray, prefix: np.ndarray) -> np.ndarray:
        """The canonical ids of the states `(nodes, prefix)` (0, false, where no output code
        below the node has that prefix)."""
        if not len(self.can):
            return np.zeros(len(nodes), np.int64)
        self.rowmap[self.pending] = np.arange(len(self.pending))
        slot, present = self.prefixes.slot(self.rowmap[nodes], prefix >> 6)
        slot = np.where(present, slot, 0)
        value = self.prefixes.value[slot]
        low = (prefix & 63).astype(np.uint64)
        present &= ((value >> low) & _ONE).astype(bool)
        idx = self.soff[slot] + np.bitwise_count(value & ((_ONE << low) - _ONE))
        return np.where(present, self.can[np.minimum(idx, len(self.can) - 1)], 0)


def range_relation(mgr: Manager, ins: Sequence[Axis], axis: Axis, leaves: np.ndarray,
                   ranges: np.ndarray) -> Node | None:
    """The BDD of `R(i, o) = leaves(i) > 0 and o in ranges[leaves(i) - 1]` over the codes of
    the inputs `ins` and of the output `axis`, built node by node in the manager's variable
    order: one `ite` per node of the result, each on a variable above its children's, so none
    merges. None (expand otherwise) for more than 12 output bits, or where its bitsets would take
    more than `RELATION_MAX_BYTES`.

    `leaves` is a table over the fine input cells (C order over ins; 0: no output), `ranges`
    (K, 2) the output index ranges of leaves 1..K (cyclic on periodic covers). The input
    table's multi-terminal diagram is built in the variable order (numpy); the result's node
    below a path is fixed by the diagram node the input bits of the path reach and the prefix
    of the output code it fixes, a state `(node, prefix)`; a state is false unless some leaf
    below the node has a code with that prefix (bitsets of the leaves' codes, ORed up the
    diagram and folded to each prefix length). States are given canonical ids bottom-up,
    level by level: two states are the same node exactly when their children are.
    """
    obits = mgr.bits(axis.name, axis.bits)
    ibits = [x for a in ins for x in mgr.bits(a.name, a.bits)]
    ilev = [mgr.level_of(x) for x in ibits]
    b = len(obits)
    if b > 12:  # more than 64 words of codes: the marks of a node's words would not fit
        return None
    nwords = max(1, (1 << b) // 64)
    order = sorted(range(len(ibits)), key=ilev.__getitem__)
    table = _code_table(ins, leaves).reshape((2,) * len(ibits)).transpose(order).reshape(-1)
    n_leaves = len(ranges) + 1
    if 8 * n_leaves * nwords > RELATION_MAX_BYTES:
        return None
    lv, low_c, high_c, root = _diagram(table, n_leaves, [ilev[k] for k in order])
    n = len(lv)
    if 16 * n * nwords > RELATION_MAX_BYTES:
        return None
    reach = np.empty((n, nwords), dtype=np.uint64)  # the codes below each node
    reach[:n_leaves] = _leaf_words(axis, ranges, nwords)
    start = n_leaves
    while start < n:  # one level's nodes at a time: their children come before them
        stop = start + int(np.count_nonzero(lv[start:] == lv[start]))
        reach[start:stop] = reach[low_c[start:stop]] | reach[high_c[start:stop]]
        start = stop
    full = _Prefixes.of_words(reach)  # the codes below each node (the b-bit prefixes)
    del reach
    top = np.iinfo(np.int64).max
    parent = np.full(n, top, dtype=np.int64)  # the shallowest level of a node's parents
    np.minimum.at(parent, low_c[n_leaves:], lv[n_leaves:])
    np.minimum.at(parent, high_c[n_leaves:], lv[n_leaves:])
    parent[root] = -1
    levels = sorted([(mgr.level_of(x), False, x) for x in ibits] +
                    [(mgr.level_of(x), True, x) for x in obits])
    rows: list[tuple[int, int, np.ndarray]] = []  # per level: bit position, base, new pairs
    count = 2  # ids: 0 false, 1 true, then the nodes in the order made (children first)
    rowmap = np.zeros(n, dtype=np.int64)
    k = b
    pending = np.flatnonzero((parent < top) & (lv == top))
    below = _Boundary(pending, full.take(pending), rowmap)
    below.can = np.ones(below.size, dtype=np.int64)  # past every bit: each state is true
    for position, (level, is_output, _) in reversed(list(enumerate(levels))):
        if is_output:
            k -= 1
        pending = np.flatnonzero((parent < level) & (lv >= level))
        prefixes = full.take(pending)
        for _ in range(b - k):
            prefixes = prefixes.fold()
        here = _Boundary(pending, prefixes, rowmap)
        row, prefix = here.states()
        m = here.pending[row]
        if is_output:
            c0, c1 = below.lookup(m, 2 * prefix), below.lookup(m, 2 * prefix + 1)
        else:  # a node of this level branches; one below it is passed down unchanged
            at = lv[m] == level
            c0 = below.lookup(np.where(at, low_c[m], m), prefix)
            c1 = c0.copy()
            branch = np.flatnonzero(at)
            c1[branch] = below.lookup(high_c[m[branch]], prefix[branch])
        can = c0.copy()
        split = c0 != c1
        if split.any():
            base = count
            uniq, inverse = _distinct_ids(c0[split], c1[split], base)
            rows.append((position, base, uniq))  # each new node's (low, high) ids, low*base+high
            count += len(uniq)
            can[split] = base + inverse
        here.can = can
        below = here
    root = int(below.can[0]) if len(below.can) else 0
    return _of_rows(mgr, [x for _, _, x in levels], rows, root)


def _of_rows(mgr: Manager, bits: list[str], rows: list[tuple[int, int, np.ndarray]], root: int
             ) -> Node:
    """The node of id `root` among `range_relation`'s `rows`, as one `NodeTable` (the engine
    imports it whole; ids 0 and 1 are false and true, id k >= 2 is the table's row k - 1)."""
    if not rows:
        return mgr.true if root == 1 else mgr.false
    var = np.concatenate([np.full(len(u), p, np.int64) for p, _, u in rows])
    low = np.concatenate([u // b for _, b, u in rows])
    high = np.concatenate([u % b for _, b, u in rows])

    def refs(ids: np.ndarray) -> np.ndarray:  # true is reference 0, false 1, row j is 2 j
        return np.where(ids < 2, 1 - ids, 2 * (ids - 1))

    table = NodeTable(bits, var.tolist(), refs(low).tolist(), refs(high).tolist(),
                      {"r": int(refs(np.array([root]))[0])})
    return mgr.from_node_table(table)["r"]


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
    single = np.count_nonzero(covered) == len(flat)
    cols = [_intersect(a, sid, flat, out_lo[:, w], out_hi[:, w], ncells, single)
            for w, a in enumerate(outs)]
    empty = np.zeros(ncells, dtype=bool)
    for lo, hi in cols:
        empty |= lo > hi
    live = covered & ~empty
    if not outs:
        return _expand(mgr, ins, live.astype(np.int64), [mgr.false, mgr.true]), False
    pred = mgr.true
    for w, (axis, (lo, hi)) in enumerate(zip(outs, cols, strict=True)):
        distinct, leaves = _range_leaves(lo, hi, live, _range_bounds(axis, out_lo[:, w],
                                                                     out_hi[:, w]))
        rel = range_relation(mgr, ins, axis, leaves, distinct)
        if rel is None:  # too many bitsets: a diagram over range BDDs, whose ites merge
            ranges = RangeBDDs(mgr, axis)
            nodes = [mgr.false] + [ranges(a, b) for a, b in distinct.tolist()]
            below = max(mgr.level_of(b) for b in mgr.bits(axis.name, axis.bits))
            rel = _expand(mgr, ins, leaves, nodes, below)
        pred = pred & rel
    return pred, bool((covered & empty).any())
