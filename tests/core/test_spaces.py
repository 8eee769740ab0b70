"""Quantizers: points, bit-vectors, Gray neighbours, truncation, and boxes as sets of cells.

Box BDDs are decoded cell by cell with `pick_iter` (small precisions only) and compared with
reference answers computed in exact integer arithmetic: box ends are drawn on a lattice of
1/16 of a cell, never on a cell boundary, so "meets" and "inside" have one right answer.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, Manager, OutOfDomainError
from redax.core.spaces import Space

EXAMPLES = settings(max_examples=100, deadline=None)
SUB = 16  # lattice of box ends: 1/SUB of a cell

bounds = st.sampled_from([(0.0, 1.0), (-1.0, 3.0), (-np.pi, np.pi), (0.0, 2 * np.pi), (2.5, 9.75)])


def decode(space: Space, mgr: Manager, name: str, node, nbits: int) -> set[int]:
    """The cell indices of a BDD over `name`'s first `nbits` bits."""
    bits = mgr.bits(name, nbits)
    assert mgr.support(node) <= set(bits)
    return {space.index_of_bits(tuple(a[b] for b in bits)) for a in mgr.pick_iter(node, bits)}


def _cover(lb_ub: tuple[float, float], periodic: bool, kind: str, n: int
           ) -> tuple[Space, int, int]:
    """(space, nbits, ncells) for a dynamic cover at n bits or a fixed cover of ~2^n bins."""
    lb, ub = lb_ub
    if kind == "dynamic":
        return DynamicCover(lb, ub, periodic=periodic), n, 1 << n
    bins = max(2, (1 << n) - 2 * (n % 2))  # not a power of two for odd n: unused codes
    s = FixedCover(lb, ub, bins, periodic=periodic)
    return s, s.num_bits, bins


# ------------------------------------------------------------------------------ points
@EXAMPLES
@given(bounds, st.booleans(), st.floats(0, 1), st.integers(0, 14), st.integers(-3, 3))
def test_point_lies_in_the_box_of_its_bitvector_at_every_precision(lb_ub, periodic, frac, n,
                                                                    turns) -> None:
    lb, ub = lb_ub
    space = DynamicCover(lb, ub, periodic=periodic)
    v = lb + frac * (ub - lb) + (turns * (ub - lb) if periodic else 0.0)
    v = min(v, ub) if not periodic else v
    w = lb + np.mod(v - lb, ub - lb) if periodic else v
    tol = 1e-9 * (ub - lb)
    for k in range(n + 1):
        bv = space.bits_of_point(v, k)
        assert len(bv) == k
        lo, hi = space.box_of_bits(bv)
        assert hi - lo == pytest.approx((ub - lb) / 2**k)
        inside = lo - tol <= w <= hi + tol
        if periodic and not inside:  # w within rounding of ub is the point lb of cell 0
            inside = abs(w - ub) <= tol and lo == lb
        assert inside, (v, k, bv, lo, hi)


@EXAMPLES
@given(bounds, st.booleans(), st.integers(1, 9), st.lists(st.floats(0, 1), min_size=1,
                                                           max_size=20))
def test_fixed_cover_point_in_box_and_vectorized_codes(lb_ub, periodic, half, fracs) -> None:
    lb, ub = lb_ub
    bins = 2 * half if periodic else 2 * half - 1 + (half % 2)
    space = FixedCover(lb, ub, bins, periodic=periodic)
    values = lb + np.asarray(fracs) * (ub - lb)
    if periodic:  # ub is the point lb of cell 0
        values = np.where(values >= ub, lb, values)
    codes = space.codes(values)
    idx = space.index(values)
    assert codes.shape == values.shape and idx.shape == values.shape
    assert np.all((idx >= 0) & (idx < bins))
    lo, hi = space.cell_bounds(idx)
    tol = 1e-9 * (ub - lb)
    assert np.all((lo - tol <= values) & (values <= hi + tol))
    for v, c, i in zip(values, codes, idx, strict=True):
        bv = space.bits_of_point(v)
        assert len(bv) == space.num_bits
        assert int("".join("1" if b else "0" for b in bv) or "0", 2) == c
        assert space.index_of_bits(bv) == i
        b_lo, b_hi = space.box_of_bits(bv)
        assert b_lo - tol <= v <= b_hi + tol


@EXAMPLES
@given(st.integers(1, 20), st.floats(-5, 5), st.floats(0.5, 10), st.integers(0, 1000))
def test_embedded_grid_point_is_its_own_box(num, lb, width, pick) -> None:
    ub = lb + width if num > 1 else lb
    grid = EmbeddedGrid(num, lb, ub)
    k = pick % num
    p = float(grid.points[k])
    bv = grid.bits_of_point(p)
    assert len(bv) == grid.num_bits
    assert grid.index_of_bits(bv) == k
    assert grid.box_of_bits(bv) == (pytest.approx(p), pytest.approx(p))
    # a point off the grid goes to its nearest grid point
    if num > 1:
        q = p + 0.3 * grid.step * (1 if k < num - 1 else -1)
        assert grid.box_of_bits(grid.bits_of_point(q))[0] == pytest.approx(p)


@EXAMPLES
@given(st.integers(1, 40), st.integers(0, 1000))
def test_discrete_set_element_is_its_own_box(n, pick) -> None:
    space = DiscreteSet(n)
    k = pick % n
    bv = space.bits_of_point(k)
    assert space.box_of_bits(bv) == (k, k)
    assert space.index_of_bits(bv) == k
    assert len(bv) == space.num_bits


def test_discrete_set_values_name_the_elements_but_leave_the_indices_alone() -> None:
    plain, named = DiscreteSet(4), DiscreteSet(4, [0.0, 0.66, 0.83, 1.0])
    assert named.values == (0.0, 0.66, 0.83, 1.0) and plain.values is None
    assert named != plain and hash(named) == hash(DiscreteSet(4, (0.0, 0.66, 0.83, 1.0)))
    assert repr(plain) == "DiscreteSet(n=4)" and "values=(0.0, 0.66" in repr(named)
    # the encoding, the points and the quantizer are the indices' (BDDs are unchanged)
    assert named.points.tolist() == plain.points.tolist() == [0.0, 1.0, 2.0, 3.0]
    assert named.num_bits == 2 and named.index(np.array([1, 3])).tolist() == [1, 3]
    assert named.contains(np.array([2.0, 0.66])).tolist() == [True, False]
    mgr = Manager()
    mgr.register("u", named)
    mgr.declare("u", bits=2)
    assert named.box_bdd(mgr, "u", (1, 2)) == plain.box_bdd(mgr, "u", (1, 2))
    # the values of indices and back
    assert named.value_of_index(np.array([0, 2])).tolist() == [0.0, 0.83]
    assert plain.value_of_index(3).tolist() == 3.0
    assert named.index_of_value(np.array([0.83, 0.0])).tolist() == [2, 0]
    assert plain.index_of_value(np.array([3.0])).tolist() == [3]
    with pytest.raises(OutOfDomainError, match=r"u = \[0\.5\] is not one of the values"):
        named.index_of_value(np.array([0.5, 1.0]), name="u")
    with pytest.raises(OutOfDomainError, match=r"\[4\] are outside 0\.\.3"):
        named.value_of_index(np.array([1, 4]))


# ------------------------------------------------------------------------------ codes
@EXAMPLES
@given(bounds, st.integers(1, 10))
def test_gray_neighbours_of_periodic_dynamic_cover_differ_in_one_bit(lb_ub, n) -> None:
    space = DynamicCover(*lb_ub, periodic=True)
    lo, hi = space.cell_bounds(np.arange(1 << n), n)
    codes = space.codes((lo + hi) / 2, n)
    diff = codes ^ np.roll(codes, -1)  # includes the wrap-around pair (last, first)
    assert np.all(np.bitwise_count(diff.astype(np.uint64)) == 1)
    assert len(set(codes.tolist())) == 1 << n


@EXAMPLES
@given(bounds, st.integers(1, 40))
def test_gray_neighbours_of_periodic_fixed_cover_differ_in_one_bit(lb_ub, half) -> None:
    space = FixedCover(*lb_ub, 2 * half, periodic=True)
    lo, hi = space.cell_bounds(np.arange(2 * half))
    codes = space.codes((lo + hi) / 2)
    diff = codes ^ np.roll(codes, -1)
    assert np.all(np.bitwise_count(diff.astype(np.uint64)) == 1)
    assert len(set(codes.tolist())) == 2 * half
    assert np.all(codes < 1 << space.num_bits)
    # every code names back its cell
    for i, c in enumerate(codes):
        bv = tuple(bool((int(c) >> (space.num_bits - 1 - k)) & 1) for k in range(space.num_bits))
        assert space.index_of_bits(bv) == i


@EXAMPLES
@given(bounds, st.integers(1, 10), st.integers(2, 50))
def test_non_periodic_codes_are_binary_indices(lb_ub, n, bins) -> None:
    dyn = DynamicCover(*lb_ub)
    lo, hi = dyn.cell_bounds(np.arange(1 << n), n)
    assert np.array_equal(dyn.codes((lo + hi) / 2, n), np.arange(1 << n))
    fixed = FixedCover(*lb_ub, bins)
    lo, hi = fixed.cell_bounds(np.arange(bins))
    assert np.array_equal(fixed.codes((lo + hi) / 2), np.arange(bins))


@EXAMPLES
@given(bounds, st.booleans(), st.floats(0, 1), st.integers(1, 16))
def test_truncating_a_bitvector_gives_the_enclosing_cell(lb_ub, periodic, frac, n) -> None:
    lb, ub = lb_ub
    space = DynamicCover(lb, ub, periodic=periodic)
    v = lb + frac * (ub - lb)
    bv = space.bits_of_point(v, n)
    lo, hi = space.box_of_bits(bv)
    tol = 1e-9 * (ub - lb)
    for k in range(n):
        assert space.bits_of_point(v, k) == bv[:k]
        c_lo, c_hi = space.box_of_bits(bv[:k])
        assert c_lo - tol <= lo and hi <= c_hi + tol


# ------------------------------------------------------------------------------ boxes
def _lattice_box(data, ncells: int, periodic: bool) -> tuple[int, int]:
    """Box ends in units of 1/SUB cell, never on a cell boundary: (a, b) with a < b."""
    span = SUB * ncells
    if periodic:
        # a and the length are 1..SUB/2-1 units past a boundary, so b = a + length is too
        a = SUB * data.draw(st.integers(-2 * ncells, 2 * ncells), label="a cell")
        a += data.draw(st.integers(1, SUB // 2 - 1), label="a units")
        length = SUB * data.draw(st.integers(0, ncells + 1), label="length cells")
        length += data.draw(st.integers(1, SUB // 2 - 1), label="length units")
        return a, a + length
    a = SUB * data.draw(st.integers(0, ncells - 1)) + data.draw(st.integers(1, SUB - 1))
    b = data.draw(st.integers(a, span - 1))
    return a, (b if b % SUB else b + 1)


def _reference(a: int, b: int, ncells: int, periodic: bool) -> tuple[set[int], set[int]]:
    """Cells meeting / inside the lattice box [a, b] (units of 1/SUB cell)."""
    over = range(a // SUB, b // SUB + 1)
    inner = range(-(-a // SUB), b // SUB)
    if periodic:
        if b - a >= SUB * ncells:
            return set(range(ncells)), set(range(ncells))
        return {c % ncells for c in over}, {c % ncells for c in inner}
    return set(over), set(inner)


@settings(max_examples=250, deadline=None)
@given(st.data(), bounds, st.booleans(), st.sampled_from(["dynamic", "fixed"]),
       st.integers(1, 5))
def test_box_bdds_are_the_cells_meeting_or_inside_the_box(data, lb_ub, periodic, kind, n
                                                           ) -> None:
    lb, ub = lb_ub
    space, nbits, m = _cover(lb_ub, periodic, kind, n)
    a_u, b_u = _lattice_box(data, m, periodic)
    cell = (ub - lb) / m
    a, b = lb + a_u * cell / SUB, lb + b_u * cell / SUB
    mgr = Manager()
    mgr.register("x", space)
    mgr.declare("x", bits=nbits)
    over = space.box_bdd(mgr, "x", (a, b), nbits)
    inner = space.box_bdd(mgr, "x", (a, b), nbits, inner=True)
    want_over, want_inner = _reference(a_u, b_u, m, periodic)
    assert decode(space, mgr, "x", over, nbits) == want_over
    assert decode(space, mgr, "x", inner, nbits) == want_inner
    assert inner & ~over == mgr.false
    assert mgr.count(over, nbits) == len(want_over)
    if periodic and b_u - a_u < SUB * m and b > ub:
        # the same wrap-around box written with lo > hi
        assert space.box_bdd(mgr, "x", (a, b - (ub - lb)), nbits) == over
        assert space.box_bdd(mgr, "x", (a, b - (ub - lb)), nbits, inner=True) == inner


@EXAMPLES
@given(st.integers(2, 20), st.integers(-30, 200), st.integers(0, 200))
def test_embedded_grid_box_is_the_points_inside(num, ja, length) -> None:
    """Box ends on a lattice of step / 7: a point p_k = lb + k step is inside iff 7k in [ja, jb]."""
    grid = EmbeddedGrid(num, -1.0, 2.0)
    jb = ja + length
    a, b = -1.0 + grid.step * ja / 7, -1.0 + grid.step * jb / 7
    mgr = Manager()
    mgr.register("u", grid)
    node = grid.box_bdd(mgr, "u", (a, b), clip=True)
    want = {k for k in range(num) if ja <= 7 * k <= jb}
    assert decode(grid, mgr, "u", node, grid.num_bits) == want
    assert grid.box_bdd(mgr, "u", (a, b), inner=True, clip=True) == node


@EXAMPLES
@given(st.integers(1, 40), st.integers(-4, 90), st.integers(0, 90))
def test_discrete_set_box_is_the_integers_inside(n, ja, length) -> None:
    space = DiscreteSet(n)
    a, b = ja / 2, (ja + length) / 2
    mgr = Manager()
    mgr.register("k", space)
    node = space.box_bdd(mgr, "k", (a, b), clip=True)
    want = {k for k in range(n) if a <= k <= b}
    assert decode(space, mgr, "k", node, space.num_bits) == want


@EXAMPLES
@given(bounds, st.booleans(), st.integers(1, 40))
def test_space_bdd_holds_exactly_the_cells(lb_ub, periodic, half) -> None:
    bins = 2 * half if periodic else 2 * half + 1
    space = FixedCover(*lb_ub, bins, periodic=periodic)
    mgr = Manager()
    mgr.register("x", space)
    node = space.space_bdd(mgr, "x")
    assert mgr.count(node, space.num_bits) == bins
    if bins <= 32:
        assert decode(space, mgr, "x", node, space.num_bits) == set(range(bins))
    # the whole interval, over- or under-approximated, is the whole space
    assert space.box_bdd(mgr, "x", lb_ub) == node
    assert space.box_bdd(mgr, "x", lb_ub, inner=True) == node


def test_dynamic_cover_space_bdd_is_true_and_ncells_doubles() -> None:
    space = DynamicCover(0.0, 1.0)
    mgr = Manager()
    mgr.register("x", space)
    assert space.space_bdd(mgr, "x", 5) == mgr.true
    assert [space.ncells(k) for k in range(4)] == [1, 2, 4, 8]
    assert space.num_bits is None


def test_point_bdd_is_the_cube_of_pt2bv() -> None:
    space = DynamicCover(-np.pi, np.pi, periodic=True)
    mgr = Manager()
    mgr.register("th", space)
    node = space.point_bdd(mgr, "th", 3.0, 4)
    assert mgr.count(node, 4) == 1
    bv = space.bits_of_point(3.0, 4)
    assert mgr.pick(node, mgr.bits("th", 4)) == dict(zip(mgr.bits("th", 4), bv, strict=True))
    # 3.0 is in the last of 16 cells of [-pi, pi): index 15, Gray code 1000
    assert space.index(3.0, 4) == 15 and bv == (True, False, False, False)


def _on_faces(data, space: Space, nbits: int) -> tuple[float, float]:
    """Box ends on cell faces (read off `cell_bounds`) or one float beside them."""
    m = space.ncells(nbits)
    lower, upper = space.cell_bounds(np.arange(m), nbits)
    faces = np.append(lower, upper[-1])
    ends = []
    for _ in range(2):
        f = float(faces[data.draw(st.integers(0, m))])
        step = data.draw(st.sampled_from([0, 0, -1, 1]))
        v = f if step == 0 else float(np.nextafter(f, step * np.inf))
        ends.append(min(max(v, space.lb), space.ub))
    return min(ends), max(ends)


def _reference_rules(space: Space, nbits: int, a: float, b: float) -> dict[str, set[int]]:
    """Brute force over the cells' closed boxes [lo, hi] (half-open: [lo, hi), last closed)."""
    m = space.ncells(nbits)
    lo, hi = space.cell_bounds(np.arange(m), nbits)
    closed = {i for i in range(m) if lo[i] <= b and hi[i] >= a}
    half = {i for i in range(m) if lo[i] <= b and (hi[i] > a or (i == m - 1 and a == hi[i]))}
    if space.periodic:  # ub is the point lb: the last cell is open, cell 0 holds ub
        half = {i for i in range(m) if lo[i] <= b and hi[i] > a}
        half |= {0} if b == space.ub else set()
        closed |= ({0} if b == space.ub else set()) | ({m - 1} if a == space.lb else set())
    inner = {i for i in range(m) if lo[i] >= a and hi[i] <= b}
    return {"closed": closed, "half-open": half, "inner": inner}


@settings(max_examples=250, deadline=None)
@given(st.data(), bounds, st.booleans(), st.sampled_from(["dynamic", "fixed"]),
       st.integers(1, 5))
def test_box_rules_on_faces_closed_half_open_and_inner(data, lb_ub, periodic, kind, n) -> None:
    """Box ends exactly on faces: `closed` also takes the cell below a lower face."""
    space, nbits, _m = _cover(lb_ub, periodic, kind, n)
    a, b = _on_faces(data, space, nbits)
    mgr = Manager()
    mgr.register("x", space)
    mgr.declare("x", bits=nbits)
    got = {"closed": space.box_bdd(mgr, "x", (a, b), nbits, closed=True),
           "half-open": space.box_bdd(mgr, "x", (a, b), nbits),
           "inner": space.box_bdd(mgr, "x", (a, b), nbits, inner=True)}
    want = _reference_rules(space, nbits, a, b)
    for rule, node in got.items():
        assert decode(space, mgr, "x", node, nbits) == want[rule], (rule, a, b)


def test_an_obstacle_edge_on_a_face_keeps_its_row_of_cells() -> None:
    """px in [0, 1] on 8 cells of [-2, 2]: the cell [-0.5, 0] touches it at 0 and is avoided."""
    from redax.models.dubins import dubins_problem

    problem = dubins_problem(3, obstacles=[((0.0, 1.0), (-0.5, 0.5))])
    assert problem.safe().count() == 8**3 - 4 * 4 * 8  # half-open cells left 8^3 - 3 * 3 * 8
    assert problem.avoid().count() == 4 * 4 * 8


def test_the_abbreviated_names_are_aliases_of_the_spelled_out_ones() -> None:
    mgr = Manager()
    for space, n in [(DynamicCover(-1.0, 3.0, periodic=True), 5), (FixedCover(0.0, 1.0, 6), 3),
                     (EmbeddedGrid(5, -1.0, 1.0), 3), (DiscreteSet(7), 3)]:
        v = float(space.cell_bounds(np.int64(2), n)[0])
        bv = space.bits_of_point(v, n)
        assert space.pt2bv(v, n) == bv and len(bv) == n
        assert space.bv2index(bv) == space.index_of_bits(bv) == 2
        assert space.bv2box(bv) == space.box_of_bits(bv)
        name = f"x{n}{type(space).__name__}"
        mgr.register(name, space)
        mgr.ensure_bits(name, n)
        box = space.box_of_bits(bv)
        assert space.box2bdd(mgr, name, box, n) == space.box_bdd(mgr, name, box, n)
