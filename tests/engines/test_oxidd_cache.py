"""oxidd's apply cache: sized from the bits declared before the first operation, or given."""

from __future__ import annotations

import pytest

from redax import Manager
from redax.core.spaces import DynamicCover
from redax.errors import BDDMemoryError, EngineError

ox = pytest.importorskip("redax.core.oxidd_engine", reason="the oxidd extra is not installed")


def _declared(mgr: Manager, names: tuple[str, ...], bits: int) -> Manager:
    for n in names:
        mgr.register(n, DynamicCover(0.0, 1.0))
    mgr.declare(*names, bits=bits)
    return mgr


def test_the_cache_grows_with_the_bits_between_its_bounds() -> None:
    sizes = [ox.cache_entries_for(b) for b in range(0, 100)]
    assert sizes == sorted(sizes)
    assert sizes[0] == ox.MIN_CACHE_ENTRIES and sizes[-1] == ox.MAX_CACHE_ENTRIES
    assert ox.cache_entries_for(2 * 18 + 6) == ox.MIN_CACHE_ENTRIES  # SCOTS's vehicle
    assert ox.cache_entries_for(2 * 21 + 3) == 1 << 20  # 7-bit Dubins
    assert all(s & (s - 1) == 0 for s in sizes)  # powers of two


def test_the_manager_is_made_at_the_first_operation_with_a_cache_for_its_bits() -> None:
    mgr = _declared(Manager("oxidd"), ("a", "b"), 26)  # 52 bits: 2^23 entries
    engine = mgr._bdd
    assert engine._m is None and engine.cache_entries is None
    f = mgr.var("a_3") & ~mgr.var("b_25")
    assert engine.cache_entries == ox.cache_entries_for(52) == 1 << 23
    # the bits keep the levels of their declaration, and later ones follow
    assert [mgr.level_of(f"{n}_{k}") for k in range(2) for n in "ab"] == [0, 1, 2, 3]
    _declared(mgr, ("c",), 3)
    assert mgr.level_of("c_2") == 54
    g = f & mgr.var("c_1")
    assert g != mgr.false and mgr.count(g, 55) == 2 ** 52


def test_a_given_cache_is_kept_and_a_bad_one_is_refused_by_name() -> None:
    mgr = _declared(Manager("oxidd", cache_entries=1 << 20), ("a",), 40)
    _ = mgr.true
    assert mgr._bdd.cache_entries == 1 << 20
    with pytest.raises(EngineError, match="apply cache needs a positive number of entries"):
        Manager("oxidd", cache_entries=0)


def test_a_small_memory_budget_keeps_the_cache_to_an_eighth_of_it() -> None:
    budget = 64 << 20
    mgr = _declared(Manager("oxidd", max_memory=budget), ("a", "b"), 30)
    _ = mgr.true
    assert mgr._bdd.cache_entries * ox.BYTES_PER_CACHE_ENTRY <= budget // 8
    assert mgr._bdd.capacity * ox.BYTES_PER_NODE <= budget


def test_a_cap_set_before_the_first_operation_bounds_the_cache_too() -> None:
    cap = 300 << 20
    mgr = _declared(Manager("oxidd", cache_entries=ox.MAX_CACHE_ENTRIES), ("a", "b"), 30)
    mgr.set_max_memory(cap)  # as `--max-memory` does, after the manager is made
    f = mgr.var("a_1") & mgr.var("b_2")
    engine = mgr._bdd
    assert engine.cache_entries * ox.BYTES_PER_CACHE_ENTRY <= cap // 8
    assert engine.cap * ox.BYTES_PER_NODE >= cap // 2
    assert mgr.count(f, 60) == 2 ** 58


def test_a_cap_below_a_made_cache_is_refused_by_name() -> None:
    mgr = _declared(Manager("oxidd", cache_entries=1 << 22), ("a",), 20)
    _ = mgr.true  # the manager is made: its 84 MB cache stays
    with pytest.raises(BDDMemoryError, match="leaves no room for oxidd's nodes past its"):
        mgr.set_max_memory(50 << 20)


def test_the_cascade_asks_for_the_largest_cache_on_oxidd_only(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from redax.core.bdd import ENGINE_VARIABLE
    from redax.models.lander_cascade import cascade_manager

    monkeypatch.delenv(ENGINE_VARIABLE, raising=False)
    mgr = cascade_manager()
    assert (mgr.backend, mgr.raw.asked) == ("oxidd", ox.MAX_CACHE_ENTRIES)
    monkeypatch.setenv(ENGINE_VARIABLE, "cudd")
    assert cascade_manager().backend == "cudd"  # no oxidd setting reaches another engine
