"""The symbolic core: BDD engines (CUDD through dd, oxidd), spaces and their bit
encodings, relational interfaces and the operators on them, interval arithmetic."""

from redax.core.bdd import Manager, default_engine
from redax.core.interface import NEXT, Interface
from redax.core.interval import Interval
from redax.core.ops import (
    coarsen,
    compose,
    ihide,
    nonblock,
    ohide,
    parallel,
    refine,
    refine_all,
    refines,
    rename,
    series,
    shared_refinable,
)
from redax.core.spaces import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, Space

__all__ = [
    "coarsen", "compose", "default_engine", "DiscreteSet", "DynamicCover", "EmbeddedGrid",
    "FixedCover", "ihide", "Interface", "Interval", "Manager", "NEXT", "nonblock", "ohide",
    "parallel", "refine", "refine_all", "refines", "rename", "series", "shared_refinable", "Space",
]
