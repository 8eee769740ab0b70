"""Bit-vector encodings and interval BDDs, checked exhaustively on small widths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import Manager
from redax.core.bitvec import IntervalBDDs, code_bdd, from_bits, gray, interval_bdd, to_bits, ungray


def _codes_of(mgr: Manager, node, bits: list[str]) -> set[int]:
    n = len(bits)
    return {sum(int(a[b]) << (n - 1 - k) for k, b in enumerate(bits))
            for a in mgr.pick_iter(node, bits)}


def test_gray_code_table_for_three_bits() -> None:
    assert [gray(i) for i in range(8)] == [0, 1, 3, 2, 6, 7, 5, 4]
    assert [ungray(g, 3) for g in [0, 1, 3, 2, 6, 7, 5, 4]] == list(range(8))


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 62), st.lists(st.integers(0, 2**62 - 1), min_size=1, max_size=30))
def test_ungray_inverts_gray_and_neighbours_differ_in_one_bit(n, values) -> None:
    idx = np.asarray(values, dtype=np.int64) & ((1 << n) - 1)
    g = gray(idx)
    assert np.array_equal(ungray(g, n), idx)
    nxt = (idx + 1) & ((1 << n) - 1)
    diff = (g ^ gray(nxt)).astype(np.uint64)
    assert np.all(np.bitwise_count(diff) == 1)


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 20), st.integers(0, 20), st.integers(0, 2**20 - 1))
def test_gray_prefix_is_gray_code_of_enclosing_cell(n, k, i) -> None:
    k = min(k, n)
    i &= (1 << n) - 1
    assert gray(i) >> (n - k) == gray(i >> (n - k))


def test_to_bits_from_bits_round_trip_msb_first() -> None:
    assert to_bits(6, 3).tolist() == [True, True, False]
    assert to_bits(np.array([1, 4]), 3).tolist() == [[False, False, True], [True, False, False]]
    assert from_bits([True, False, True]) == 5
    codes = np.arange(64)
    assert np.array_equal(from_bits(to_bits(codes, 6)), codes)


@pytest.mark.parametrize("use_gray", [False, True])
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_interval_bdd_is_exactly_the_range_for_every_lo_hi(n: int, use_gray: bool) -> None:
    mgr = Manager()
    mgr.register("x", object())
    bits = mgr.bits("x", n)
    for lo in range(-1, (1 << n) + 1):
        for hi in range(-1, (1 << n) + 1):
            node = interval_bdd(mgr, bits, lo, hi, use_gray=use_gray)
            idx = range(max(lo, 0), min(hi, (1 << n) - 1) + 1)
            want = {gray(i) if use_gray else i for i in idx}
            assert _codes_of(mgr, node, bits) == want, (lo, hi)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 12), st.booleans(),
       st.lists(st.tuples(st.integers(-3, 4100), st.integers(-3, 4100)), min_size=1, max_size=25))
def test_one_interval_memo_serves_many_intervals_exactly(n, use_gray, pairs) -> None:
    # The memo shares sub-interval BDDs between calls; each answer is still its own interval.
    mgr = Manager()
    mgr.register("x", object())
    bits = mgr.bits("x", n)
    memo = IntervalBDDs(mgr, bits, use_gray)
    for lo, hi in pairs:
        idx = range(max(lo, 0), min(hi, (1 << n) - 1) + 1)
        want = {gray(i) if use_gray else i for i in idx}
        assert _codes_of(mgr, memo(lo, hi), bits) == want, (lo, hi)


def test_interval_bdd_of_many_bits_has_linear_size() -> None:
    mgr = Manager()
    mgr.register("x", object())
    bits = mgr.bits("x", 40)
    node = interval_bdd(mgr, bits, 123_456_789, 987_654_321_012, use_gray=True)
    assert mgr.count(node, 40) == 987_654_321_012 - 123_456_789 + 1
    assert mgr.dag_size(node) <= 2 * 40 + 2


def test_code_bdd_is_one_minterm() -> None:
    mgr = Manager()
    mgr.register("x", object())
    bits = mgr.bits("x", 4)
    node = code_bdd(mgr, bits, 0b1010)
    assert _codes_of(mgr, node, bits) == {0b1010}
