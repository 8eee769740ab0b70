"""Samplers: which cells each sample holds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    DynamicCover,
    EmbeddedGrid,
    Exhaustive,
    FixedCover,
    RandomBoxes,
    ShiftedGrids,
    SpaceError,
)
from redax.abstraction.samplers import Axis


def cells_of(lo: int, hi: int, m: int) -> frozenset[int]:
    return frozenset(i % m for i in range(lo, hi + 1))


@settings(max_examples=30)
@given(st.integers(2, 6), st.booleans())
def test_shifted_grids_separate_every_fine_cell_in_one_dimension(bits, periodic):
    a = Axis("x", DynamicCover(0.0, 1.0, periodic=periodic), bits)
    lo, hi = ShiftedGrids().ranges([a])
    m = 1 << bits
    assert len(lo) == m // 2 + (m // 2 if periodic else m // 2 - 1)
    samples = [cells_of(p, q, m) for p, q in zip(lo[:, 0], hi[:, 0], strict=True)]
    assert all(len(s) == 2 for s in samples)
    for j in range(m):  # inside the samples holding j and outside the others: j alone
        region = frozenset(range(m))
        for s in samples:
            region = region & s if j in s else region - s
        assert region == {j}


@st.composite
def sampler_axes(draw) -> Axis:
    """An axis of any cell count and periodicity: dynamic, fixed (odd counts too) or points."""
    kind = draw(st.sampled_from(["dynamic", "fixed", "grid"]))
    periodic = draw(st.booleans())
    if kind == "dynamic":
        return Axis("x", DynamicCover(0.0, 1.0, periodic=periodic), draw(st.integers(0, 4)))
    if kind == "fixed":
        bins = draw(st.integers(1, 11))
        space = FixedCover(0.0, 1.0, bins=bins, periodic=periodic and bins % 2 == 0)
        return Axis("x", space, space.num_bits)
    grid = EmbeddedGrid(draw(st.integers(1, 4)), 0.0, 1.0)
    return Axis("u", grid, grid.num_bits)


@settings(max_examples=60)
@given(st.lists(sampler_axes(), min_size=1, max_size=3))
def test_shifted_grids_cover_every_combination_of_fine_cells(axes):
    lo, hi = ShiftedGrids().ranges(axes)
    covered: set[tuple[int, ...]] = set()
    for row_lo, row_hi in zip(lo, hi, strict=True):
        per_axis = [sorted(cells_of(p, q, a.ncells))
                    for p, q, a in zip(row_lo, row_hi, axes, strict=True)]
        covered.update(itertools.product(*per_axis))
    assert covered == set(itertools.product(*[range(a.ncells) for a in axes]))


def test_shifted_grids_cover_the_upper_edge_of_an_odd_axis():
    """The issue's example: 4 x 5 cells, (0, 4) and (3, 4) were in no sample."""
    axes = [Axis("x", DynamicCover(0, 1), 2), Axis("y", FixedCover(0, 1, bins=5), 3)]
    lo, hi = ShiftedGrids().ranges(axes)
    cov = {(i, j) for a, b in zip(lo, hi, strict=True)
           for i in range(a[0], b[0] + 1) for j in range(a[1], b[1] + 1)}
    assert cov == {(i, j) for i in range(4) for j in range(5)}


def test_shifted_grids_in_three_dimensions_need_about_a_quarter_of_the_cells():
    axes = [Axis(n, DynamicCover(0.0, 1.0), 5) for n in "xyz"] + [
        Axis("u", EmbeddedGrid(3, 0.0, 1.0), 2)]
    lo, hi = ShiftedGrids().ranges(axes)
    assert len(lo) == (16**3 + 15**3) * 3  # against 32^3 * 3 fine cells
    assert np.all(lo[:, 3] == hi[:, 3])  # one control point per sample


def test_exhaustive_visits_each_cell_once():
    axes = [Axis("x", DynamicCover(0.0, 1.0, periodic=True), 3),
            Axis("u", EmbeddedGrid(3, 0, 1), 2)]
    lo, hi = Exhaustive().ranges(axes)
    assert np.array_equal(lo, hi) and len({tuple(r) for r in lo}) == len(lo) == 24


@settings(max_examples=30)
@given(st.integers(2, 7), st.booleans(), st.floats(0.01, 0.5), st.integers(0, 1000))
def test_random_boxes_are_sound_and_prefix_stable(bits, periodic, width, seed):
    a = Axis("x", DynamicCover(-1.0, 1.0, periodic=periodic), bits)
    u = Axis("u", EmbeddedGrid(2, 0.0, 1.0), 1)
    lo, hi = RandomBoxes(200, width, seed).ranges([a, u])
    m = 1 << bits
    assert np.all(hi[:, 0] - lo[:, 0] + 1 <= width * m + 1e-9)  # cells inside the box only
    assert np.all((0 <= lo[:, 0]) & (lo[:, 0] < m) & (hi[:, 0] >= lo[:, 0]))
    if not periodic:
        assert np.all(hi[:, 0] < m)
    assert set(lo[:, 1]) <= {0, 1}
    more_lo, _ = RandomBoxes(400, width, seed).ranges([a, u])
    assert np.array_equal(more_lo[: len(lo)], lo) or len(lo) == 0


def test_random_boxes_validate_their_arguments():
    with pytest.raises(SpaceError):
        RandomBoxes(0)
    with pytest.raises(SpaceError):
        RandomBoxes(10, width=(0.5, 0.1))
