"""Operators and boxes on hand-made examples with hand-computed answers."""

from __future__ import annotations

import numpy as np
import pytest

from redax import DiscreteSet, DynamicCover, Interface, Manager
from redax.core.ops import coarsen, compose, ihide, nonblock, ohide, refine, refine_all, rename

X8 = DynamicCover(0.0, 8.0)  # 3 bits: cells [i, i + 1)
RING8 = DynamicCover(0.0, 8.0, periodic=True)


def cells(mgr: Manager, space, name: str, node, nbits: int) -> list[int]:
    bits = mgr.bits(name, nbits)
    return sorted(space.index_of_bits(tuple(a[b] for b in bits)) for a in mgr.pick_iter(node, bits))


def relation(mgr: Manager, x: str, xs, y: str, ys, pairs: dict[int, list[int]],
             nbits: int | None = None):
    """Predicate of a hand-written table {x cell: [y cells]} (cells named by their centres)."""
    pred = mgr.false
    for name, space in ((x, xs), (y, ys)):
        mgr.register(name, space)

    def centre(space, i: int) -> float:
        lo, hi = space.cell_bounds(np.array(i), nbits)
        return float((lo + hi) / 2)

    for i, outs in pairs.items():
        for j in outs:
            pred |= (xs.point_bdd(mgr, x, centre(xs, i), nbits)
                     & ys.point_bdd(mgr, y, centre(ys, j), nbits))
    return pred


# ------------------------------------------------------------------------------ boxes
def test_box_over_and_under_approximation_on_three_bit_cover() -> None:
    mgr = Manager()
    over = Interface.box_sink(mgr, {"x": X8}, {"x": (2.5, 5.1)}, bits={"x": 3})
    inner = Interface.box_sink(mgr, {"x": X8}, {"x": (2.5, 5.1)}, bits={"x": 3}, inner=True)
    assert cells(mgr, X8, "x", over.pred, 3) == [2, 3, 4, 5]
    assert cells(mgr, X8, "x", inner.pred, 3) == [3, 4]
    assert over.count() == 4 and inner.count() == 2
    assert inner <= over  # sinks: abstraction is inclusion


@pytest.mark.parametrize(
    ("box", "over", "inner"),
    [
        ((2.0, 5.0), [2, 3, 4, 5], [2, 3, 4]),  # ends on boundaries: closed box touches cell 5
        ((0.0, 8.0), list(range(8)), list(range(8))),
        ((7.5, 8.0), [7], []),
        ((7.0, 8.0), [7], [7]),
        ((3.2, 3.7), [3], []),
        ((4.0, 4.0), [4], []),
    ],
)
def test_box_ends_on_cell_boundaries(box, over, inner) -> None:
    mgr = Manager()
    mgr.register("x", X8)
    assert cells(mgr, X8, "x", X8.box_bdd(mgr, "x", box, 3), 3) == over
    assert cells(mgr, X8, "x", X8.box_bdd(mgr, "x", box, 3, inner=True), 3) == inner


@pytest.mark.parametrize(
    ("box", "over", "inner"),
    [
        ((6.5, 9.5), [0, 1, 6, 7], [0, 7]),
        ((6.5, 1.5), [0, 1, 6, 7], [0, 7]),  # the same box written with lo > hi
        ((-1.5, 1.5), [0, 1, 6, 7], [0, 7]),
        ((14.5, 17.5), [0, 1, 6, 7], [0, 7]),  # a turn later
        ((3.0, 11.0), list(range(8)), list(range(8))),  # a whole turn
        ((3.5, 11.7), list(range(8)), list(range(8))),  # more than a turn: every cell inside
        ((7.2, 7.8), [7], []),
    ],
)
def test_wrap_around_boxes_on_periodic_cover(box, over, inner) -> None:
    mgr = Manager()
    mgr.register("th", RING8)
    assert cells(mgr, RING8, "th", RING8.box_bdd(mgr, "th", box, 3), 3) == over
    assert cells(mgr, RING8, "th", RING8.box_bdd(mgr, "th", box, 3, inner=True), 3) == inner


def test_box_starting_a_rounding_error_below_the_wrap_point() -> None:
    """Regression: -1e-20 wraps to 1.0 in floating point; it is the last cell, not all cells."""
    ring = DynamicCover(0.0, 1.0, periodic=True)
    mgr = Manager()
    mgr.register("a", ring)
    node = ring.box_bdd(mgr, "a", (-1e-20, 0.5), 3)
    assert cells(mgr, ring, "a", node, 3) == [0, 1, 2, 3, 4, 7]
    assert ring.index(np.array([-1e-20, np.nextafter(1.0, 0.0)]), 3).tolist() == [7, 7]


def test_clipped_box_is_the_box_cut_to_the_space() -> None:
    mgr = Manager()
    mgr.register("x", X8)
    clipped = X8.box_bdd(mgr, "x", (-3.0, 2.5), 3, clip=True)
    assert clipped == X8.box_bdd(mgr, "x", (0.0, 2.5), 3)
    assert X8.box_bdd(mgr, "x", (9.0, 12.0), 3, clip=True) == mgr.false


def test_coarser_precision_box_is_union_of_finer_cells() -> None:
    mgr = Manager()
    mgr.register("x", X8)
    coarse = X8.box_bdd(mgr, "x", (2.5, 5.1), 1)  # cells [0, 4), [4, 8]
    assert cells(mgr, X8, "x", coarse, 1) == [0, 1]
    assert cells(mgr, X8, "x", X8.box_bdd(mgr, "x", (2.5, 5.1), 2), 2) == [1, 2]


# ------------------------------------------------------------------------------ refine
def test_refine_of_two_overlapping_boxes_matches_the_paper() -> None:
    mgr = Manager()
    ins, outs = {"x": X8}, {"y": X8}
    mgr.register("x", X8)
    mgr.register("y", X8)
    f1 = Interface.io_box(mgr, ins, outs, {"x": (0, 4)}, {"y": (1, 5)}, bits={"x": 3, "y": 3})
    f2 = Interface.io_box(mgr, ins, outs, {"x": (2, 6)}, {"y": (3, 7)}, bits={"x": 3, "y": 3})
    i1 = X8.box_bdd(mgr, "x", (0, 4), 3, inner=True)
    i2 = X8.box_bdd(mgr, "x", (2, 6), 3, inner=True)
    o1, o2 = X8.box_bdd(mgr, "y", (1, 5), 3), X8.box_bdd(mgr, "y", (3, 7), 3)
    r = refine(f1, f2)
    assert r.pred == (i1 & i2 & o1 & o2) | (i1 & ~i2 & o1) | (~i1 & i2 & o2)
    assert r.count_nb() == 6  # x cells 0..3 and 2..5
    # x cell 2 lies in both boxes: its outputs are y cells 3..5 = [1, 5] & [3, 7] over-approximated
    x2 = X8.point_bdd(mgr, "x", 2.5, 3)
    assert cells(mgr, X8, "y", mgr.exist(mgr.bits("x", 3), r.pred & x2), 3) == [3, 4, 5]
    x0 = X8.point_bdd(mgr, "x", 0.5, 3)
    assert cells(mgr, X8, "y", mgr.exist(mgr.bits("x", 3), r.pred & x0), 3) == [1, 2, 3, 4, 5]
    assert f1 <= r and f2 <= r


def test_refine_all_of_grid_samples_covers_the_grid() -> None:
    mgr = Manager()
    ins, outs = {"x": X8}, {"y": X8}
    samples = [
        Interface.io_box(mgr, ins, outs, {"x": (i, i + 1)}, {"y": (i + 0.5, i + 0.9)},
                         bits={"x": 3, "y": 3})
        for i in range(8)
    ]
    total = refine_all(samples)
    assert total.count_nb() == 8
    # each cell goes exactly to its own cell: the relation is the identity on cells
    assert mgr.count(total.pred, 6) == 8
    assert all(s <= total for s in samples)


# ------------------------------------------------------------------------------ compose, cpre
def test_compose_hand_made_dynamics_with_a_sink() -> None:
    mgr = Manager()
    s = DiscreteSet(4)
    table = {0: [1], 1: [2, 3], 2: [3], 3: []}  # state 3 blocks
    f = Interface(mgr, {"x": s}, {"x_next": s}, relation(mgr, "x", s, "x_next", s, table))
    assert f.count_nb() == 3
    assert cells(mgr, s, "x", nonblock(f).pred, 2) == [0, 1, 2]

    z = Interface.sink(mgr, {"x_next": s}, s.point_bdd(mgr, "x_next", 3))
    c = compose(f, z)
    assert set(c.inputs) == {"x"} and set(c.outputs) == {"x_next"}
    assert c.pred == s.point_bdd(mgr, "x", 2) & s.point_bdd(mgr, "x_next", 3)
    assert cells(mgr, s, "x", ohide("x_next", c).pred, 2) == [2]

    z23 = Interface.box_sink(mgr, {"x_next": s}, {"x_next": (2, 3)})
    pre = ohide("x_next", f >> z23)
    # state 1 may go to 2 or 3 (both in the target); state 0 can only reach 1
    assert cells(mgr, s, "x", pre.pred, 2) == [1, 2]
    assert pre.count() == 2


def test_cpre_with_a_control_input() -> None:
    mgr = Manager()
    s, ctl = DiscreteSet(4), DiscreteSet(2)
    mgr.register("u", ctl)
    # u = 0: x -> x + 1 (3 blocks); u = 1: x -> {x - 1, x} (0 blocks)
    up = relation(mgr, "x", s, "x_next", s, {0: [1], 1: [2], 2: [3]})
    down = relation(mgr, "x", s, "x_next", s, {1: [0, 1], 2: [1, 2], 3: [2, 3]})
    pred = (up & ctl.point_bdd(mgr, "u", 0)) | (down & ctl.point_bdd(mgr, "u", 1))
    f = Interface(mgr, {"x": s, "u": ctl}, {"x_next": s}, pred)
    target = Interface.box_sink(mgr, {"x_next": s}, {"x_next": (2, 3)})
    cpre = ihide("u", ohide("x_next", compose(f, target)))
    # 1 -(u=0)-> 2; 2 -(u=0)-> 3; 3 -(u=1)-> {2, 3}; 0 -(u=0)-> 1 only
    assert cells(mgr, s, "x", cpre.pred, 2) == [1, 2, 3]
    with_u = ohide("x_next", compose(f, target))
    assert with_u.pred == (
        (s.point_bdd(mgr, "x", 1) | s.point_bdd(mgr, "x", 2)) & ctl.point_bdd(mgr, "u", 0)
        | (s.point_bdd(mgr, "x", 3) & ctl.point_bdd(mgr, "u", 1))
    )


def test_series_of_two_interfaces_blocks_where_the_second_may_block() -> None:
    mgr = Manager()
    s = DiscreteSet(4)
    f = Interface(mgr, {"a": s}, {"b": s}, relation(mgr, "a", s, "b", s, {0: [0, 1], 1: [2]}))
    g = Interface(mgr, {"b": s}, {"c": s}, relation(mgr, "b", s, "c", s, {0: [3], 1: [3]}))
    h = f >> g
    # a = 0 may give b in {0, 1}, both accepted by g; a = 1 gives b = 2, which g blocks
    assert cells(mgr, s, "a", nonblock(h).pred, 2) == [0]
    assert set(h.inputs) == {"a"} and set(h.outputs) == {"b", "c"}
    assert cells(mgr, s, "c", mgr.exist(mgr.bits_of(["a", "b"]), h.pred), 2) == [3]


def test_nary_compose_of_a_diamond_in_any_order() -> None:
    """f: x -> y feeds g1: y -> z and g2: y -> w, which both feed h: z, w -> v."""
    mgr = Manager()
    s = DiscreteSet(4)
    f = Interface(mgr, {"x": s}, {"y": s}, relation(mgr, "x", s, "y", s, {0: [1], 1: [1, 2]}))
    g1 = Interface(mgr, {"y": s}, {"z": s}, relation(mgr, "y", s, "z", s, {1: [0], 2: [1]}))
    g2 = Interface(mgr, {"y": s}, {"w": s}, relation(mgr, "y", s, "w", s, {1: [3], 2: [3]}))
    h_pred = (relation(mgr, "z", s, "v", s, {0: [2], 1: [3]})
              & s.box_bdd(mgr, "w", (3, 3)))
    h = Interface(mgr, {"z": s, "w": s}, {"v": s}, h_pred)
    want = ((f >> g1) >> g2) >> h
    for order in ((h, g2, g1, f), (g1, h, f, g2), (f, g1, g2, h)):
        c = compose(*order)
        assert c == want
    assert set(want.inputs) == {"x"} and set(want.outputs) == {"y", "z", "w", "v"}
    # x = 0 -> y = 1 -> z = 0, w = 3 -> v = 2; x = 1 -> y in {1, 2} -> v in {2, 3}
    v_of = mgr.exist(mgr.bits_of(["y", "z", "w"]), want.pred)
    assert cells(mgr, s, "v", mgr.exist(mgr.bits("x", 2), v_of & s.point_bdd(mgr, "x", 0)),
                 2) == [2]
    assert cells(mgr, s, "v", mgr.exist(mgr.bits("x", 2), v_of & s.point_bdd(mgr, "x", 1)),
                 2) == [2, 3]


def test_order_counts_output_nondeterminism() -> None:
    """Same non-blocking inputs: more output non-determinism abstracts, less does not."""
    mgr = Manager()
    s = DiscreteSet(4)
    tight = Interface(mgr, {"x": s}, {"y": s}, relation(mgr, "x", s, "y", s, {0: [1], 1: [2]}))
    loose = Interface(mgr, {"x": s}, {"y": s},
                      relation(mgr, "x", s, "y", s, {0: [1, 2], 1: [2]}))
    assert loose <= tight and not (tight <= loose)
    blocks = Interface(mgr, {"x": s}, {"y": s}, relation(mgr, "x", s, "y", s, {0: [1]}))
    assert blocks <= tight and not (tight <= blocks)
    assert not (blocks <= loose) or loose.pred & s.point_bdd(mgr, "x", 0) == blocks.pred


# ------------------------------------------------------------------------------ coarsen, rename
def test_coarsen_hand_made_interface() -> None:
    mgr = Manager()
    q = DynamicCover(0.0, 4.0)  # 2 bits: cells [i, i + 1)
    f = Interface(mgr, {"x": q}, {"y": q},
                  relation(mgr, "x", q, "y", q, {0: [0], 1: [1], 2: [2]}, nbits=2))
    assert f.prec == {"x": 2, "y": 2} and f.count_nb() == 3

    cx = coarsen(f, {"x": 1})
    # coarse x cell 0 = fine cells 0, 1 (both accept): outputs y cells 0 or 1;
    # coarse x cell 1 = fine cells 2, 3 and fine cell 3 blocks: the coarse cell blocks
    assert cx.prec == {"x": 1, "y": 2}
    assert cx.count_nb() == 1
    assert cells(mgr, q, "y", mgr.exist(mgr.bits("x", 2), cx.pred), 2) == [0, 1]
    assert cells(mgr, q, "x", nonblock(cx).pred, 1) == [0]

    cy = coarsen(f, {"y": 1})
    assert cy.count_nb() == 3
    x2 = q.point_bdd(mgr, "x", 2.5, 2)
    assert cells(mgr, q, "y", mgr.exist(mgr.bits("x", 2), cy.pred & x2), 1) == [1]
    assert cx <= f and cy <= f

    z = Interface.box_sink(mgr, {"x": q}, {"x": (0.0, 2.9)}, bits={"x": 2})  # cells 0, 1, 2
    assert z.count() == 3
    assert cells(mgr, q, "x", coarsen(z, {"x": 1}).pred, 1) == [0]
    assert coarsen(z, {"x": 0}).pred == mgr.false


def test_rename_moves_the_predicate_to_new_bits() -> None:
    mgr = Manager()
    f = Interface.io_box(mgr, {"x": X8}, {"y": X8}, {"x": (0, 4)}, {"y": (1, 2)},
                         bits={"x": 3, "y": 3})
    g = rename(f, {"x": "p", "y": "q"})
    assert set(g.inputs) == {"p"} and set(g.outputs) == {"q"}
    assert g.prec == {"p": 3, "q": 3}
    assert mgr.support(g.pred) <= set(mgr.bits("p", 3) + mgr.bits("q", 3))
    assert rename(g, {"p": "x", "q": "y"}) == f
    assert g.count_nb() == f.count_nb() == 4


def test_ohide_and_ihide_on_a_product_box() -> None:
    mgr = Manager()
    f = Interface.io_box(mgr, {"x": X8, "u": X8}, {"y": X8, "z": X8},
                         {"x": (0, 2), "u": (4, 8)}, {"y": (1, 1.5), "z": (3, 5)},
                         bits={"x": 3, "u": 3, "y": 3, "z": 3})
    h = ohide("z", f)
    assert set(h.outputs) == {"y"} and h.count_nb() == 2 * 4
    sink = ohide(["y", "z"], f)
    assert sink.is_sink and sink.count() == 8
    assert ihide("u", sink).count() == 2
    assert ihide(["x", "u"], sink).pred == mgr.true
