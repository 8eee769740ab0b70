"""Random small relational interfaces for predecessor tests (controlled blocking density)."""

from __future__ import annotations

import random

from redax import DiscreteSet, DynamicCover, Interface, Manager
from tests.strategies import table_bdd

X = DynamicCover(0.0, 1.0)
W = DynamicCover(-1.0, 1.0)
U = DiscreteSet(2)
SPACES = {"x1": X, "x1n": X, "x2": X, "x2n": X, "u": U, "w": W, "w2": W}
BITS = {"x1": 2, "x1n": 2, "x2": 2, "x2n": 2, "u": 1, "w": 2, "w2": 2}


def manager() -> Manager:
    mgr = Manager()
    for n, s in SPACES.items():
        mgr.register(n, s)
    mgr.declare("x1", "x1n", bits=3)
    mgr.declare("x2", "x2n", bits=2)
    mgr.declare("u", bits=1)
    mgr.declare("w", "w2", bits=2)
    return mgr


def relation(mgr: Manager, ins: list[str], outs: list[str], rng: random.Random,
             p_block: float = 0.25, p_out: float = 0.25) -> Interface:
    """A random interface: each input minterm blocks with `p_block`, else each output minterm
    is allowed with `p_out` (at least one)."""
    ibits = [b for n in ins for b in mgr.bits(n, BITS[n])]
    obits = [b for n in outs for b in mgr.bits(n, BITS[n])]
    no = 1 << len(obits)
    table = 0
    for i in range(1 << len(ibits)):
        if rng.random() < p_block:
            continue
        row = [o for o in range(no) if rng.random() < p_out] or [rng.randrange(no)]
        for o in row:
            table |= 1 << (i * no + o)
    pred = table_bdd(mgr, ibits + obits, table)
    return Interface(mgr, {n: SPACES[n] for n in ins}, {n: SPACES[n] for n in outs}, pred,
                     bits={n: BITS[n] for n in (*ins, *outs) if SPACES[n].dynamic})


def random_sink(mgr: Manager, rng: random.Random, fine: bool = False, p: float = 0.6
                ) -> Interface:
    """A random set over x1, x2 (x1 at 3 bits, finer than the dynamics, when `fine`)."""
    b1 = 3 if fine else 2
    bits = mgr.bits("x1", b1) + mgr.bits("x2", 2)
    table = sum(1 << m for m in range(1 << len(bits)) if rng.random() < p)
    return Interface.sink(mgr, {"x1": X, "x2": X}, table_bdd(mgr, bits, table),
                          bits={"x1": b1, "x2": 2})


STRUCTURES = {
    "parallel": [(["x1", "u"], ["x1n"]), (["x1", "x2", "u"], ["x2n"])],
    "series_chain": [(["x1", "u"], ["w"]), (["w", "x2"], ["x2n"]), (["x1", "w"], ["x1n"])],
    "two_outputs": [(["x1", "x2", "u"], ["x1n", "w"]), (["w", "x2"], ["x2n"])],
    "deep_chain": [(["u"], ["w"]), (["w", "x1"], ["w2"]), (["w2", "x2"], ["x2n", "x1n"])],
}
STATES = [("x1", "x1n"), ("x2", "x2n")]
