"""Dense tables of BDDs against their truth tables, on every engine: any bit order asked for,
any manager order, several BDDs at once sharing (complemented) nodes, constants included."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from redax import DynamicCover, Manager
from redax.core.bdd import balanced
from redax.core.dense import bits_tables, grid_first, grid_tables
from tests.engines.test_engines import _available
from tests.strategies import table_bdd, tables

NBITS = 6


def _expected(table: int, perm: list[int]) -> np.ndarray:
    """Entry c: bit m of `table`, where c lists the bits `perm` (MSB first) and m the
    declared bits (MSB first)."""
    out = np.zeros(1 << NBITS, dtype=bool)
    for c in range(1 << NBITS):
        m = 0
        for k, b in enumerate(perm):
            if (c >> (NBITS - 1 - k)) & 1:
                m |= 1 << (NBITS - 1 - b)
        out[c] = bool((table >> m) & 1)
    return out


@given(tables(NBITS), tables(NBITS), st.permutations(range(NBITS)),
       st.permutations(range(NBITS)), st.sampled_from(_available()))
def test_bits_tables_are_the_truth_tables(a: int, b: int, perm: list[int], order: list[int],
                                          engine: str) -> None:
    mgr = Manager(engine)
    mgr.register("x", DynamicCover(0.0, 1.0))
    mgr.declare("x", bits=NBITS)
    bits = mgr.bits("x")
    mgr.reorder({bits[k]: level for level, k in enumerate(order)})
    f, g = table_bdd(mgr, bits, a), table_bdd(mgr, bits, b)
    asked = [bits[k] for k in perm]
    full = (1 << (1 << NBITS)) - 1
    got = bits_tables(mgr, [f, ~f, f & g, mgr.true, mgr.false], asked)
    for table, want in zip(got, (a, full & ~a, a & b, full, 0), strict=True):
        assert np.array_equal(table, _expected(want, perm))


@given(st.lists(tables(NBITS), min_size=1, max_size=4), st.booleans(),
       st.sampled_from(_available()))
def test_grid_first_is_the_first_set_holding_each_cell(sets: list[int], nested: bool,
                                                       engine: str) -> None:
    mgr = Manager(engine)
    space = DynamicCover(0.0, 1.0)
    mgr.register("x", space)
    mgr.register("y", space)
    mgr.declare("x", "y", bits=NBITS // 2)
    bits = mgr.bits_of(["x", "y"])
    nodes = [table_bdd(mgr, bits, t) for t in sets]
    if nested:
        nodes = [balanced(nodes[:k + 1], lambda a, b: a | b, mgr.false) for k in range(len(nodes))]
    variables = [(v, space, NBITS // 2) for v in ("x", "y")]
    want = np.full((1 << NBITS // 2,) * 2, -1)
    for k, table in reversed(list(enumerate(grid_tables(mgr, nodes, variables)))):
        want[table] = k
    assert np.array_equal(grid_first(mgr, nodes, variables), want)
