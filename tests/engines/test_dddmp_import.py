"""oxidd reads node tables through its own DDDMP import (`redax.core.dddmp_text`): the text is
what Python's formatting writes, and the functions are those of one `ite` per row, in the same
manager and in a fresh one, and where DDDMP cannot say them (a manager whose levels differ
from the table's bit order) the rows go through `ite` instead."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax.core.bdd import Manager
from redax.core.dddmp_text import ascii_columns, write_dddmp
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
