"""oxidd reads node tables through its own DDDMP import (`redax.core.dddmp_text`): the text is
what Python's formatting writes, and the functions are those of one `ite` per row, in the same
manager and in a fresh one, also for tables with complemented then-edges (made regular first),
and where DDDMP cannot say them (a manager whose levels differ from the table's bit order) the
rows go through `ite` instead."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax.core.bdd import Manager, NodeTable
from redax.core.dddmp_text import ascii_columns, regular_then, write_dddmp
from redax.core.spaces import DynamicCover
from redax.errors import EngineError

pytestmark = pytest.mark.skipif(importlib.util.find_spec("oxidd") is None,
                                reason="needs redax[oxidd]")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-(2 ** 31) + 1, 2 ** 31 - 1), min_size=1, max_size=40))
def test_fields_are_right_aligned_decimal_numbers(values) -> None:
    col = np.array(values, dtype=np.int64)
    width = len(str(int(np.abs(col).max()))) + 2
    text = ascii_columns([col, -col], [width, width]).decode()
    assert text == "".join(f"{v:>{width}d}{-v:>{width}d}\n" for v in values)


def _declared(order: tuple[str, str]) -> Manager:
    mgr = Manager("oxidd")
    for name in order:
        mgr.register(name, DynamicCover(0.0, 1.0))
        mgr.declare(name, bits=3)
    return mgr


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=6, max_size=6), max_size=20))
def test_a_table_reads_back_as_the_same_functions(rows) -> None:
    mgr = _declared(("a", "b"))
    bits = [*mgr.bits("a"), *mgr.bits("b")]
    u = mgr.false
    for row in rows:
        u |= mgr.cube(dict(zip(bits, row, strict=True)))
    roots = {"u": u, "not_u": ~u, "t": mgr.true, "f": mgr.false, "a0": mgr.var(bits[0])}
    table = mgr.node_table(roots)
    args = (table.bits, table.var, table.low, table.high, table.roots)
    engine = mgr._bdd
    by_ite = engine._from_rows_by_ite(*args)
    assert mgr.from_node_table(table) == roots == by_ite
    for order in (("a", "b"), ("b", "a")):  # the same levels, then the other order
        fresh = _declared(order)
        back = fresh.from_node_table(table)
        for name, r in roots.items():
            assert fresh.count(back[name], 6) == mgr.count(r, 6), (order, name)
            for row in rows:
                cube = dict(zip(bits, row, strict=True))
                assert (back[name] & fresh.cube(cube) == fresh.false) == \
                    (r & mgr.cube(cube) == mgr.false), (order, name, row)


def test_a_node_number_past_32_bits_is_refused_by_name(tmp_path) -> None:
    with open(tmp_path / "big.dddmp", "wb") as fh, \
            pytest.raises(EngineError, match="exceeds the 32-bit node numbers"):
        write_dddmp(fh, [0], [0], [2 ** 33], [2], 1)


@st.composite
def _tables(draw):
    """A node table over 4 bits, children first, any reference complemented, and roots."""
    var, low, high = [], [], []
    for k in range(draw(st.integers(1, 12))):
        v = draw(st.integers(0, 3))
        below = [0] + [j + 1 for j in range(k) if var[j] > v]
        var.append(v)
        low.append(2 * draw(st.sampled_from(below)) + draw(st.integers(0, 1)))
        high.append(2 * draw(st.sampled_from(below)) + draw(st.integers(0, 1)))
    roots = draw(st.lists(st.integers(0, 2 * len(var) + 1), min_size=1, max_size=4))
    return var, low, high, roots


def _value(var, low, high, ref: int, x: list[bool]) -> bool:
    """The table's function `ref` at the assignment `x` (row 0 is true)."""
    negated = False
    while ref >> 1:
        negated ^= bool(ref & 1)
        k = (ref >> 1) - 1
        ref = high[k] if x[var[k]] else low[k]
    return negated == bool(ref & 1)  # row 0 is true: an odd number of complements is false


@settings(max_examples=80, deadline=None)
@given(_tables())
def test_regular_then_edges_keep_every_function(table) -> None:
    var, low, high, roots = table
    lo2, hi2, roots2 = regular_then(low, high, roots)
    assert not (hi2 & 1).any()
    for n in range(16):
        x = [bool(n >> b & 1) for b in range(4)]
        for a, b in zip(roots, roots2.tolist(), strict=True):
            assert _value(var, low, high, a, x) == _value(var, lo2.tolist(), hi2.tolist(), b, x)


@settings(max_examples=40, deadline=None)
@given(_tables())
def test_complemented_then_edges_import_as_by_ite(table) -> None:
    var, low, high, roots = table
    mgr = _declared(("a", "b"))
    bits = [*mgr.bits("a")[:2], *mgr.bits("b")[:2]]
    bits.sort(key=mgr.level_of)
    named = {f"r{k}": r for k, r in enumerate(roots)}
    assert mgr.from_node_table(NodeTable(bits, var, low, high, named)) == \
        mgr._bdd._from_rows_by_ite(bits, var, low, high, named)
