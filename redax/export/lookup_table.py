"""A controller as a dense lookup table, and its `.npz` file (read with numpy alone).

Cell `c = (i_1, ..., i_k)` of the state grid (one index per state, in the controller's state
order) has the flat index `sum_k i_k * prod_{l > k} m_l` (the last state varies fastest), and
`i_k` is the cover's own quantizer `Space.index`: the last i with face `f(i) = min(lb + i ((ub -
lb) / m), ub) <= x_k`, capped at m - 1, after wrapping periodic states into [lb, ub). Input j is
`controller.inputs()[j]`, the control combinations in row-major order of the controls' element
indices (the last control varies fastest). `mask[c, j // 8] >> (j % 8) & 1` says whether input j
is allowed in cell c (never outside the winning set), and the controller's own choice, as
`ControllerPolicy`'s "progress", is the allowed input of lowest j. docs/export.md describes the
file and gives a numpy reader.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from redax.core.dense import MAX_CELLS
from redax.core.spaces import DynamicCover, FixedCover
from redax.errors import ControllerError
from redax.files.persist import atomic_write
from redax.synthesis.controller import MemorylessController

FORMAT = "redax-lookup-table"
VERSION = 1


@dataclass(frozen=True)
class LookupTable:
    """The grid of a controller's states (per state: name, space kind, bounds, bits, number of
    cells, periodicity), its inputs' control values, and per cell the allowed-input bitmask and
    the level (-1 outside the winning set)."""

    states: list[str]
    kind: list[str]
    lb: np.ndarray
    ub: np.ndarray
    bits: np.ndarray
    cells: np.ndarray
    periodic: np.ndarray
    controls: list[str]
    inputs: np.ndarray
    mask: np.ndarray
    level: np.ndarray

    def pick(self) -> np.ndarray:
        """Per cell the allowed input of lowest index, -1 where none is allowed."""
        bits = np.unpackbits(self.mask, axis=1, bitorder="little")[:, : len(self.inputs)]
        return np.where(bits.any(axis=1), np.argmax(bits, axis=1), -1).astype(np.int32)


def lookup_table(controller: MemorylessController, max_cells: int = MAX_CELLS) -> LookupTable:
    """The dense table of a controller whose states are covers (`DynamicCover`, `FixedCover`);
    `ControllerError` naming a state of another space, or a grid of more than `max_cells`."""
    for x, space in controller.states.items():
        if not isinstance(space, DynamicCover | FixedCover):
            raise ControllerError(f"state {x} lies in {space!r}: lookup tables quantize covers "
                                  "(DynamicCover, FixedCover) only")
    level = controller.level_table(max_cells).reshape(-1)
    allowed = controller.allowed_table(max_cells).reshape(len(level), -1) & (level >= 0)[:, None]
    names = list(controller.controls)
    spaces = [s for s in controller.states.values()
              if isinstance(s, DynamicCover | FixedCover)]  # all of them (checked above)
    return LookupTable(
        states=list(controller.states), kind=[type(s).__name__ for s in spaces],
        lb=np.array([s.lb for s in spaces], dtype=float),
        ub=np.array([s.ub for s in spaces], dtype=float),
        bits=np.array([controller.prec[x] for x in controller.states], dtype=np.int64),
        cells=np.array(controller.shape, dtype=np.int64),
        periodic=np.array([s.periodic for s in spaces], dtype=bool),
        controls=names,
        inputs=np.array([[u[n] for n in names] for u in controller.inputs()], dtype=float),
        mask=np.packbits(allowed, axis=1, bitorder="little"), level=level.astype(np.int32))


def export_npz(controller: MemorylessController, path: str | os.PathLike,
               max_cells: int = MAX_CELLS) -> LookupTable:
    """Write the lookup table of a controller to `path` atomically (a compressed `.npz`, its
    arrays named as the fields of `LookupTable`, plus `format` and `version`); return it."""
    table = lookup_table(controller, max_cells)
    # numpy's stubs type `savez_compressed`'s keywords as its own options (allow_pickle: bool)
    arrays: dict[str, Any] = {k: np.asarray(v) for k, v in table.__dict__.items()}
    atomic_write(path, lambda fh: np.savez_compressed(
        fh, format=np.array(FORMAT), version=np.array(VERSION), **arrays), suffix=".npz")
    return table
