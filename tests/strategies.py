"""Hypothesis strategies and helpers shared by the tests.

Random interfaces are small: a few variables of 1-3 bits each. A predicate is a random truth table
over the bits (an integer whose bit m is the value at minterm m, the minterm's code read most
significant bit first) turned into a BDD by Shannon expansion. Strategies that build BDDs take the
manager as an argument, so a test makes a fresh `Manager()` per example and draws into it:

    @given(st.data(), signatures())
    def test_something(data, sig):
        mgr = Manager()
        f = data.draw(interfaces(sig)).build(mgr)
        g = data.draw(abstractions(sig)).apply(f)   # g <= f

Strategies return plain data (truth tables as integers), never BDD nodes: hypothesis keeps drawn
values in reference cycles, and CUDD managers must not die inside a garbage cycle with their nodes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from hypothesis import strategies as st

from redax import DynamicCover, FixedCover, Interface, Manager
from redax.core.bdd import Node
from redax.core.spaces import Space

MAX_TOTAL_BITS = 9
"""Cap on the bits of a random signature (truth tables have 2^bits entries)."""


# ------------------------------------------------------------------------------ truth tables
def table_bdd(mgr: Manager, bits: Sequence[str], table: int) -> Node:
    """BDD over `bits` (MSB first) true at minterm m iff bit m of `table` is set."""
    n = len(bits)
    full = (1 << (1 << n)) - 1
    table &= full
    if table == 0:
        return mgr.false
    if table == full:
        return mgr.true
    half = 1 << (n - 1)
    low = table & ((1 << half) - 1)
    high = table >> half
    return mgr.ite(mgr.var(bits[0]), table_bdd(mgr, bits[1:], high), table_bdd(mgr, bits[1:], low))


def minterms_bdd(mgr: Manager, bits: Sequence[str], minterms: Iterable[int]) -> Node:
    """BDD over `bits` (MSB first) of a set of minterm codes."""
    table = 0
    for m in minterms:
        table |= 1 << int(m)
    return table_bdd(mgr, bits, table)


def bernoulli_table(nbits: int, density: float, seed: int) -> int:
    """A truth table over `nbits` bits whose minterms are each true with probability `density`."""
    rng = np.random.default_rng(seed)
    ones = rng.random(1 << nbits) < density
    return int.from_bytes(np.packbits(ones, bitorder="little").tobytes(), "little")


def tables(nbits: int) -> st.SearchStrategy[int]:
    """Random truth tables over `nbits` bits: the constants, hypothesis' own integers (which
    shrink well but are mostly sparse), and tables of density 0.1 to 0.9."""
    full = (1 << (1 << nbits)) - 1
    dense = st.builds(bernoulli_table, st.just(nbits), st.sampled_from([0.1, 0.3, 0.5, 0.7, 0.9]),
                      st.integers(0, 2**32 - 1))
    return st.one_of(st.just(0), st.just(full), st.integers(min_value=0, max_value=full), dense)


# ------------------------------------------------------------------------------ spaces
def small_spaces(dynamic: bool | None = None, periodic: bool | None = None, max_bits: int = 3
                 ) -> st.SearchStrategy[tuple[Space, int]]:
    """(space, bits): a DynamicCover at 1..max_bits bits or a FixedCover of 2..2^max_bits bins.

    `dynamic` / `periodic` force the kind (None: either).
    """
    per = st.booleans() if periodic is None else st.just(periodic)
    lb = st.sampled_from([0.0, -1.0, -3.5])
    width = st.sampled_from([1.0, 8.0, 6.25])

    def dyn(args: tuple[float, float, bool, int]) -> tuple[Space, int]:
        a, w, p, n = args
        return DynamicCover(a, a + w, periodic=p), n

    def fixed(args: tuple[float, float, bool, int]) -> tuple[Space, int]:
        a, w, p, bins = args
        if p and bins % 2:
            bins += 1
        bins = min(bins, 1 << max_bits)
        space = FixedCover(a, a + w, bins, periodic=p)
        return space, space.num_bits

    d = st.tuples(lb, width, per, st.integers(1, max_bits)).map(dyn)
    f = st.tuples(lb, width, per, st.integers(2, 1 << max_bits)).map(fixed)
    if dynamic is None:
        return st.one_of(d, f)
    return d if dynamic else f


# ------------------------------------------------------------------------------ signatures
@dataclass(frozen=True)
class Signature:
    """Inputs and outputs with their spaces, and the precision of every variable."""

    inputs: dict[str, Space] = field(default_factory=dict)
    outputs: dict[str, Space] = field(default_factory=dict)
    bits: dict[str, int] = field(default_factory=dict)

    @property
    def vars(self) -> dict[str, Space]:
        return {**self.inputs, **self.outputs}

    @property
    def total_bits(self) -> int:
        return sum(self.bits.values())

    def declare(self, mgr: Manager) -> None:
        """Register every variable with `mgr` and declare its bits."""
        for name, space in self.vars.items():
            mgr.register(name, space)
            mgr.ensure_bits(name, self.bits[name])

    def var_bits(self, mgr: Manager, names: Iterable[str] | None = None) -> list[str]:
        """Bits of `names` (default: inputs then outputs) at this signature's precision."""
        names = list(self.vars) if names is None else list(names)
        return [b for n in names for b in mgr.bits(n, self.bits[n])]

    def valid(self, mgr: Manager, names: Iterable[str] | None = None) -> Node:
        """BDD of the valid codes of `names` (default: all variables)."""
        out = mgr.true
        for n in self.vars if names is None else names:
            out &= self.vars[n].space_bdd(mgr, n, self.bits[n])
        return out


def signatures(n_inputs: int | tuple[int, int] = 2, n_outputs: int | tuple[int, int] = (1, 2),
               dynamic: bool | None = None, max_bits: int = 3,
               max_total_bits: int = MAX_TOTAL_BITS,
               in_names: Sequence[str] = ("x", "u", "w"),
               out_names: Sequence[str] = ("y", "z", "v")) -> st.SearchStrategy[Signature]:
    """Random small signatures: inputs named x, u, w ... and outputs y, z, v ... (in order)."""

    def count(n: int | tuple[int, int]) -> st.SearchStrategy[int]:
        return st.just(n) if isinstance(n, int) else st.integers(*n)

    @st.composite
    def build(draw: st.DrawFn) -> Signature:
        ni, no = draw(count(n_inputs)), draw(count(n_outputs))
        spaces = st.lists(small_spaces(dynamic, max_bits=max_bits), min_size=ni + no,
                          max_size=ni + no)
        drawn = draw(spaces.filter(lambda s: sum(n for _, n in s) <= max_total_bits))
        names = list(in_names[:ni]) + list(out_names[:no])
        sp = {n: s for n, (s, _) in zip(names, drawn, strict=True)}
        bits = {n: b for n, (_, b) in zip(names, drawn, strict=True)}
        return Signature({n: sp[n] for n in names[:ni]}, {n: sp[n] for n in names[ni:]}, bits)

    return build()


# ------------------------------------------------------------------------------ interfaces
@dataclass(frozen=True)
class InterfaceSpec:
    """A random interface as plain data: `I & R & valid` with truth tables I (over the input
    bits; which inputs accept) and R (over all bits; the output sets). Build it in a manager."""

    sig: Signature
    accept: int
    relation: int

    def build(self, mgr: Manager) -> Interface:
        sig = self.sig
        sig.declare(mgr)
        accept = table_bdd(mgr, sig.var_bits(mgr, sig.inputs), self.accept)
        rel = table_bdd(mgr, sig.var_bits(mgr), self.relation)
        pred = accept & rel & sig.valid(mgr)
        return Interface(mgr, sig.inputs, sig.outputs, pred, bits=sig.bits)


def interfaces(sig: Signature, blocking: bool = True) -> st.SearchStrategy[InterfaceSpec]:
    """Random interfaces of signature `sig` (`.build(mgr)` each draw); with `blocking` False
    every input accepts wherever R gives it outputs."""
    nin = sum(sig.bits[n] for n in sig.inputs)
    everything = (1 << (1 << nin)) - 1
    accept = tables(nin) if blocking else st.just(everything)
    return st.builds(InterfaceSpec, st.just(sig), accept, tables(sig.total_bits))


@dataclass(frozen=True)
class AbstractionSpec:
    """A random abstraction as plain data: truth tables of blocked inputs B and extra outputs N.

    `apply(f) = ~B & nb f & (f | N & valid)` abstracts f: its non-blocking inputs `~B & nb f`
    imply nb f, and `nb A & f` implies A.
    """

    blocked: int
    extra: int

    def apply(self, f: Interface) -> Interface:
        mgr = f.mgr
        ibits, obits = f.input_bits, f.output_bits
        blocked = table_bdd(mgr, ibits, self.blocked)
        extra = table_bdd(mgr, ibits + obits, self.extra) & f.valid()
        nb = mgr.exist(obits, f.pred)
        pred = ~blocked & nb & (f.pred | extra)
        return Interface.from_checked(mgr, f.inputs, f.outputs, pred, f.prec, f.meta)


def abstractions(of: Signature | Interface) -> st.SearchStrategy[AbstractionSpec]:
    """Random abstraction specs for interfaces shaped like `of` (`.apply(f)` each draw)."""
    bits = of.bits if isinstance(of, Signature) else of.prec
    nin = sum(bits[n] for n in of.inputs)
    return st.builds(AbstractionSpec, tables(nin), tables(sum(bits.values())))


# ------------------------------------------------------------------ covers and their faces
finite = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)


@st.composite
def intervals(draw) -> tuple[float, float]:
    a, b = draw(finite), draw(finite)
    if a == b:
        b = np.nextafter(a, np.inf) if draw(st.booleans()) else a + 1.0
    return min(a, b), max(a, b)


@st.composite
def covers(draw, max_bits: int = 62) -> tuple[Space, int]:
    """A dynamic cover at 0..`max_bits` bits or a fixed cover of 1..5000 bins, periodic or
    not."""
    lb, ub = draw(intervals())
    periodic = draw(st.booleans())
    if draw(st.booleans()):
        return DynamicCover(lb, ub, periodic=periodic), draw(st.integers(0, max_bits))
    bins = draw(st.integers(1, 5000))
    space = FixedCover(lb, ub, bins + (bins % 2 if periodic else 0), periodic=periodic)
    return space, space.num_bits


def face_indices(m: int, rng: np.random.Generator) -> np.ndarray:
    if m <= 256:
        return np.arange(m + 1)
    return np.unique(np.concatenate([[0, 1, 2, m - 2, m - 1, m], rng.integers(0, m + 1, 200)]))


def faces(space: Space, nbits: int, idx: np.ndarray) -> np.ndarray:
    """Face i: the lower end of cell i, and the upper end of the last cell for i = m."""
    m = space.ncells(nbits)
    lower = np.asarray(space.cell_bounds(np.minimum(idx, m - 1), nbits)[0], dtype=float)
    upper = np.asarray(space.cell_bounds(m - 1, nbits)[1], dtype=float)
    return np.where(idx == m, upper, lower)


def probes(space: Space, nbits: int, seed: int) -> np.ndarray:
    """Faces, their float neighbours and random floats, within the space's domain."""
    rng = np.random.default_rng(seed)
    f = faces(space, nbits, face_indices(space.ncells(nbits), rng))
    pts = np.concatenate([f, np.nextafter(f, -np.inf), np.nextafter(f, np.inf),
                          space.lb + rng.random(200) * (space.ub - space.lb),
                          [space.lb, space.ub]])
    keep = (pts >= space.lb) & ((pts < space.ub) if space.periodic else (pts <= space.ub))
    return pts[keep]
