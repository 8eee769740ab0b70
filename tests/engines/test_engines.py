"""The BDD engines side by side: the same functions, node counts, assignments and files on every
engine, oxidd's garbage collection and memory caps, and what each engine refuses."""

from __future__ import annotations

import gc
import importlib.util
import itertools
import os
import random

import pytest
from hypothesis import given
from hypothesis import strategies as st

from redax import DynamicCover, Interface, Manager
from redax.core.bdd import ENGINE_VARIABLE, THREADS_VARIABLE, default_engine
from redax.errors import BDDMemoryError, EngineError
from redax.files.persist import load_interface, save_interface
from tests.strategies import table_bdd, tables

HAVE_OXIDD = importlib.util.find_spec("oxidd") is not None
needs_oxidd = pytest.mark.skipif(not HAVE_OXIDD, reason="the optional extra redax[oxidd] is not "
                                 "installed")
ENGINES = ["cudd", "autoref", pytest.param("oxidd", marks=needs_oxidd)]
X = DynamicCover(0.0, 1.0)
NBITS = 8


def _manager(engine: str) -> tuple[Manager, list[str]]:
    mgr = Manager(engine)
    mgr.register("x", X)
    mgr.register("y", X)
    mgr.declare("x", "y", bits=NBITS // 2)
    return mgr, mgr.bits_of(["x", "y"])


def _available() -> list[str]:
    return ["cudd", "autoref", *(["oxidd"] if HAVE_OXIDD else [])]


@given(tables(NBITS), tables(NBITS))
def test_every_engine_builds_the_same_functions_with_the_same_node_counts(a: int, b: int) -> None:
    seen = {}
    for engine in _available():
        mgr, bits = _manager(engine)
        f, g = table_bdd(mgr, bits, a), table_bdd(mgr, bits, b)
        h = mgr.and_exists(f, ~g, bits[:3])
        xor = (f & ~g) | (~f & g)
        seen[engine] = (mgr.count(f, NBITS), mgr.count(h, NBITS), mgr.count(xor, NBITS),
                        tuple(sorted(mgr.support(h))), tuple(sorted(mgr.precision(h).items())),
                        f == g, (f & g) == mgr.false)
        if engine != "autoref":  # complement edges: one node per function and its negation
            seen[engine] += (mgr.dag_size(f), mgr.dag_size(h))
    assert len({v for k, v in seen.items() if k != "autoref"}) == 1
    assert seen["autoref"] == seen["cudd"][:len(seen["autoref"])]


@given(tables(NBITS), st.sampled_from(_available()), st.sampled_from(_available()))
def test_a_dump_from_one_engine_loads_on_another_to_the_same_function(
        table: int, src: str, dst: str) -> None:
    a, abits = _manager(src)
    f = table_bdd(a, abits, table)
    if f in (a.true, a.false):
        return  # dd's JSON format holds no constant roots (redax.files.persist saves them by value)
    b, bbits = _manager(dst)
    g = b.loads(a.dumps({"f": f, "not_f": ~f}))
    assert g["f"] == table_bdd(b, bbits, table) and g["not_f"] == ~g["f"]
    assert a.loads(b.dumps(g))["f"] == f  # and back


@given(tables(NBITS))
def test_assignments_are_the_same_on_every_engine(table: int) -> None:
    picked = {}
    for engine in _available():
        mgr, bits = _manager(engine)
        f = table_bdd(mgr, bits, table)
        picked[engine] = sorted(tuple(a[b] for b in bits) for a in mgr.pick_iter(f, bits))
        one = mgr.pick(f, bits)
        assert (one is None) == (f == mgr.false)
        if one is not None:
            assert mgr.cube(one) & f != mgr.false
    assert len({tuple(p) for p in picked.values()}) == 1
    assert len(picked["cudd"]) == bin(table & ((1 << (1 << NBITS)) - 1)).count("1")


@pytest.mark.parametrize("src", ENGINES)
@pytest.mark.parametrize("dst", ENGINES)
def test_a_saved_interface_loads_on_another_engine(src: str, dst: str, tmp_path) -> None:
    mgr = Manager(src)
    u = DynamicCover(-1.0, 1.0)
    f = Interface.io_box(mgr, {"x": X, "u": u}, {"y": X}, {"x": (0.1, 0.6), "u": (-1, 0)},
                         {"y": (0.3, 0.5)}, bits={"x": 5, "u": 2, "y": 6})
    path = tmp_path / "f.redax"
    save_interface(path, f)
    g = load_interface(path, Manager(dst))
    assert g.mgr.backend == dst
    pairs = [(h.mgr.count(h.pred, 13), h.count_nb(), h.prec) for h in (f, g)]
    assert pairs[0] == pairs[1] and pairs[0][0] > 0
    if "autoref" not in (src, dst):
        assert g.nodes == f.nodes
    save_interface(tmp_path / "back.redax", g)
    assert load_interface(tmp_path / "back.redax", mgr) == f


@needs_oxidd
def test_oxidd_collects_its_garbage_and_its_full_store_is_a_bdd_memory_error() -> None:
    from redax.core import oxidd_engine as ox

    cache = ox.MIN_CACHE_ENTRIES * ox.BYTES_PER_CACHE_ENTRY
    mgr = Manager("oxidd", max_memory=cache + 200_000 * ox.BYTES_PER_NODE)  # 200k nodes
    mgr.register("z", DynamicCover(0.0, 1.0))
    bits = mgr.bits("z", 40)
    rng = random.Random(0)
    for _ in range(20_000):  # 20k cubes of 30 literals: 600k nodes of garbage
        mgr.cube({b: rng.random() < 0.5 for b in rng.sample(bits, 30)})
    assert mgr.node_count() < 1000
    acc = mgr.false
    with pytest.raises(BDDMemoryError, match="node store is full"):
        for _ in range(20_000):  # a union of random cubes grows past any store
            acc |= mgr.cube({b: rng.random() < 0.5 for b in rng.sample(bits, 25)})
    del acc
    gc.collect()  # the exception's traceback holds the operands in a frame cycle
    assert mgr.node_count() < 1000 and mgr.exist(bits[:1], mgr.var(bits[0])) == mgr.true


@needs_oxidd
def test_an_oxidd_manager_and_its_node_store_go_with_their_last_reference() -> None:
    import weakref

    mgr = Manager("oxidd")
    mgr.register("z", DynamicCover(0.0, 1.0))
    bits = mgr.bits("z", 4)
    u = mgr.exist(bits[:1], mgr.cube({b: True for b in bits}) | mgr.var(bits[1]))
    raw = weakref.ref(mgr.raw)
    gc.disable()  # no help from the cyclic collector: nothing may hold the manager in a cycle
    try:
        del mgr, u
        assert raw() is None
    finally:
        gc.enable()


@needs_oxidd
def test_a_memory_cap_lowered_later_is_enforced_and_can_be_lifted() -> None:
    mgr = Manager("oxidd")
    mgr.register("z", DynamicCover(0.0, 1.0))
    bits = mgr.bits("z", 40)
    rng = random.Random(1)
    mgr.set_max_memory(mgr.memory_in_use() + 1_000_000)
    acc = mgr.false
    with pytest.raises(BDDMemoryError, match="exceed the memory cap"):
        for _ in range(50_000):
            acc |= mgr.cube({b: rng.random() < 0.5 for b in rng.sample(bits, 25)})
    mgr.set_max_memory(1 << 36)
    assert (acc | mgr.var(bits[0])) != mgr.false and mgr.memory_in_use() > 1_000_000


@needs_oxidd
def test_oxidd_threads_and_orders() -> None:
    one, two = Manager("oxidd"), Manager("oxidd", threads=2)
    assert (one.threads, two.threads) == (1, 2)
    for mgr in (one, two):
        mgr.register("x", X)
        mgr.register("y", X)
        mgr.declare("x", "y", bits=3)
    bits = one.bits_of(["x", "y"])
    f = [table_bdd(m, bits, 0x9F3A_51C7_0E2B_66D4) for m in (one, two)]
    assert one.count(f[0], 6) == two.count(f[1], 6)
    assert one.loads(two.dumps({"f": f[1]}))["f"] == f[0]
    levels = {b: k for k, b in enumerate(reversed(bits))}
    one.reorder(levels)
    assert [one.level_of(b) for b in bits] == [levels[b] for b in bits]
    assert one.loads(two.dumps({"f": f[1]}))["f"] == f[0]  # the same function after reordering


@given(tables(NBITS), tables(NBITS), st.permutations(range(NBITS)),
       st.sampled_from(_available()))
def test_sizes_in_another_order_are_those_after_moving_and_nothing_moves(
        a: int, b: int, perm: list[int], engine: str) -> None:
    mgr, bits = _manager(engine)
    roots = {"f": table_bdd(mgr, bits, a), "g": table_bdd(mgr, bits, b), "t": mgr.true}
    levels = {b: perm[k] for k, b in enumerate(bits)}
    before = {b: mgr.level_of(b) for b in bits}
    sizes = mgr.sizes_in_order(roots, levels)
    assert {b: mgr.level_of(b) for b in bits} == before  # counted elsewhere
    mgr.reorder(levels)
    assert sizes == {name: mgr.dag_size(u) for name, u in roots.items()}


@pytest.mark.parametrize("engine", ENGINES)
def test_sizes_in_another_order_need_every_bit_placed_and_room_under_the_cap(engine: str) -> None:
    mgr, bits = _manager(engine)
    f = table_bdd(mgr, bits, 0x9F3A_51C7_0E2B_66D4)
    with pytest.raises(EngineError, match="no level"):
        mgr.sizes_in_order({"f": f}, {b: k for k, b in enumerate(bits[1:])})
    if engine == "autoref":  # no cap
        return
    if engine == "cudd":  # nothing is left
        mgr.set_max_memory(mgr.memory_in_use())
    else:  # room for 4,096 nodes, not for a scratch manager's apply cache besides
        from redax.core.oxidd_engine import BYTES_PER_NODE
        mgr.set_max_memory(mgr.memory_in_use() + 4096 * BYTES_PER_NODE)
    with pytest.raises(BDDMemoryError):
        mgr.sizes_in_order({"f": f}, {b: k for k, b in enumerate(reversed(bits))})


def test_the_engine_switch_and_what_engines_refuse(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(EngineError, match="unknown BDD backend 'sylvan'"):
        Manager("sylvan")
    monkeypatch.setenv(ENGINE_VARIABLE, "autoref")
    assert Manager().backend == "autoref"
    with pytest.raises(EngineError, match="max_memory must be positive, got 0"):
        Manager(max_memory=0)
    if HAVE_OXIDD:
        monkeypatch.setenv(ENGINE_VARIABLE, "oxidd")
        monkeypatch.setenv(THREADS_VARIABLE, "2")
        assert (Manager().backend, Manager().threads) == ("oxidd", 2)
        monkeypatch.setenv(THREADS_VARIABLE, "two")
        with pytest.raises(EngineError, match="REDAX_BDD_THREADS='two'"):
            Manager()
        monkeypatch.delenv(THREADS_VARIABLE)
        with pytest.raises(EngineError, match="positive number of threads, got 0"):
            Manager("oxidd", threads=0)
        with pytest.raises(EngineError, match="no dynamic variable reordering"):
            Manager("oxidd", reordering=True)
        with pytest.raises(EngineError, match="cannot sift"):
            Manager("oxidd", threads=1).reorder()


def test_the_default_engine_is_oxidd_and_cudd_where_reordering_is_asked(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENGINE_VARIABLE, raising=False)
    assert default_engine() == ("oxidd" if HAVE_OXIDD else "cudd")
    assert Manager().backend == default_engine()
    assert Manager(reordering=True).backend == "cudd"
    monkeypatch.setenv(ENGINE_VARIABLE, "cudd")
    assert Manager().backend == "cudd"


@pytest.mark.parametrize("engine", ENGINES)
def test_precision_is_the_depth_read_and_ignores_other_variables(engine: str) -> None:
    mgr, _ = _manager(engine)
    f = mgr.var("x_2") & ~mgr.var("y_0")
    assert mgr.precision(f) == {"x": 3, "y": 1}
    assert mgr.precision(f, {"x": 1}) == {"x": 3}
    assert mgr.precision(f, {"x": 4, "y": 2}) == {"x": 4, "y": 2}
    assert mgr.precision(mgr.true, {"x": 0}) == {"x": 0}
    for k, j in itertools.product(range(4), range(4)):
        g = mgr.var(f"x_{k}") | mgr.var(f"y_{j}")
        assert mgr.precision(g, {"x": 2, "y": 2}) == {"x": max(2, k + 1), "y": max(2, j + 1)}


@needs_oxidd
@pytest.mark.parametrize("game", ["random", "exhaustive"])
def test_the_benchmark_games_win_the_same_states_on_every_engine(game: str) -> None:
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    spec = importlib.util.spec_from_file_location(
        "bench_engines", os.path.join(root, "scripts", "bench_engines.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    runs = [bench.one_run(e, game, 5, 2000) for e in (("cudd", 1), ("oxidd", 1), ("oxidd", 2))]
    keys = {(r["steps"], r["winning"], r["nodes"]) for r in runs}
    assert len(keys) == 1 and runs[0]["winning"] > 0
