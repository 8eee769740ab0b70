"""Merging samples: the numpy table and the balanced trees give the BDD of `ops.refine_all`."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import DynamicCover, EmbeddedGrid, Interface, Manager, NotRefinableError, refine_all
from redax.abstraction import InterfaceSpec, Samples, build
from redax.merge import product_bdds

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
