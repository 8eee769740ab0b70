"""The BDD manager: the one module that calls into `dd`.

A variable `x` of a cover space is the bit-vector `x_0 ... x_{n-1}`, most significant bit first.
Bits are declared on demand; `declare("x", "x_next", bits=7)` interleaves the bits of the names it
is given (x_0, x_next_0, x_1, x_next_1, ...), which is the order relational products want.

Three engines answer the same calls: `oxidd` (the default, multi-threaded; adapter in
`redax.core.oxidd_engine`), `dd.cudd` (CUDD, the engine with dynamic reordering) and `dd.autoref`
(pure Python, several times slower; used with a warning where CUDD cannot be imported). `Manager()`
takes its engine from the environment variable `REDAX_BDD_ENGINE` (`oxidd`, `cudd` or
`autoref`), else oxidd (CUDD where oxidd is not installed, or where dynamic reordering is asked
for), and the oxidd thread count from `REDAX_BDD_THREADS`, so one switch runs a whole program or
test suite on another engine. Files written on one engine load on the others. Dynamic
reordering is off unless asked for (CUDD and autoref only).
"""

from __future__ import annotations

import functools
import importlib.util
import io
import os
import re
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, Self

from redax.core.types import JSONObject
from redax.errors import (
    BDDMemoryError,
    EngineError,
    SignatureMismatchError,
    SpaceError,
    UnknownVariableError,
)


@functools.cache
def _cudd() -> Any:
    """`dd.cudd`, imported on first use (dd pulls networkx, ~0.2 s of `import redax`), or None
    where it cannot be imported."""
    try:  # pragma: no branch - depends on the platform's wheels
        import dd.cudd
    except ImportError:  # pragma: no cover - CUDD wheels: CPython 3.11-3.13 on Linux x86_64
        return None
    return dd.cudd


@functools.cache
def _autoref() -> Any:
    """`dd.autoref`, imported on first use."""
    import dd.autoref

    return dd.autoref


class Node(Protocol):
    """A BDD node of the active backend (`dd.cudd.Function`, `dd.autoref.Function` or
    `redax.core.oxidd_engine.OxNode`): what redax does with one, outside the manager, is
    combine it with nodes of the same manager, compare it and hash it."""

    def __and__(self, other: Self, /) -> Self: ...

    def __or__(self, other: Self, /) -> Self: ...

    def __invert__(self) -> Self: ...

    def __eq__(self, other: object, /) -> bool: ...

    def __ne__(self, other: object, /) -> bool: ...

    def __hash__(self) -> int: ...

    @property
    def dag_size(self) -> int:
        """Nodes of this BDD, the terminal included."""
        ...

ENGINES = ("cudd", "autoref", "oxidd")
ENGINE_VARIABLE = "REDAX_BDD_ENGINE"
THREADS_VARIABLE = "REDAX_BDD_THREADS"
SCRATCH_CACHE_ENTRIES = 1 << 12
"""oxidd's apply cache in a scratch manager that only copies and moves BDDs (`sizes_in_order`)."""


def default_engine(reordering: bool = False) -> str:
    """The engine `Manager()` uses: `$REDAX_BDD_ENGINE` when set; otherwise oxidd where it is
    installed (faster on every benchmark of `scripts/bench_defaults.py`), else CUDD; CUDD also
    when dynamic `reordering` is asked for, which oxidd does not have."""
    chosen = os.environ.get(ENGINE_VARIABLE, "").strip()
    if chosen:
        return chosen
    if reordering or importlib.util.find_spec("oxidd") is None:
        return "cudd"
    return "oxidd"


def _default_threads() -> int:
    text = os.environ.get(THREADS_VARIABLE, "").strip() or "1"
    try:
        return int(text)
    except ValueError:
        raise EngineError(f"{THREADS_VARIABLE}={text!r} is not a thread count") from None

_BIT = re.compile(r"^(?P<var>.+)_(?P<idx>\d+)$")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def bit_name(var: str, k: int) -> str:
    """The name of bit `k` (0 = most significant) of variable `var`."""
    return f"{var}_{k}"


def split_bit(bit: str) -> tuple[str, int]:
    """Inverse of `bit_name`: `'x_3' -> ('x', 3)`."""
    m = _BIT.match(bit)
    if m is None:
        raise UnknownVariableError(f"{bit!r} is not a bit name of the form <variable>_<index>")
    return m.group("var"), int(m.group("idx"))


@dataclass
class NodeTable:
    """BDD nodes as rows, children first. Row k (from 1) is `ite(bits[var[k-1]], high, low)`; a
    reference r names row r >> 1, complemented when r & 1, and row 0 is the constant true (so
    r = 0 is true and r = 1 is false). `roots` maps names to references."""

    bits: list[str]
    var: list[int]
    low: list[int]
    high: list[int]
    roots: dict[str, int]


@dataclass
class GroupLayout:
    """The variable groups of a manager, in the order the specs first name them: each group's
    names (a variable, its aliases and its `_next` copy, bits interleaved), which groups are
    controls, how many components read each, and whether the order was given (`explicit`) or
    is the default one, which a game may change by measurement (`redax.core.order_probe`);
    `chosen` records that choice.
    """

    groups: dict[str, list[str]]
    controls: set[str]
    reads: dict[str, int]
    explicit: bool
    chosen: JSONObject | None = None


class Manager:
    """A BDD manager with named multi-bit variables and a registry of their spaces.

    Parameters:
        backend: "oxidd", "cudd" or "autoref"; None (default): `default_engine(reordering)`
            (`REDAX_BDD_ENGINE`, else oxidd; "cudd" falls back to "autoref" with a warning).
        max_memory: hard cap in bytes on the engine's memory; past it operations raise
            `BDDMemoryError` (not enforced on autoref).
        reordering: enable dynamic variable reordering (off by default: set the order
            instead).
        threads: oxidd's worker threads (None: `REDAX_BDD_THREADS`, or 1); other engines use
            one.
        cache_entries: oxidd's apply-cache entries (None: sized at the first operation from
            the bits declared by then, `redax.core.oxidd_engine.cache_entries_for`); CUDD
            sizes its own cache as it goes.
    """

    def __init__(
        self,
        backend: str | None = None,
        *,
        max_memory: int | None = None,
        reordering: bool = False,
        threads: int | None = None,
        cache_entries: int | None = None,
    ) -> None:
        backend = default_engine(reordering) if backend is None else backend
        if backend not in ENGINES:
            raise EngineError(f"unknown BDD backend {backend!r}; use one of {', '.join(ENGINES)}")
        if backend == "cudd" and _cudd() is None:  # pragma: no cover
            warnings.warn(
                "dd.cudd is not available on this platform; falling back to dd.autoref "
                "(pure Python, 5-8x slower)",
                RuntimeWarning,
                stacklevel=2,
            )
            backend = "autoref"
        if max_memory is not None and max_memory <= 0:
            raise EngineError(f"max_memory must be positive, got {max_memory}")
        self.backend = backend
        self.threads = 1
        self.max_memory: int | None = None
        """The cap `set_max_memory` set, in bytes (None: none)."""
        if backend == "oxidd":
            try:
                from redax.core.oxidd_engine import OxiddBDD
            except ImportError:
                raise EngineError("the oxidd engine needs the optional extra: "
                                  "pip install 'redax[oxidd]'") from None
            self.threads = _default_threads() if threads is None else threads
            # The engine's own manager: an `OxiddBDD`, or dd's (untyped) `BDD`.
            self._bdd: Any = OxiddBDD(threads=self.threads, max_memory=max_memory,
                                      cache_entries=cache_entries)
        else:
            self._bdd = _cudd().BDD() if backend == "cudd" else _autoref().BDD()
        self._bdd.configure(reordering=reordering)
        if max_memory is not None:
            self.set_max_memory(max_memory)
        self._nbits: dict[str, int] = {}
        # the spaces (`redax.core.spaces`, which imports this module), compared by equality
        self._spaces: dict[str, object] = {}
        self._partners: dict[str, tuple[str, ...]] = {}
        self.layout: GroupLayout | None = None
        """The groups `redax.abstraction.build.declare_by_sharing` declared (None before)."""

    # ------------------------------------------------------------------ settings
    def set_max_memory(self, max_memory: int) -> None:
        """Cap the engine's memory at `max_memory` bytes (CUDD and oxidd; on oxidd a cap lowered
        after construction is checked every few hundred operations, not inside one)."""
        if max_memory <= 0:
            raise EngineError(f"max_memory must be positive, got {max_memory}")
        if self.backend != "autoref":
            self._bdd.configure(max_memory=int(max_memory))
        self.max_memory = int(max_memory)

    def set_reordering(self, enabled: bool) -> None:
        """Turn dynamic variable reordering on or off."""
        self._bdd.configure(reordering=bool(enabled))

    def reorder(self, order: Mapping[str, int] | None = None) -> None:
        """Reorder the bits to the levels in `order` (bit name -> level), or sift once if None
        (sifting: CUDD and autoref only)."""
        if self.backend == "oxidd":
            if order is None:
                raise EngineError("oxidd cannot sift: give the order (bit name -> level)")
            self._bdd.reorder(dict(order))
        elif self.backend == "cudd":
            _cudd().reorder(self._bdd, None if order is None else dict(order))
        else:
            _autoref().reorder(self._bdd, None if order is None else dict(order))

    # ------------------------------------------------------------------ variables
    def register(self, name: str, space: object) -> None:
        """Bind variable `name` to `space`; a name keeps one space for the manager's lifetime."""
        if not isinstance(name, str) or _NAME.match(name) is None or _BIT.match(name):
            raise SpaceError(
                f"variable name {name!r} must be an identifier that does not end in _<digits>"
            )
        known = self._spaces.get(name)
        if known is None:
            self._spaces[name] = space
        elif known != space:
            raise SignatureMismatchError(
                f"variable {name!r} is bound to {known!r} in this manager, not to {space!r}"
            )

    def space(self, name: str) -> object:
        """The space variable `name` was registered with."""
        try:
            return self._spaces[name]
        except KeyError:
            raise UnknownVariableError(
                f"unknown variable {name!r}; known: {sorted(self._spaces)}"
            ) from None

    @property
    def variables(self) -> dict[str, object]:
        """All registered variables and their spaces."""
        return dict(self._spaces)

    def declare(self, *names: str, bits: int) -> None:
        """Declare the first `bits` bits of each name, interleaving the names bit by bit."""
        if bits < 0:
            raise ValueError(f"bits must be >= 0, got {bits}")
        for n in names:
            if n not in self._spaces:
                raise UnknownVariableError(
                    f"declare {n!r}: register the variable with a space first"
                )
        if len(names) > 1:
            for n in names:
                self._partners[n] = tuple(names)
        new: list[str] = []
        for k in range(bits):
            for n in names:
                if k >= self._nbits.get(n, 0):
                    new.append(bit_name(n, k))
        if new:
            self._bdd.declare(*new)
        for n in names:
            self._nbits[n] = max(self._nbits.get(n, 0), bits)

    def ensure_bits(self, name: str, bits: int) -> None:
        """Declare bits of `name` (and of the names declared interleaved with it) up to `bits`."""
        if self._nbits.get(name, 0) < bits:
            self.declare(*self._partners.get(name, (name,)), bits=bits)

    def group_order(self) -> list[str]:
        """The groups of `layout`, top first (by the level of their top bit); [] without one."""
        if self.layout is None:
            return []
        tops = {g: min((self.level_of(b) for n in names for b in self.bits(n)), default=0)
                for g, names in self.layout.groups.items()}
        return sorted(tops, key=tops.__getitem__)

    def order_record(self) -> JSONObject:
        """What a summary records of the variable order: the groups top first, whether the
        order was given, and the choice a game made between the default layouts (or None)."""
        lay = self.layout
        return {"groups": [*self.group_order()], "given": bool(lay and lay.explicit),
                "chosen_by_game": None if lay is None else lay.chosen}

    def declared_bits(self, name: str) -> int:
        """How many bits of `name` are declared."""
        return self._nbits.get(name, 0)

    def bits(self, name: str, n: int | None = None) -> list[str]:
        """Names of the first `n` bits of `name` (all declared bits if `n` is None)."""
        if name not in self._spaces:
            raise UnknownVariableError(f"unknown variable {name!r}; known: {sorted(self._spaces)}")
        have = self._nbits.get(name, 0)
        n = have if n is None else n
        if n > have:
            self.ensure_bits(name, n)
        return [bit_name(name, k) for k in range(n)]

    def bits_of(self, names: Iterable[str]) -> list[str]:
        """All declared bits of all `names`."""
        return [b for n in names for b in self.bits(n)]

    def level_of(self, bit: str) -> int:
        """The level of a declared bit in the current order."""
        return self._bdd.level_of_var(bit)

    # ------------------------------------------------------------------ functions
    @property
    def true(self) -> Node:
        return self._bdd.true

    @property
    def false(self) -> Node:
        return self._bdd.false

    def var(self, bit: str) -> Node:
        """The BDD of one declared bit."""
        return self._bdd.var(bit)

    def exist(self, bits: Iterable[str], u: Node) -> Node:
        """Existential quantification over `bits`."""
        bits = list(bits)
        return self._bdd.exist(bits, u) if bits else u

    def forall(self, bits: Iterable[str], u: Node) -> Node:
        """Universal quantification over `bits`."""
        bits = list(bits)
        return self._bdd.forall(bits, u) if bits else u

    def and_exists(self, u: Node, v: Node, bits: Iterable[str]) -> Node:
        """The relational product `E bits (u & v)` (one CUDD call where available)."""
        bits = list(bits)
        if not bits:
            return u & v
        if self.backend == "cudd":
            return _cudd().and_exists(u, v, bits)
        if self.backend == "oxidd":
            return self._bdd.and_exists(u, v, bits)
        return self._bdd.exist(bits, u & v)

    def ite(self, c: Node, t: Node, e: Node) -> Node:
        return self._bdd.ite(c, t, e)

    def let(self, mapping: Mapping[str, str | bool], u: Node) -> Node:
        """Rename bits (old bit name -> new bit name; targets must be declared), or fix them
        to constants (bit name -> True / False: a cofactor)."""
        mapping = {k: v for k, v in mapping.items() if k != v}
        return self._bdd.let(mapping, u) if mapping else u

    def cube(self, assignment: Mapping[str, bool]) -> Node:
        """The conjunction of literals of a partial assignment to bits."""
        return self._bdd.cube(dict(assignment))

    def support(self, u: Node) -> set[str]:
        """The bits a BDD depends on."""
        return set(self._bdd.support(u))

    def precision(self, u: Node, prec: Mapping[str, int] | None = None) -> dict[str, int]:
        """How many leading bits of each variable `u` reads, at least `prec`.

        Without `prec`: `{v: 1 + max k}` over the bits `v_k` in `u`'s support. With `prec`: for
        each of its variables `v`, `max(prec[v], that depth)` (other variables are ignored)."""
        if prec is not None and self.backend == "oxidd":
            beyond = {v: self.bits(v)[p:] for v, p in prec.items() if v in self._spaces}
            if not any(self._bdd.reads_any(u, bits) for bits in beyond.values()):
                return dict(prec)  # the common case, without a traversal of u
        depth: dict[str, int] = {}
        for b in self.support(u):
            v, k = split_bit(b)
            if prec is None or v in prec:
                depth[v] = max(depth.get(v, 0), k + 1)
        if prec is None:
            return depth
        return {v: max(p, depth.get(v, 0)) for v, p in prec.items()}

    def count(self, u: Node, nvars: int) -> int:
        """Number of satisfying assignments over `nvars` bits (u's support must fit in them)."""
        if u == self._bdd.false:
            return 0
        return int(self._bdd.count(u, nvars=nvars))

    def pick_iter(self, u: Node, care_bits: Iterable[str]) -> Iterator[dict[str, bool]]:
        """Iterate over the satisfying assignments to `care_bits` (use on small sets only)."""
        return self._bdd.pick_iter(u, care_vars=set(care_bits))

    def pick(self, u: Node, care_bits: Iterable[str] | None = None) -> dict[str, bool] | None:
        """One satisfying assignment, or None for false."""
        return self._bdd.pick(u, care_vars=None if care_bits is None else set(care_bits))

    @staticmethod
    def dag_size(u: Node) -> int:
        """Number of nodes of one BDD."""
        return int(u.dag_size)

    def node_count(self) -> int:
        """Number of live nodes in the manager."""
        return len(self._bdd)

    def memory_in_use(self) -> int:
        """Bytes the engine has allocated (oxidd: an estimate from its node count; autoref: 0)."""
        if self.backend == "oxidd":
            return self._bdd.memory()
        if self.backend != "cudd":
            return 0
        with warnings.catch_warnings():  # dd warns that 'mem' is in bytes since 0.5.7
            warnings.simplefilter("ignore", UserWarning)
            return int(self._bdd.statistics()["mem"])

    def dumps(self, roots: Mapping[str, Node]) -> str:
        """Several named roots as the text of dd's JSON dump (one node a line).

        dd's own `dump` keeps its visited set in a `shelve` database on disk (a folder beside
        the process, 15x slower than the traversal); the same traversal with an in-memory set
        writes the same text, and nothing to disk."""
        if self.backend == "oxidd":
            return self._bdd.dumps(roots)
        from dd import _copy

        buf = io.StringIO()
        functions: dict[str, Any] = dict(roots)  # dd Functions (dd types them as its `_Ref`)
        _copy._dump_json(functions, buf, {})
        return buf.getvalue()

    def loads(self, text: str) -> dict[str, Node]:
        """Named roots from the text of `dumps` of any engine (declares missing bits)."""
        if self.backend == "oxidd":
            return self._bdd.loads(text)
        from dd import _copy

        roots: Any = _copy._load_json(io.StringIO(text), self._bdd, False, {})  # dd Functions
        if not isinstance(roots, dict):
            roots = {str(i): r for i, r in enumerate(roots)}
        return roots

    def node_table(self, roots: Mapping[str, Node]) -> NodeTable:
        """The nodes below several named roots as a table, children before parents (see
        `NodeTable`); constant roots are the references 0 (true) and 1 (false)."""
        if self.backend == "oxidd":
            return NodeTable(*self._bdd.node_rows(roots))
        rows: dict[int, int] = {}
        table = NodeTable([], [], [], [], {})
        bit_of: dict[str, int] = {}

        # u: a dd Function (untyped). A plain recursion: depth is at most the number of bits.
        def ref(u: Any) -> int:
            if u == self._bdd.true:
                return 0
            if u == self._bdd.false:
                return 1
            z = ~u if u.negated else u
            key = int(z)
            row = rows.get(key)
            if row is None:
                low, high = ref(z.low), ref(z.high)
                table.var.append(bit_of.setdefault(z.var, len(bit_of)))
                table.low.append(low)
                table.high.append(high)
                row = rows[key] = len(table.var)
            return 2 * row + int(u.negated)

        table.roots.update({name: ref(u) for name, u in roots.items()})
        table.bits.extend(bit_of)
        return table

    def sizes_in_order(self, roots: Mapping[str, Node], order: Mapping[str, int]
                       ) -> dict[str, int]:
        """The nodes each root would have if its bits were at the levels of `order` (bit name
        -> level; only the relative order counts). The roots are copied, in this manager's
        order, to a scratch manager of the same engine and moved there, so no node here moves;
        under a `max_memory` cap the scratch manager gets what is left of it."""
        table = self.node_table(roots)
        missing = [b for b in table.bits if b not in order]
        if missing:
            raise EngineError(f"the order gives no level to the bits {missing}")
        room = None if self.max_memory is None else self.max_memory - self.memory_in_use()
        if room is not None and room <= 0:
            raise BDDMemoryError(f"no memory is left under max_memory={self.max_memory} for a "
                                 "scratch copy")
        scratch = Manager(self.backend, threads=1, max_memory=room,
                          cache_entries=SCRATCH_CACHE_ENTRIES if self.backend == "oxidd" else None)
        scratch._bdd.declare(*sorted(table.bits, key=self.level_of))
        copies = scratch.from_node_table(table)
        scratch.reorder({b: k for k, b in enumerate(sorted(table.bits, key=order.__getitem__))})
        return {name: Manager.dag_size(u) for name, u in copies.items()}

    def from_node_table(self, table: NodeTable) -> dict[str, Node]:
        """The named roots of a `NodeTable` (its bits must be declared)."""
        if self.backend == "oxidd":
            return dict(self._bdd.from_rows(table.bits, table.var, table.low, table.high,
                                            table.roots))
        nodes = [self._bdd.true]
        bits = [self._bdd.var(b) for b in table.bits]

        def node(r: int) -> Node:
            u = nodes[r >> 1]
            return ~u if r & 1 else u

        for v, low, high in zip(table.var, table.low, table.high, strict=True):
            nodes.append(self._bdd.ite(bits[v], node(high), node(low)))
        return {name: node(r) for name, r in table.roots.items()}

    def dump(self, path: str, roots: Mapping[str, Node]) -> None:
        """Write several named roots to a JSON file."""
        with open(path, "w") as fh:
            fh.write(self.dumps(roots))

    def load(self, path: str) -> dict[str, Node]:
        """Read named roots from a JSON file written by `dump` (declares missing bits)."""
        with open(path) as fh:
            return self.loads(fh.read())

    @property
    def raw(self) -> Any:
        """The underlying engine manager, for backend-specific tuning only."""
        return self._bdd


def balanced(items: Sequence[Node], op: Callable[[Node, Node], Node], unit: Node) -> Node:
    """Fold an associative operation as a balanced tree (`unit` for no items): each node takes
    part in log2(n) operations, not in up to n as in a left fold."""
    level = list(items)
    if not level:
        return unit
    while len(level) > 1:
        nxt = [op(level[k], level[k + 1]) for k in range(0, len(level) - 1, 2)]
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    return level[0]


def is_memory_error(exc: BaseException) -> bool:
    """Whether an exception raised inside the BDD engine means the memory cap was hit.

    Past `max_memory` CUDD returns NULL nodes, which dd.cudd reports as a ValueError about a
    `NULL` pointer; oxidd's adapter raises `BDDMemoryError`. The manager stays usable.
    """
    if isinstance(exc, MemoryError | BDDMemoryError):
        return True
    return isinstance(exc, ValueError | RuntimeError) and "NULL" in str(exc)
