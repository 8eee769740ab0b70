"""Samplers: which input boxes of an interface get simulated.

A sampler returns index ranges over the interface's input grid (at the interface's precision):
arrays `lo, hi` of shape (N, n_inputs) such that sample j holds, along input v, the cells
`lo[j, v] .. hi[j, v]`. On periodic covers a range may run past the last cell and wrap around
(`hi < lo + ncells`). Discrete inputs (controls on an `EmbeddedGrid`, a `DiscreteSet`) get one
point per sample. Each sample is later simulated over the closure of its cells, so it is sound
whatever the sampler; samples may overlap and need not align with anything.

- `Exhaustive()`: every cell (the PESSOA / SCOTS traversal), prod(ncells) samples.
- `ShiftedGrids()`: two grids of double-width cells, the second offset by one fine cell; their
  intersections induce the fine grid with about p^N / 2^(N-1) samples (paper, appendix).
- `RandomBoxes(n, width, seed)`: boxes with uniformly drawn widths (fractions of each domain) and
  offsets, under-approximated by the cells they contain (boxes holding no whole cell are dropped).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from redax.core.spaces import DiscreteSet, EmbeddedGrid, Space
from redax.errors import SizeError, SpaceError


@dataclass(frozen=True)
class Axis:
    """One input of an interface as a sampler sees it: its space at a precision."""

    name: str
    space: Space
    bits: int

    @property
    def ncells(self) -> int:
        return self.space.ncells(self.bits)

    @property
    def discrete(self) -> bool:
        """Points (controls) rather than cells of an interval."""
        return isinstance(self.space, EmbeddedGrid | DiscreteSet)

    @property
    def periodic(self) -> bool:
        return bool(getattr(self.space, "periodic", False))


def _grid(columns: Sequence[np.ndarray]) -> np.ndarray:
    """Cartesian product of per-axis 1-D arrays, (prod(len), k), the last axis varying fastest
    (C order)."""
    k = len(columns)
    if not k:
        return np.zeros((1, 0), np.int64)
    shape = [len(c) for c in columns]
    out = np.empty((*shape, k), dtype=np.int64)
    for v, c in enumerate(columns):  # broadcast each axis's values along its own dimension
        along = [1] * k
        along[v] = shape[v]
        out[..., v] = np.asarray(c).reshape(along)
    return out.reshape(-1, k)


def _product(per_axis: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Cartesian product of per-axis lists of ranges, each an (k_v, 2) array."""
    return _grid([r[:, 0] for r in per_axis]), _grid([r[:, 1] for r in per_axis])


MAX_SAMPLES = 1 << 31
"""The most samples a sampler lists (an int64 array of that many rows per input for its cells'
low ends, and one for their high ends unless they are the same cells)."""


def _check_count(sampler: object, axes: Sequence[Axis], per_axis: Sequence[int]) -> None:
    """Refuse, before allocating, a list of more than `MAX_SAMPLES` samples."""
    total = math.prod(per_axis)
    if total > MAX_SAMPLES:
        cells = ", ".join(f"{a.name}: {a.ncells:,} cells" for a in axes)
        raise SizeError(f"{sampler!r} over ({cells}) needs {total:.3g} samples, more than the "
                        f"{MAX_SAMPLES:,} a list of samples can hold: use fewer bits, or "
                        "RandomBoxes (a chosen number of samples)")


def _singletons(m: int) -> np.ndarray:
    i = np.arange(m, dtype=np.int64)
    return np.stack([i, i], axis=1)


class Exhaustive:
    """Every cell of the input grid, each control point: the disjoint traversal."""

    label = "exhaustive"

    def ranges(self, axes: Sequence[Axis]) -> tuple[np.ndarray, np.ndarray]:
        """Each sample is one cell: `lo` and `hi` are one read-only array (half the memory)."""
        _check_count(self, axes, [a.ncells for a in axes])
        cells = _grid([np.arange(a.ncells, dtype=np.int64) for a in axes])
        cells.flags.writeable = False
        return cells, cells

    def __repr__(self) -> str:
        return "Exhaustive()"


class ShiftedGrids:
    """Two coarse grids of double-width cells, the second shifted by half a coarse cell.

    Along a cover of m cells the first grid holds cells {2k, 2k+1} (and {m-1} alone when m is
    odd), so it covers every cell; the second holds {2k+1, 2k+2} (wrapping on periodic covers;
    interior only otherwise). Every combination of fine cells lies in a sample of the first
    grid, and every fine cell is the intersection
    of one cell of each grid (or, at a non-periodic edge, a first-grid cell minus the second
    grid), so shared refinement recovers the fine grid. Axes of fewer than 4 cells and discrete
    axes are traversed cell by cell in both grids.
    """

    label = "shifted-grids"

    def ranges(self, axes: Sequence[Axis]) -> tuple[np.ndarray, np.ndarray]:
        _check_count(self, axes, [a.ncells if a.discrete or a.ncells < 4 else (a.ncells + 1) // 2
                                  for a in axes])
        first, second = [], []
        for a in axes:
            m = a.ncells
            if a.discrete or m < 4:
                first.append(_singletons(m))
                second.append(_singletons(m))
                continue
            k = np.arange((m + 1) // 2, dtype=np.int64)
            first.append(np.stack([2 * k, np.minimum(2 * k + 1, m - 1)], axis=1))
            if a.periodic:
                starts = np.arange(1, m, 2, dtype=np.int64)
            else:
                starts = np.arange(1, m - 1, 2, dtype=np.int64)
            second.append(np.stack([starts, starts + 1], axis=1))
        lo1, hi1 = _product(first)
        lo2, hi2 = _product(second)
        return np.concatenate([lo1, lo2]), np.concatenate([hi1, hi2])

    def __repr__(self) -> str:
        return "ShiftedGrids()"


class RandomBoxes:
    """`n` random boxes: along each cover a width drawn uniformly from `width` (a fraction of the
    domain, or a (min, max) pair of fractions) and an offset drawn uniformly so that the box lies
    in the domain (anywhere on periodic covers, wrapping around). Discrete axes get one point
    drawn uniformly. Each box is under-approximated by the cells inside it; boxes that contain
    no whole cell are dropped, so fewer than `n` samples may come out."""

    label = "random-boxes"

    def __init__(self, n: int, width: float | tuple[float, float] = 0.04, seed: int = 0) -> None:
        if int(n) != n or n < 1:
            raise SpaceError(f"RandomBoxes needs a positive number of boxes, got {n}")
        if isinstance(width, int | float | np.number):
            wmin = wmax = float(width)
        else:
            wmin, wmax = (float(w) for w in width)
        if not 0 < wmin <= wmax <= 1:
            raise SpaceError(f"box widths must be fractions 0 < min <= max <= 1, got {width}")
        self.n, self.width, self.seed = int(n), (float(wmin), float(wmax)), int(seed)

    def ranges(self, axes: Sequence[Axis]) -> tuple[np.ndarray, np.ndarray]:
        # one row of uniforms per box, so the first boxes do not depend on n (anytime sampling)
        draws = np.random.default_rng(self.seed).random((self.n, len(axes), 2))
        lo = np.empty((self.n, len(axes)), np.int64)
        hi = np.empty((self.n, len(axes)), np.int64)
        for v, a in enumerate(axes):
            m = a.ncells
            if a.discrete or m == 1:  # a point each; a 0-bit cover is one cell, the domain
                lo[:, v] = hi[:, v] = np.minimum((draws[:, v, 0] * m).astype(np.int64), m - 1)
                continue
            # the box in cell coordinates t = (x - lb) / (ub - lb) * m
            w = (self.width[0] + (self.width[1] - self.width[0]) * draws[:, v, 0]) * m
            start = draws[:, v, 1] * (m if a.periodic else m - w)
            lo[:, v] = np.ceil(start).astype(np.int64)
            hi[:, v] = np.floor(start + w).astype(np.int64) - 1
            if not a.periodic:
                hi[:, v] = np.minimum(hi[:, v], m - 1)
        keep = np.all(hi >= lo, axis=1)
        lo, hi = lo[keep], hi[keep]
        for v, a in enumerate(axes):  # normalise wrapped ranges: 0 <= lo < m
            if a.periodic:
                shift = (lo[:, v] // a.ncells) * a.ncells
                lo[:, v] -= shift
                hi[:, v] -= shift
        return lo, hi

    def __repr__(self) -> str:
        w = self.width[0] if self.width[0] == self.width[1] else self.width
        return f"RandomBoxes(n={self.n}, width={w}, seed={self.seed})"

