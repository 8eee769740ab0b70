"""`index` and `cell_bounds` agree exactly: a point lies in the closed box of its own cell.

Checked on random bounds at every precision, over random floats and the `np.nextafter`
neighbours of every face (all faces for up to 256 cells, the first, last and random ones
beyond), for the four spaces, without tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, OutOfDomainError
from tests.strategies import covers, face_indices, faces, intervals, probes

EXACT = settings(max_examples=150, deadline=None)

@EXACT
@given(covers(), st.integers(0, 2**32 - 1))
def test_a_point_lies_in_the_closed_box_of_its_own_cell(cover, seed) -> None:
    space, nbits = cover
    pts = probes(space, nbits, seed)
    idx = space.index(pts, nbits)
    lo, hi = space.cell_bounds(idx, nbits)
    bad = ~((lo <= pts) & (pts <= hi))
    assert not bad.any(), (space, nbits, pts[bad][:3], lo[bad][:3], hi[bad][:3])
    assert np.all((0 <= idx) & (idx < space.ncells(nbits)))
    # the bit-vector of each point decodes to the same box
    for p in pts[:: max(1, len(pts) // 8)]:
        b_lo, b_hi = space.box_of_bits(space.bits_of_point(p, nbits))
        assert b_lo <= p <= b_hi


@EXACT
@given(covers())
def test_the_outer_faces_are_the_bounds_and_faces_never_decrease(cover) -> None:
    space, nbits = cover
    m = space.ncells(nbits)
    assert space.cell_bounds(0, nbits)[0] == space.lb
    assert space.cell_bounds(m - 1, nbits)[1] == space.ub
    f = faces(space, nbits, face_indices(m, np.random.default_rng(0)))
    assert np.all(np.diff(f) >= 0)


@EXACT
@given(st.integers(1, 300), intervals(), st.integers(0, 2**32 - 1))
def test_embedded_grid_points_and_their_neighbours_quantize_to_their_own_box(num, lb_ub, seed
                                                                          ) -> None:
    lb, ub = lb_ub if num > 1 else (lb_ub[0], lb_ub[0])
    if num > 1 and (ub - lb) / (num - 1) <= 1e-6 * max(abs(lb), abs(ub), 1.0):
        ub = lb + num * max(abs(lb), 1.0)  # points far enough apart to be told apart
    grid = EmbeddedGrid(num, lb, ub)
    k = np.random.default_rng(seed).integers(0, num, 20)
    p = np.asarray(grid.points)[k]
    assert np.array_equal(grid.index(p), k)
    assert np.array_equal(grid.cell_bounds(k)[0], p) and np.array_equal(grid.cell_bounds(k)[1], p)
    assert grid.points[-1] == ub and grid.points[0] == lb
    for q in (np.nextafter(p, -np.inf), np.nextafter(p, np.inf)):
        inside = (q >= lb) & (q <= ub)
        assert np.array_equal(grid.index(q[inside]), k[inside])


@EXACT
@given(st.integers(1, 1000), st.integers(0, 2**32 - 1))
def test_discrete_set_elements_are_their_own_box_and_neighbours_are_refused(n, seed) -> None:
    space = DiscreteSet(n)
    k = np.random.default_rng(seed).integers(0, n, 20)
    assert np.array_equal(space.index(k.astype(float)), k)
    lo, hi = space.cell_bounds(k)
    assert np.array_equal(lo, k) and np.array_equal(hi, k)
    with pytest.raises(OutOfDomainError):
        space.index(np.nextafter(float(k[0]), np.inf))


def test_the_issue_examples_are_exact() -> None:
    s = FixedCover(-1.3, 2.9, bins=3)
    p = 0.10000000000000007
    lo, hi = s.cell_bounds(s.index(p))
    assert lo <= p <= hi
    d = DynamicCover(-np.pi, np.e)
    assert d.cell_bounds(127, 7)[1] == np.e
