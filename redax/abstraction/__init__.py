"""Abstraction: samplers, over-approximators (sound, growth bound, empirical), grids, and the
build of finite interfaces from sampled successor boxes, in this process or in workers."""

from redax.abstraction.build import InterfaceSpec, abstract, declare_by_sharing
from redax.abstraction.distbuild import build_in_workers
from redax.abstraction.grids import grid_cover, scots_points
from redax.abstraction.overapprox import Empirical, GrowthBound, SoundBox
from redax.abstraction.parallel import LocalPool, open_executor
from redax.abstraction.samplers import Exhaustive, RandomBoxes, ShiftedGrids

__all__ = [
    "abstract", "build_in_workers", "declare_by_sharing", "Empirical", "Exhaustive", "grid_cover",
    "GrowthBound", "InterfaceSpec", "LocalPool", "open_executor", "RandomBoxes", "scots_points",
    "ShiftedGrids", "SoundBox",
]
