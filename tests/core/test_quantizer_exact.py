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
from redax.spaces import Space

EXACT = settings(max_examples=150, deadline=None)
finite = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)


@st.composite
def intervals(draw) -> tuple[float, float]:
    a, b = draw(finite), draw(finite)
    if a == b:
        b = np.nextafter(a, np.inf) if draw(st.booleans()) else a + 1.0
    return min(a, b), max(a, b)


@st.composite
def covers(draw) -> tuple[Space, int]:
    """A dynamic cover at 0..62 bits or a fixed cover of 1..5000 bins, periodic or not."""
    lb, ub = draw(intervals())
    periodic = draw(st.booleans())
    if draw(st.booleans()):
        return DynamicCover(lb, ub, periodic=periodic), draw(st.integers(0, 62))
    bins = draw(st.integers(1, 5000))
    space = FixedCover(lb, ub, bins + (bins % 2 if periodic else 0), periodic=periodic)
    return space, space.num_bits


def face_indices(m: int, rng: np.random.Generator) -> np.ndarray:
    if m <= 256:
        return np.arange(m + 1)
    return np.unique(np.concatenate([[0, 1, 2, m - 2, m - 1, m], rng.integers(0, m + 1, 200)]))


def faces(space: Space, nbits: int, idx: np.ndarray) -> np.ndarray:
    """Face i: the lower end of cell i, and the upper end of the last cell for i = m."""
    m = space.ncells(nbits)
    lower = np.asarray(space.cell_bounds(np.minimum(idx, m - 1), nbits)[0], dtype=float)
    upper = np.asarray(space.cell_bounds(m - 1, nbits)[1], dtype=float)
    return np.where(idx == m, upper, lower)


def probes(space: Space, nbits: int, seed: int) -> np.ndarray:
    """Faces, their float neighbours and random floats, within the space's domain."""
    rng = np.random.default_rng(seed)
    f = faces(space, nbits, face_indices(space.ncells(nbits), rng))
    pts = np.concatenate([f, np.nextafter(f, -np.inf), np.nextafter(f, np.inf),
                          space.lb + rng.random(200) * (space.ub - space.lb),
                          [space.lb, space.ub]])
    keep = (pts >= space.lb) & ((pts < space.ub) if space.periodic else (pts <= space.ub))
    return pts[keep]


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
        b_lo, b_hi = space.bv2box(space.pt2bv(p, nbits))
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
