"""The `oxidd` engine behind `redax.core.bdd.Manager`: the subset of `dd`'s BDD interface it uses.

`oxidd.bcdd.BCDDManager` is a multi-threaded BDD manager with complement edges. It differs from
CUDD in four ways that this adapter hides:

- it never collects garbage by itself: the adapter collects when the inner node count passes a
  threshold (twice the nodes alive after the last collection) and before it gives up on a full
  node store;
- its node store has a fixed capacity, chosen when the manager is made (from `max_memory`, or
  from the machine's physical memory); a full store raises `BDDMemoryError`, and so does a cap
  set later with `configure(max_memory=...)`, checked before every operation while such a cap
  is set (without one, the collection threshold is checked every 256 operations);
- its apply cache has a fixed size too: the adapter makes oxidd's manager at the first
  operation, after the declarations that usually come first, and sizes the cache from the bits
  declared by then (`cache_entries_for`), unless `cache_entries` was given;
- variables are numbers: bits are named, and a node's level is its variable's position.

Nodes are `OxNode`s, thin wrappers with `&`, `|`, `~`, `==` and hashing (equal nodes are
equal functions), so that the rest of redax treats them as it treats `dd` functions.
"""

from __future__ import annotations

import functools
import itertools
import json
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import TypeVar

import numpy as np
import oxidd
from oxidd.bcdd import BCDDFunction, BCDDManager, BCDDSubstitution

from redax.core.dddmp_text import regular_then, write_dddmp
from redax.errors import BDDMemoryError, EngineError

_T = TypeVar("_T")

BYTES_PER_NODE = 36
"""Bytes per inner node slot of oxidd's store and unique table (measured: 35 bytes of resident
memory per slot on a 2.2-million-node store), for the caps and `memory_in_use`."""

BYTES_PER_CACHE_ENTRY = 20
"""What one apply-cache entry costs (the cache is allocated when the manager is made)."""

MIN_CACHE_ENTRIES = 1 << 18
"""The smallest apply cache (5 MB), for small games and small memory budgets."""
MAX_CACHE_ENTRIES = 1 << 24
"""The largest apply cache (335 MB). A cache is made in 1 ms at 2^18 entries, 7 ms at 2^20 and
0.6 s at 2^24, and a large one that a small game spreads over costs more than it saves
(SCOTS's vehicle, 2^18 state cells: 0.59-0.77 s of synthesis at 2^18 entries, 0.80-0.83 s at
2^22). Larger games gain: the lander's `tiny` preset (2^32 cells) 4.3-5.2 s at 2^18 entries,
2.0-2.7 s at 2^22 or 2^24; the cascade's outer game (2^27 cells) 320 s at 2^18, 255 s at 2^24."""


def cache_entries_for(bits: int) -> int:
    """Apply-cache entries for a manager of `bits` declared bits: `2^(ceil(bits/2) - 3)`,
    between MIN_CACHE_ENTRIES and MAX_CACHE_ENTRIES. A game declares each of its `S` state bits
    twice (now and next) and its `C` control bits once: `2^(S + ceil(C/2) - 3)`."""
    return min(MAX_CACHE_ENTRIES, max(MIN_CACHE_ENTRIES, 1 << max(0, (bits + 1) // 2 - 3)))


_GC_MIN = 1 << 22
"""No collection below this many inner nodes (about 150 MB). A collection also empties oxidd's
apply cache, so each one costs the recomputation of what the cache held besides its own sweep:
at 2^20 the two collections of the exhaustive 7-bit Dubins game cost 10-20% of its time. CUDD
holds about 85 MB on the same game (its peak: 1.2 million nodes of 32 bytes before it collects),
oxidd 2.6 million nodes without any collection."""
_CHECK_EVERY = 256
"""Node operations between two looks at the node count."""
_MAX_CAPACITY = (1 << 32) - 2


def _physical_memory() -> int:
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 << 30


def _children(g: BCDDFunction) -> tuple[int, BCDDFunction, BCDDFunction]:
    """The level and the cofactors (high, low) of an inner node `g` (not a terminal)."""
    level, children = g.node_level(), g.cofactors()
    if level is None or children is None:
        raise EngineError("a terminal oxidd node has no children")
    return level, children[0], children[1]


class OxNode:
    """One BDD function of an `OxiddBDD` (a reference into its manager)."""

    __slots__ = ("f", "bdd")

    def __init__(self, f: BCDDFunction, bdd: OxiddBDD) -> None:
        self.f, self.bdd = f, bdd

    def _binary(self, op: Callable[[BCDDFunction, BCDDFunction], BCDDFunction], other: OxNode
                ) -> OxNode:
        g = other.f
        return OxNode(self.bdd.run(lambda: op(self.f, g)), self.bdd)

    def __and__(self, other: OxNode) -> OxNode:
        return self._binary(BCDDFunction.__and__, other)

    def __or__(self, other: OxNode) -> OxNode:
        return self._binary(BCDDFunction.__or__, other)

    def __invert__(self) -> OxNode:
        return OxNode(~self.f, self.bdd)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, OxNode) and self.f == other.f

    def __ne__(self, other: object) -> bool:
        return not self == other

    def __hash__(self) -> int:
        return hash(self.f)

    @property
    def dag_size(self) -> int:
        """Nodes of this BDD, the terminal included (as CUDD counts them)."""
        return self.f.node_count()

    def __repr__(self) -> str:
        return f"OxNode({self.f.node_count()} nodes)"


class OxiddBDD:
    """A named-variable BDD manager over `oxidd.bcdd.BCDDManager`, with `dd`'s method names."""

    def __init__(self, *, threads: int = 1, max_memory: int | None = None,
                 cache_entries: int | None = None) -> None:
        if not isinstance(threads, int) or threads < 1:
            raise EngineError(f"oxidd needs a positive number of threads, got {threads!r}")
        if cache_entries is not None and (not isinstance(cache_entries, int)
                                          or cache_entries < 1):
            raise EngineError(f"oxidd's apply cache needs a positive number of entries, got "
                              f"{cache_entries!r}")
        self.threads = threads
        self.budget = _physical_memory() if max_memory is None else int(max_memory)
        self.asked = cache_entries  # None: sized for the bits declared when the manager is made
        self.cache_entries: int | None = None  # the size made
        if self.budget - self._cache_bytes() < BYTES_PER_NODE * 1024:
            raise BDDMemoryError(
                f"max_memory={max_memory} leaves no room for oxidd's node store past its "
                f"{self._cache_bytes()}-byte apply cache")
        self._m: BCDDManager | None = None
        self._pending: dict[str, None] = {}  # bits declared before the manager is made
        self.capacity = self._capacity()
        self.max_memory: int | None = None  # the cap set by configure(max_memory=...)
        self.cap = self.capacity  # the node cap in force (lowered by configure(max_memory=...))
        self.gc_at = min(_GC_MIN, self.cap)
        self.ops = 0
        self.check_every = _CHECK_EVERY  # 1 while a cap below the store's capacity is set
        self.names: list[str] = []
        self.index: dict[str, int] = {}
        self._vars: dict[str, BCDDFunction] = {}
        self._cubes: dict[frozenset[str], BCDDFunction] = {}
        self._subs: dict[tuple[tuple[str, str | bool], ...], BCDDSubstitution] = {}

    @property
    def m(self) -> BCDDManager:
        """oxidd's manager, made at the first use (see the module docstring)."""
        m = self._m
        return self._make() if m is None else m

    def _make(self) -> BCDDManager:
        """Make oxidd's manager, its cache the one asked for or the one for the bits declared
        so far, at most an eighth of the memory budget or cap (and at least 2^18 entries),
        then its variables."""
        budget = self.budget if self.max_memory is None else min(self.budget, self.max_memory)
        room = max(MIN_CACHE_ENTRIES, budget // 8 // BYTES_PER_CACHE_ENTRY)
        wanted = self.asked or cache_entries_for(len(self._pending))
        self.cache_entries = min(wanted, 1 << (room.bit_length() - 1))
        self.capacity = self._capacity()
        m = self._m = BCDDManager(self.capacity, self.cache_entries, self.threads)
        pending, self._pending = list(self._pending), {}
        self.index.update(zip(pending, m.add_named_vars(pending), strict=True))
        self._apply_cap()
        return m

    def _cache_bytes(self) -> int:
        return (self.cache_entries or MIN_CACHE_ENTRIES) * BYTES_PER_CACHE_ENTRY

    def _capacity(self) -> int:
        return min(_MAX_CAPACITY, (self.budget - self._cache_bytes()) // BYTES_PER_NODE)

    def _apply_cap(self) -> None:
        """The node cap of `max_memory` (or the store's capacity) and the checks it needs."""
        if self.max_memory is None:
            self.cap = self.capacity
        else:
            nodes = (self.max_memory - self._cache_bytes()) // BYTES_PER_NODE
            if nodes < 1024:
                raise BDDMemoryError(
                    f"max_memory={self.max_memory} leaves no room for oxidd's nodes past its "
                    f"{self._cache_bytes()}-byte apply cache (set the cap before the first BDD "
                    "operation, or give Manager(max_memory=...), and the cache fits in it)")
            self.cap = min(self.capacity, nodes)
        self.gc_at = min(self.gc_at, self.cap)
        # a cap checked every 256 operations is passed at a point that moves with the
        # number of calls made before (a run that makes fewer calls hits it later, or not)
        self.check_every = 1 if self.cap < self.capacity else _CHECK_EVERY

    # The manager keeps raw functions only: an `OxNode` it held would point back at it, and the
    # cycle would keep the whole node store alive until Python's cyclic collector ran.
    @property
    def true(self) -> OxNode:
        return OxNode(self.m.true(), self)

    @property
    def false(self) -> OxNode:
        return OxNode(self.m.false(), self)

    # -------------------------------------------------------------- memory
    def run(self, op: Callable[[], _T]) -> _T:
        """`op()`, collecting garbage when due, and once more before a full store gives up."""
        self.ops += 1
        if self.ops >= self.check_every:
            self.ops = 0
            self.check()
        try:
            return op()
        except oxidd.util.DDMemoryError:
            self.collect()
            try:
                return op()
            except oxidd.util.DDMemoryError:
                raise BDDMemoryError(
                    f"oxidd's node store is full ({self.capacity} nodes, "
                    f"{self.capacity * BYTES_PER_NODE} bytes) even after a garbage collection"
                ) from None

    def check(self) -> None:
        """Collect if the node count passed the threshold; raise if it stays above the cap."""
        if self.m.approx_num_inner_nodes() < self.gc_at:
            return
        self.collect()
        live = self.m.num_inner_nodes()
        if live > self.cap:
            raise BDDMemoryError(
                f"{live} live oxidd nodes ({live * BYTES_PER_NODE} bytes) exceed the memory cap "
                f"of {self.cap * BYTES_PER_NODE} bytes")

    def collect(self) -> None:
        """Remove unreferenced nodes; the next collection comes at twice the survivors."""
        self.m.gc()
        self.gc_at = min(self.cap, max(_GC_MIN, 2 * self.m.num_inner_nodes()))

    def configure(self, *, reordering: bool | None = None, max_memory: int | None = None
                  ) -> None:
        """`dd`'s `configure`: no dynamic reordering; `max_memory` caps the live nodes."""
        if reordering:
            raise EngineError("oxidd has no dynamic variable reordering; give the order instead "
                              "(Manager.reorder with an order)")
        if max_memory is not None:
            self.max_memory = int(max_memory)
            self._apply_cap()

    def memory(self) -> int:
        """Estimated bytes in use: live inner nodes and the apply cache."""
        return self.m.num_inner_nodes() * BYTES_PER_NODE + self._cache_bytes()

    def __len__(self) -> int:
        """Live inner nodes (after a collection)."""
        self.m.gc()
        return self.m.num_inner_nodes()

    # -------------------------------------------------------------- variables
    def declare(self, *names: str) -> None:
        new = [n for n in dict.fromkeys(names) if n not in self.index and n not in self._pending]
        if not new:
            return
        self.names += new  # in variable-number order, as oxidd numbers them
        if self._m is None:
            self._pending.update(dict.fromkeys(new))
        else:
            self.index.update(zip(new, self._m.add_named_vars(new), strict=True))

    def _var_id(self, bit: str) -> int:
        if self._pending:
            self._make()
        try:
            return self.index[bit]
        except KeyError:
            raise EngineError(f"bit {bit!r} is not declared in this oxidd manager") from None

    def level_of_var(self, bit: str) -> int:
        return self.m.var_to_level(self._var_id(bit))

    def var_at_level(self, level: int) -> str:
        return self.names[self.m.level_to_var(level)]

    def reorder(self, order: Mapping[str, int]) -> None:
        """Move the bits to the levels of `order` (bit name -> level); garbage is collected
        first, as moving a level rewrites every node in it, dead or alive."""
        self.collect()
        self.m.set_var_order([self._var_id(b) for b in sorted(order, key=order.__getitem__)])

    # -------------------------------------------------------------- functions
    def var(self, bit: str) -> OxNode:
        return OxNode(self._var_f(bit), self)

    def _var_f(self, bit: str) -> BCDDFunction:
        f = self._vars.get(bit)
        if f is None:
            f = self._vars[bit] = self.m.var(self._var_id(bit))
        return f

    def _cube_of(self, bits: Iterable[str]) -> BCDDFunction:
        key = frozenset(bits)
        cube = self._cubes.get(key)
        if cube is None:
            cube = self.m.true()
            for b in sorted(key, key=self.level_of_var, reverse=True):
                cube = self.run(functools.partial(self._conjoin_var, b, cube))
            self._cubes[key] = cube
        return cube

    def _conjoin_var(self, bit: str, g: BCDDFunction) -> BCDDFunction:
        return self._var_f(bit) & g

    def _conjoin(self, lit: BCDDFunction, g: BCDDFunction) -> BCDDFunction:
        return lit & g

    def exist(self, bits: Iterable[str], u: OxNode) -> OxNode:
        cube = self._cube_of(bits)
        return OxNode(self.run(lambda: u.f.exists(cube)), self)

    def forall(self, bits: Iterable[str], u: OxNode) -> OxNode:
        cube = self._cube_of(bits)
        return OxNode(self.run(lambda: u.f.forall(cube)), self)

    def and_exists(self, u: OxNode, v: OxNode, bits: Iterable[str]) -> OxNode:
        """`E bits (u & v)` in one pass."""
        cube = self._cube_of(bits)
        return OxNode(self.run(lambda: u.f.apply_exists(oxidd.util.BooleanOperator.AND, v.f,
                                                        cube)), self)

    def ite(self, c: OxNode, t: OxNode, e: OxNode) -> OxNode:
        return OxNode(self.run(lambda: c.f.ite(t.f, e.f)), self)

    def let(self, mapping: Mapping[str, str | bool | OxNode], u: OxNode) -> OxNode:
        """Substitute, simultaneously, a bit (renaming), a constant (cofactor) or a function
        (composition) for each bit of `mapping`."""
        items = sorted(mapping.items(), key=lambda kv: kv[0])
        plain = tuple((a, v) for a, v in items if isinstance(v, str | bool))
        cached = len(plain) == len(items)  # substitutions of functions are not kept
        sub = self._subs.get(plain) if cached else None
        if sub is None:
            sub = BCDDFunction.make_substitution(
                [(self._var_id(a), self._replacement(b)) for a, b in items])
            if cached:
                self._subs[plain] = sub
        return OxNode(self.run(lambda: u.f.substitute(sub)), self)

    def _replacement(self, value: str | bool | OxNode) -> BCDDFunction:
        if isinstance(value, bool):
            return self.m.true() if value else self.m.false()
        if isinstance(value, OxNode):
            return value.f
        return self._var_f(value)

    def cube(self, assignment: Mapping[str, bool]) -> OxNode:
        out = self.m.true()
        for b in sorted(assignment, key=self.level_of_var, reverse=True):
            lit = self._var_f(b) if assignment[b] else ~self._var_f(b)
            out = self.run(functools.partial(self._conjoin, lit, out))
        return OxNode(out, self)

    def support(self, u: OxNode) -> set[str]:
        """The bits `u` depends on (a traversal of its nodes)."""
        seen: set[BCDDFunction] = set()
        levels: set[int] = set()
        stack = [u.f]
        while stack:
            g = stack.pop()
            if g in seen:
                continue
            seen.add(g)
            if g.cofactors() is not None:
                level, hi, lo = _children(g)
                levels.add(level)
                stack.extend((hi, lo))
        return {self.var_at_level(lv) for lv in levels}

    def reads_any(self, u: OxNode, bits: Iterable[str]) -> bool:
        """Whether `u` depends on one of `bits` (one quantification, no traversal)."""
        bits = list(bits)
        return bool(bits) and self.exist(bits, u) != u

    def count(self, u: OxNode, nvars: int) -> int:
        return u.f.sat_count(nvars)

    def pick_iter(self, u: OxNode, care_vars: Iterable[str]) -> Iterator[dict[str, bool]]:
        """Every assignment to `care_vars` (and the bits of the cubes that cover them)."""
        care = sorted(care_vars, key=self.level_of_var)
        rest = u
        while rest != self.false:
            fixed = self._cube_dict(rest)
            free = [b for b in care if b not in fixed]
            for values in itertools.product((False, True), repeat=len(free)):
                yield {**fixed, **dict(zip(free, values, strict=True))}
            rest = rest & ~self.cube(fixed)

    def pick(self, u: OxNode, care_vars: Iterable[str] | None = None) -> dict[str, bool] | None:
        if u == self.false:
            return None
        fixed = self._cube_dict(u)
        return {**{b: False for b in (care_vars or ()) if b not in fixed}, **fixed}

    def _cube_dict(self, u: OxNode) -> dict[str, bool]:
        cube = u.f.pick_cube()
        return {self.names[v]: bool(x) for v, x in enumerate(cube or []) if x is not None}

    # -------------------------------------------------------------- files
    def dumps(self, roots: Mapping[str, OxNode]) -> str:
        """`dd`'s JSON dump of `roots`: one line per node, CUDD's complement convention.

        A node `k: [level, low, high]` is the function whose value at all-ones is true (CUDD's
        regular node); `-k` is its complement. A file loads into either engine."""
        lines: list[str] = []
        memo: dict[BCDDFunction, tuple[int | str, bool]] = {}
        t, f = self.m.true(), self.m.false()

        def neg(tok: int | str) -> int | str:
            return {'"T"': '"F"', '"F"': '"T"'}[tok] if isinstance(tok, str) else -tok

        def visit(g: BCDDFunction) -> tuple[int | str, bool]:
            if g == t:
                return '"T"', True
            if g == f:
                return '"F"', False
            hit = memo.get(g)
            if hit is not None:
                return hit
            level, hi, lo = _children(g)
            (ht, hv), (lt, _) = visit(hi), visit(lo)
            k = len(lines) + 2
            if hv:
                lines.append(f',\n"{k}": [{level}, {lt}, {ht}]')
            else:
                lines.append(f',\n"{k}": [{level}, {neg(lt)}, {neg(ht)}]')
            memo[g], memo[~g] = ((k, True), (-k, False)) if hv else ((-k, False), (k, True))
            return memo[g]

        refs = {}
        for name, r in roots.items():
            tok, _ = visit(r.f)
            refs[name] = {'"T"': 1, '"F"': -1}.get(tok, tok) if isinstance(tok, str) else tok
        levels = {b: self.level_of_var(b) for b in self.names}
        head = f'{{\n"level_of_var": {json.dumps(levels)},\n"roots": {json.dumps(refs)}'
        return head + "".join(lines) + "\n}\n"

    def node_rows(self, roots: Mapping[str, OxNode]
                  ) -> tuple[list[str], list[int], list[int], list[int], dict[str, int]]:
        """`Manager.node_table`'s rows of `roots` (bits, var, low, high, roots): row k is
        `ite(bits[var], high, low)`, a reference `2 row + complemented`, 0 true and 1 false.

        oxidd writes the nodes itself (an ASCII DDDMP file, children first, then-edges
        regular): DDDMP node `i >= 2` is row `i - 1`, its reference `+-j` is `2 (j - 1)`, plus 1
        when negative, and its variable field indexes the support in level order. The file
        goes to the system's temporary directory (about 25 bytes a node) and is removed."""
        t, f = self.m.true(), self.m.false()
        named = {n: r.f for n, r in roots.items() if r.f != t and r.f != f}
        constants = {n: int(r.f == f) for n, r in roots.items() if n not in named}
        if not named:
            return [], [], [], [], constants
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "roots.dddmp")
            self.m.export_dddmp_with_names(path, [(g, f"r{k}") for k, g in
                                                  enumerate(named.values())], ascii=True)
            with open(path, "rb") as fh:
                text = fh.read()
        head, _, body = text.partition(b"\n.nodes\n")
        fields = dict(line.split(b" ", 1) for line in head.split(b"\n") if b" " in line)
        ids = [int(v) for v in fields[b".ids"].split()]
        levels = [int(v) for v in fields[b".permids"].split()]
        bits = [self.names[i] for _, i in sorted(zip(levels, ids, strict=True))]
        first = body.index(b"\n") + 1  # line "1 T 0 0": the constant, row 0
        rows = np.fromstring(body[first:body.rindex(b".end")].decode(), dtype=np.int64,
                             sep=" ").reshape(-1, 4)

        def refs(ids: np.ndarray) -> np.ndarray:
            return 2 * (np.abs(ids) - 1) + (ids < 0)

        if not np.array_equal(rows[:, 0], np.arange(2, len(rows) + 2)) or np.any(rows[:, 2] < 0):
            raise EngineError("oxidd's DDDMP export is not numbered 2, 3, ... with regular "
                              "then-edges")
        top = refs(np.array([int(v) for v in fields[b".rootids"].split()])).tolist()
        found = {**constants, **dict(zip(named, top, strict=True))}
        return (bits, rows[:, 1].tolist(), refs(rows[:, 3]).tolist(), refs(rows[:, 2]).tolist(),
                {n: found[n] for n in roots})

    def from_rows(self, bits: Sequence[str], var: Sequence[int], low: Sequence[int],
                  high: Sequence[int], roots: Mapping[str, int]) -> dict[str, OxNode]:
        """The named roots of `node_rows`' rows (the bits must be declared). oxidd imports
        them from a DDDMP file (`redax.core.dddmp_text`, 4x faster than a Python `ite` per
        row) when the bits are in level order in this manager, with every then-edge made
        regular first (`regular_then`), as DDDMP says them; otherwise one `ite` per row."""
        levels = [self.level_of_var(b) for b in bits]
        if levels != sorted(levels) or not any(r > 1 for r in roots.values()):
            return self._from_rows_by_ite(bits, var, low, high, roots)
        names = list(roots)
        other, then, fixed = regular_then(low, high, [roots[n] for n in names])
        refs = dict(zip(names, fixed.tolist(), strict=True))
        named = {n: r for n, r in refs.items() if r > 1}
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "rows.dddmp")
            with open(path, "wb") as fh:
                write_dddmp(fh, np.asarray(var, dtype=np.int64), other, then,
                            list(named.values()), len(bits))
            support = [self._var_id(b) for b in bits]
            imported = self.run(lambda: self.m.import_dddmp(oxidd.util.DDDMPFile(path),
                                                            support))
        found = dict(zip(named, imported, strict=True))
        t, f = self.m.true(), self.m.false()
        return {n: OxNode(found[n] if n in found else (f if r & 1 else t), self)
                for n, r in refs.items()}

    def _from_rows_by_ite(self, bits: Sequence[str], var: Sequence[int], low: Sequence[int],
                          high: Sequence[int], roots: Mapping[str, int]) -> dict[str, OxNode]:
        """`from_rows` by one `ite` per row on the raw functions, collecting garbage as `run`
        does."""
        nodes = [self.m.true()]
        negs = [self.m.false()]
        literal = [self._var_f(b) for b in bits]
        for k, (v, lo, hi) in enumerate(zip(var, low, high, strict=True)):
            if k % 65536 == 0:
                self.check()
            t = negs[hi >> 1] if hi & 1 else nodes[hi >> 1]
            e = negs[lo >> 1] if lo & 1 else nodes[lo >> 1]
            try:
                g = literal[v].ite(t, e)
            except oxidd.util.DDMemoryError:
                g = self.run(functools.partial(literal[v].ite, t, e))
            nodes.append(g)
            negs.append(~g)
        return {name: OxNode(negs[r >> 1] if r & 1 else nodes[r >> 1], self)
                for name, r in roots.items()}

    def loads(self, text: str) -> dict[str, OxNode]:
        """Roots from the text of a `dd` JSON dump (declares missing bits, in level order)."""
        at_level: dict[int, str] = {}
        nodes: dict[int, OxNode] = {}
        roots: dict[str, int] = {}

        def ref(tok: int | str) -> OxNode:
            if tok in ("T", 1):
                return self.true
            if tok in ("F", -1):
                return self.false
            node = nodes[abs(int(tok))]
            return ~node if int(tok) < 0 else node

        for line in text.splitlines():
            line = line.strip().rstrip(",")
            if line in ("{", "}", ""):
                continue
            ((key, value),) = json.loads("{" + line + "}").items()
            if key == "level_of_var":
                at_level = {int(v): b for b, v in value.items()}
                self.declare(*(at_level[lv] for lv in sorted(at_level)))
            elif key == "roots":
                roots = value
            else:
                level, low, high = value
                nodes[int(key)] = self.ite(self.var(at_level[int(level)]), ref(high), ref(low))
        if isinstance(roots, list):
            roots = {str(i): r for i, r in enumerate(roots)}
        return {name: ref(r) for name, r in roots.items()}
