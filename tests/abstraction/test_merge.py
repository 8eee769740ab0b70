"""Merging samples: the numpy table and the balanced trees give the BDD of `ops.refine_all`."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    DynamicCover,
    EmbeddedGrid,
    FixedCover,
    Interface,
    Manager,
    NotRefinableError,
    refine_all,
)
from redax.abstraction.build import InterfaceSpec, Samples, build
from redax.abstraction.merge import product_bdds

X = DynamicCover(0.0, 1.0)
TH = DynamicCover(-np.pi, np.pi, periodic=True)
U = EmbeddedGrid(2, 0.0, 1.0)
SPEC = InterfaceSpec(inputs={"x": (X, 3), "th": (TH, 4), "u": U},
                     outputs={"y": (X, 3), "a": (TH, 4)})


def reference(mgr: Manager, s: Samples) -> Interface:
    """`ops.refine_all` of the samples `I_j & O_j`, one interface each."""
    ins, outs = s.spec.axes("inputs"), s.spec.axes("outputs")
    i_nodes = product_bdds(mgr, ins, s.in_lo, s.in_hi)
    o_nodes = product_bdds(mgr, outs, s.out_lo, s.out_hi)
    sig_in = {a.name: a.space for a in ins}
    sig_out = {a.name: a.space for a in outs}
    prec = {a.name: a.bits for a in (*ins, *outs)}
    parts = [Interface.from_checked(mgr, sig_in, sig_out, i & o, prec)
             for i, o, ok in zip(i_nodes, o_nodes, s.ok, strict=True) if ok]
    return refine_all(parts)


@st.composite
def consistent_samples(draw):
    """Random overlapping samples whose output boxes contain a common map g(x, th)."""
    n = draw(st.integers(1, 25))
    rows = []
    for _ in range(n):
        x0 = draw(st.integers(0, 7))
        x1 = draw(st.integers(x0, min(7, x0 + 3)))
        t0 = draw(st.integers(0, 15))
        t1 = t0 + draw(st.integers(0, 3))
        u = draw(st.integers(0, 1))
        y0 = max(0, min(x0, 7 - u) - draw(st.integers(0, 2)))  # g: y = min(x, 7 - u)
        y1 = min(7, min(x1, 7 - u) + draw(st.integers(0, 2)))
        a0 = t0 - draw(st.integers(0, 2))  # g: a = th, as an arc
        a1 = t1 + draw(st.integers(0, 1))
        a0, a1 = a0 % 16, a0 % 16 + (a1 - a0)
        ok = draw(st.integers(0, 9)) > 0
        rows.append(((x0, t0, u), (x1, t1, u), (y0, a0), (y1, a1), ok))
    cols = [np.array([r[k] for r in rows], dtype=np.int64) for k in range(4)]
    return Samples(SPEC, *cols, np.array([r[4] for r in rows]))


@settings(max_examples=40)
@given(consistent_samples())
def test_table_and_tree_equal_refine_all(s):
    mgr = Manager()
    table = build(mgr, s, method="table")
    tree = build(mgr, s, method="tree")
    if not s.ok.any():
        assert table.pred == tree.pred == mgr.false
        return
    ref = reference(mgr, s)
    assert table.pred == ref.pred and tree.pred == ref.pred
    assert table.meta["merge"] == "table" and tree.meta["merge"] == "tree"


def test_three_regions_of_two_overlapping_samples():
    spec = InterfaceSpec(inputs={"x": (X, 3)}, outputs={"y": (X, 3)})
    s = Samples(spec, np.array([[0], [3]]), np.array([[4], [7]]), np.array([[0], [2]]),
                np.array([[3], [6]]), np.array([True, True]))
    mgr = Manager()
    f = build(mgr, s)
    i1, i2 = X.box_bdd(mgr, "x", (0.0, 5 / 8), 3, inner=True), X.box_bdd(
        mgr, "x", (3 / 8, 1.0), 3, inner=True)
    o1, o2 = X.box_bdd(mgr, "y", (0.0, 0.49), 3), X.box_bdd(mgr, "y", (0.26, 0.874), 3)
    want = (i1 & i2 & o1 & o2) | (i1 & ~i2 & o1) | (~i1 & i2 & o2)
    assert f.pred == want
    assert f.pred == build(mgr, s, method="tree").pred
    assert f.count_nb() == 8


def test_disjoint_outputs_of_overlapping_samples_are_caught():
    spec = InterfaceSpec(inputs={"x": (X, 3)}, outputs={"y": (X, 3)})
    s = Samples(spec, np.array([[0], [2]]), np.array([[3], [5]]), np.array([[0], [5]]),
                np.array([[1], [7]]), np.array([True, True]))
    mgr = Manager()
    for method in ("table", "tree"):
        with pytest.raises(NotRefinableError):
            build(mgr, s, method=method)
        f = build(mgr, s, method=method, check=False)
        assert f.meta["conflicting_inputs"] is True
        overlap = X.box_bdd(mgr, "x", (2 / 8, 4 / 8), 3, inner=True)
        assert mgr.exist(f.output_bits, f.pred) & overlap == mgr.false  # they block
        assert f.count_nb() == 4  # cells 0, 1, 4, 5 keep their one sample


def test_blocked_samples_contribute_nothing():
    spec = InterfaceSpec(inputs={"x": (X, 3)}, outputs={"y": (X, 3)})
    s = Samples(spec, np.array([[0], [4]]), np.array([[3], [7]]), np.array([[0], [0]]),
                np.array([[3], [3]]), np.array([True, False]))
    f = build(Manager(), s)
    assert f.count_nb() == 4


@settings(max_examples=20)
@given(st.integers(0, 2**31), st.booleans())
def test_one_array_for_both_ends_gives_the_bdd_of_two(seed, some_blocked):
    """`Exhaustive` hands `build` one array as `in_lo` and `in_hi` (the table skips their
    difference then): the BDD is that of two equal arrays, on the table and the trees."""
    rng = np.random.default_rng(seed)
    cells = np.array([(x, t, u) for x in range(8) for t in range(16) for u in range(2)])
    y = np.minimum(cells[:, :1], 7 - cells[:, 2:])  # g: y = min(x, 7 - u), a = th
    out_lo = np.concatenate([y - rng.integers(0, 2, y.shape), cells[:, 1:2]], axis=1)
    out_hi = np.concatenate([y + rng.integers(0, 2, y.shape), cells[:, 1:2] + 1], axis=1)
    out_lo[:, 0], out_hi[:, 0] = np.clip(out_lo[:, 0], 0, 7), np.clip(out_hi[:, 0], 0, 7)
    ok = rng.random(len(cells)) > 0.2 if some_blocked else np.ones(len(cells), dtype=bool)
    mgr = Manager()
    shared = build(mgr, Samples(SPEC, cells, cells, out_lo, out_hi, ok), method="table")
    two = Samples(SPEC, cells, cells.copy(), out_lo, out_hi, ok)
    assert shared.pred == build(mgr, two, method="table").pred == build(mgr, two,
                                                                         method="tree").pred


SPACES = {"dyn": lambda k: (DynamicCover(0.0, 1.0), k), "ring": lambda k: (TH, k),
          "fixed": lambda k: (FixedCover(0.0, 1.0, 3 + 2 * k), None),
          "loop": lambda k: (FixedCover(0.0, 1.0, 2 * k + 2, periodic=True), None)}


@st.composite
def relations(draw):
    """A random table of range leaves over 1-3 inputs (one of them the output's own state, so
    that its bits interleave with the output's), random ranges, a random group order."""
    kinds = draw(st.lists(st.sampled_from(sorted(SPACES)), min_size=1, max_size=3))
    axes = {}
    for k, kind in enumerate(kinds):
        space, bits = SPACES[kind](draw(st.integers(1, 3)))
        axes[f"x{k}"] = (space, bits if bits is not None else space.num_bits)
    if draw(st.booleans()):
        axes["u"] = (EmbeddedGrid(draw(st.integers(2, 3)), 0.0, 1.0), None)
    out = draw(st.sampled_from(sorted(SPACES)))
    space, bits = SPACES[out](draw(st.integers(1, 4)))
    output = (space, bits if bits is not None else space.num_bits)
    order = draw(st.permutations(list(axes)))
    seed = draw(st.integers(0, 2**31))
    return axes, output, order, seed


@settings(max_examples=60, deadline=None)
@given(relations())
def test_the_relation_built_node_by_node_is_the_expanded_one(case):
    from redax.abstraction.build import declare_by_sharing
    from redax.abstraction.merge import RangeBDDs, _expand, _range_leaves, range_relation
    from redax.abstraction.samplers import Axis

    axes, output, order, seed = case
    inputs = {n: (v[0] if v[1] is None else v) for n, v in axes.items()}
    spec = InterfaceSpec(inputs=inputs, outputs={"x0_next": output})
    mgr = Manager()
    declare_by_sharing(mgr, [spec], order)
    ins, (axis,) = spec.axes("inputs"), spec.axes("outputs")
    rng = np.random.default_rng(seed)
    ncells = int(np.prod([a.ncells for a in ins]))
    m = axis.ncells
    lo = rng.integers(0, m, ncells)
    width = rng.integers(0, m if axis.periodic else 3, ncells)
    hi = lo + width if axis.periodic else np.minimum(lo + width, m - 1)
    if axis.periodic:  # a full turn is [0, m - 1]; shorter arcs may wrap
        full = width >= m - 1
        lo, hi = np.where(full, 0, lo), np.where(full, m - 1, hi)
    live = rng.random(ncells) < 0.8
    distinct, leaves = _range_leaves(lo, hi, live)
    assert np.array_equal(leaves > 0, live)
    assert np.array_equal(distinct[leaves[live] - 1], np.stack([lo, hi], 1)[live])
    ranges = RangeBDDs(mgr, Axis(axis.name, axis.space, axis.bits))
    nodes = [mgr.false] + [ranges(a, b) for a, b in distinct.tolist()]
    below = max(mgr.level_of(b) for b in mgr.bits(axis.name, axis.bits))
    want = _expand(mgr, ins, leaves, nodes, below)
    assert range_relation(mgr, ins, axis, leaves, distinct) == want


def test_hashed_and_sorted_distinct_keys_agree():
    from redax.abstraction.merge import hash_unique

    rng = np.random.default_rng(1)
    for n, card in ((1, 1), (50, 3), (70_000, 500), (70_000, 10**15)):
        keys = rng.integers(0, card, n).astype(np.int64) * 7919
        distinct, inverse = hash_unique(keys)
        assert np.array_equal(distinct[inverse], keys)
        assert np.array_equal(np.sort(distinct), np.unique(keys))
