"""The BDD manager and the Interface class: variables, precision, constructors, counting."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    ControlPre,
    DiscreteSet,
    DynamicCover,
    EmbeddedGrid,
    FixedCover,
    Interface,
    Manager,
    ReachAvoidGame,
)
from redax.core.bdd import bit_name, split_bit
from redax.core.ops import ihide, nonblock, ohide
from tests.strategies import small_spaces

X = DynamicCover(0.0, 8.0)
TH = DynamicCover(-np.pi, np.pi, periodic=True)


# ------------------------------------------------------------------------------ manager
def test_bit_names_round_trip() -> None:
    assert bit_name("px_next", 3) == "px_next_3"
    assert split_bit("px_next_3") == ("px_next", 3)


def test_declare_interleaves_state_pairs_msb_first(mgr: Manager) -> None:
    mgr.register("x", X)
    mgr.register("x_next", X)
    mgr.declare("x", "x_next", bits=3)
    levels = {b: mgr.level_of(b) for b in mgr.bits("x") + mgr.bits("x_next")}
    assert sorted(levels, key=levels.get) == ["x_0", "x_next_0", "x_1", "x_next_1", "x_2",
                                              "x_next_2"]
    # asking for more bits of one keeps the pair interleaved
    mgr.ensure_bits("x", 4)
    assert mgr.declared_bits("x") == mgr.declared_bits("x_next") == 4
    assert mgr.level_of("x_next_3") == mgr.level_of("x_3") + 1


def test_quantifiers_and_relational_product(mgr: Manager) -> None:
    mgr.register("a", X)
    mgr.register("b", X)
    a0, a1 = (mgr.var(b) for b in mgr.bits("a", 2))
    b0 = mgr.var(mgr.bits("b", 1)[0])
    u, v = (a0 & b0) | a1, ~a0 | b0
    assert mgr.exist(["a_0"], a0 & b0) == b0
    assert mgr.forall(["a_0"], a0 | b0) == b0
    assert mgr.and_exists(u, v, ["a_0", "b_0"]) == mgr.exist(["a_0", "b_0"], u & v)
    assert mgr.exist([], u) == u and mgr.forall([], u) == u
    assert mgr.and_exists(u, v, []) == u & v


def test_rename_count_pick_support(mgr: Manager) -> None:
    mgr.register("a", X)
    mgr.register("b", X)
    a = X.box_bdd(mgr, "a", (1.5, 4.5), 3)  # cells 1..4
    mgr.ensure_bits("b", 3)  # let's targets must be declared
    b = mgr.let({f"a_{k}": f"b_{k}" for k in range(3)}, a)
    assert b == X.box_bdd(mgr, "b", (1.5, 4.5), 3)
    assert mgr.count(a, 3) == 4 and mgr.count(mgr.false, 3) == 0
    assert mgr.support(b) <= set(mgr.bits("b", 3))
    assert len(list(mgr.pick_iter(a, mgr.bits("a", 3)))) == 4
    assert mgr.pick(mgr.false) is None
    assert mgr.pick(a, mgr.bits("a", 3)) is not None
    assert mgr.dag_size(mgr.true) == 1 and mgr.node_count() > 0


def test_dump_and_load_several_roots(mgr: Manager, tmp_path) -> None:
    mgr.register("a", X)
    a = X.box_bdd(mgr, "a", (1.5, 4.5), 3)
    c = X.box_bdd(mgr, "a", (6.0, 8.0), 2)
    path = str(tmp_path / "roots.json")
    mgr.dump(path, {"a": a, "c": c})
    other = Manager()
    roots = other.load(path)
    assert set(roots) == {"a", "c"}
    assert other.count(roots["a"], 3) == 4 and other.count(roots["c"], 2) == 1


def test_variables_registry(mgr: Manager) -> None:
    mgr.register("x", X)
    mgr.register("x", DynamicCover(0.0, 8.0))  # an equal space is the same binding
    assert mgr.variables == {"x": X} and mgr.space("x") == X
    assert mgr.bits_of(["x"]) == []  # nothing declared yet
    assert mgr.bits("x", 2) == ["x_0", "x_1"] and mgr.bits_of(["x"]) == ["x_0", "x_1"]


# ------------------------------------------------------------------------------ precision
def test_precision_is_read_off_the_support(mgr: Manager) -> None:
    mgr.register("x", X)
    pred = mgr.var(mgr.bits("x", 3)[2])  # reads bit 2: three bits
    f = Interface.sink(mgr, {"x": X}, pred)
    assert f.prec == {"x": 3}
    assert Interface.sink(mgr, {"x": X}, pred, bits={"x": 5}).prec == {"x": 5}
    assert Interface.sink(mgr, {"x": X}).prec == {"x": 0}
    assert Interface.sink(mgr, {"x": X}).count() == 1  # the one cell of zero bits
    assert f.count() == 4  # x_2 true: half of the 8 cells


def test_fixed_spaces_use_their_own_bits(mgr: Manager) -> None:
    spaces = {"k": DiscreteSet(5), "u": EmbeddedGrid(3, -1.0, 1.0), "q": FixedCover(0, 1, 6)}
    f = Interface.sink(mgr, spaces)
    assert f.prec == {"k": 3, "u": 2, "q": 3}
    # only valid codes count: 5 * 3 * 6 elements
    assert f.count() == 90
    assert mgr.count(f.valid(), 8) == 90
    assert mgr.count(f.valid(["k"]), 3) == 5


def test_box_constructors_and_counts(mgr: Manager) -> None:
    sink = Interface.box_sink(mgr, {"x": X, "th": TH}, {"x": (2.5, 5.1)}, bits={"x": 3, "th": 2})
    assert sink.prec == {"x": 3, "th": 2}
    assert sink.count() == 4 * 4  # th is unconstrained: all 4 of its cells
    src = Interface.box_source(mgr, {"y": X}, {"y": (0.0, 1.5)}, bits={"y": 3})
    assert src.is_source and src.count() == 2
    io = Interface.io_box(mgr, {"x": X}, {"y": X}, {"x": (2.5, 5.1)}, {"y": (0.0, 1.5)},
                          bits={"x": 3, "y": 3})
    assert io.count_nb() == 2  # inner input cells 3, 4
    assert mgr.count(io.pred, 6) == 2 * 2
    assert io.pred == Interface.box_pred(mgr, {"x": X}, {"x": (2.5, 5.1)}, {"x": 3}, inner=True) \
        & Interface.box_pred(mgr, {"y": X}, {"y": (0.0, 1.5)}, {"y": 3})


def test_signature_properties(mgr: Manager) -> None:
    f = Interface.io_box(mgr, {"x": X, "th": TH}, {"y": X}, {"x": (0, 8)}, {"y": (1, 2)},
                         bits={"x": 2, "th": 3, "y": 1})
    assert f.vars == {"x": X, "th": TH, "y": X}
    assert not f.is_sink and not f.is_source
    assert f.input_bits == ["x_0", "x_1", "th_0", "th_1", "th_2"]
    assert f.output_bits == ["y_0"]
    assert f.bits_of(["y", "x"]) == ["y_0", "x_0", "x_1"]
    assert f.nodes == mgr.dag_size(f.pred)
    assert "inputs=[x:2, th:3]" in repr(f) and "outputs=[y:1]" in repr(f)


def test_operators_dispatch_to_ops(mgr: Manager) -> None:
    f = Interface.io_box(mgr, {"x": X}, {"y": X}, {"x": (0, 4)}, {"y": (1, 2)},
                         bits={"x": 3, "y": 3})
    g = Interface.io_box(mgr, {"x": X}, {"y": X}, {"x": (2, 6)}, {"y": (1.5, 3)},
                         bits={"x": 3, "y": 3})
    z = Interface.box_sink(mgr, {"y": X}, {"y": (0, 2.5)}, bits={"y": 3})
    w = Interface.box_sink(mgr, {"u": X}, {"u": (0, 1)}, bits={"u": 3})
    r = f | g
    assert f <= r and g <= r and r >= f and not (r <= f)
    assert (f >> z).pred == f.pred & z.pred  # every output of f lies in z
    assert (f * w).pred == f.pred & w.pred
    assert f.nb() == nonblock(f) and f.nb().is_sink
    assert f == Interface(mgr, {"x": X}, {"y": X}, f.pred)
    assert f != g and f != "f"
    assert len({f, Interface(mgr, {"x": X}, {"y": X}, f.pred)}) == 1


def test_meta_is_kept_by_hiding(mgr: Manager) -> None:
    mgr.register("y", X)
    f = Interface(mgr, {"x": X}, {"y": X}, X.box_bdd(mgr, "y", (0, 1), 2), meta={"empirical": True})
    assert f.meta == {"empirical": True}
    assert ohide("y", f).meta == {"empirical": True}


def test_counts_skip_unused_codes(mgr: Manager) -> None:
    f = Interface(mgr, {"k": DiscreteSet(5)}, {"y": X}, mgr.true, bits={"y": 2})
    assert f.count_nb() == 5  # 3 bits, codes 5..7 unused
    ring = FixedCover(0.0, 1.0, 6, periodic=True)
    assert Interface.sink(mgr, {"r": ring}).count() == 6


def test_results_take_the_finer_precision(mgr: Manager) -> None:
    coarse = Interface.io_box(mgr, {"x": X}, {"y": X}, {"x": (0, 4)}, {"y": (0, 4)},
                              bits={"x": 1, "y": 1})
    fine = Interface.io_box(mgr, {"x": X}, {"y": X}, {"x": (2, 6)}, {"y": (1, 3)},
                            bits={"x": 3, "y": 3})
    r = coarse | fine
    assert r.prec == {"x": 3, "y": 3}
    assert r.count_nb() == 6  # x cells 0..3 (the coarse cell [0, 4)) and 2..5
    z = Interface.box_sink(mgr, {"y": X}, {"y": (0, 3.5)}, bits={"y": 2})
    assert (fine >> z).prec == {"x": 3, "y": 3}
    assert nonblock(fine >> z).count() == 4


# ------------------------------------------------------------------------------ valid codes only
POINTS = {"k": DiscreteSet(5), "u": EmbeddedGrid(3, -1.0, 1.0)}


@settings(max_examples=40)
@given(small_spaces(max_bits=3), small_spaces(max_bits=3), st.floats(0.0, 1.0),
       st.floats(0.0, 1.0), st.booleans())
def test_every_constructor_holds_valid_codes_only(sx, sy, a, b, inner):
    mgr = Manager()
    (x, nx), (y, ny) = sx, sy
    ins, outs = {"x": x, **POINTS}, {"y": y}
    bits = {"x": nx, "y": ny}
    box = (x.lb + min(a, b) * x.period, x.lb + max(a, b) * x.period)
    out_box = {"y": (y.lb, y.ub)}
    made = [Interface(mgr, ins, outs, bits=bits), Interface.sink(mgr, ins, bits={"x": nx}),
            Interface.source(mgr, outs, bits={"y": ny}),
            Interface.box_sink(mgr, ins, {"x": box}, bits, inner=inner),
            Interface.box_source(mgr, outs, out_box, bits),
            Interface.io_box(mgr, ins, outs, {"x": box}, out_box, bits)]
    for f in made:
        assert (f.pred & ~f.valid()) == mgr.false, f
    sink = made[3]
    for g in (sink | made[1], ihide("k", sink), nonblock(made[5])):
        assert (g.pred & ~g.valid()) == mgr.false, g


def test_a_target_inside_a_safe_set_built_from_valid_codes_is_accepted(mgr: Manager) -> None:
    """The issue's example: box_sink was true on the unused codes of a FixedCover."""
    fx = FixedCover(0.0, 3.0, 3)
    st_ = {"x": fx, "y": fx}
    f = Interface(mgr, {"x": fx, "y": fx, "u": DiscreteSet(2)}, {"x_next": fx, "y_next": fx})
    cpre = ControlPre(f, [("x", "x_next"), ("y", "y_next")], ["u"])
    target = Interface.box_sink(mgr, st_, {"x": (0.0, 1.0)}, inner=True)
    safe = Interface.sink(mgr, st_, Interface.sink(mgr, st_).valid())
    assert target.count() == 3 and mgr.count(target.pred, 4) == 3
    assert ReachAvoidGame(cpre, target, safe).run(progress=False).winning.count() == 3
