"""redax: abstraction-based control synthesis with relational interfaces over BDDs."""

from redax.abstraction import InterfaceSpec, abstract
from redax.bdd import Manager
from redax.checkpoint import Checkpoint, GameCheckpoint, load_game_checkpoint
from redax.distbuild import build_in_workers
from redax.errors import (
    BDDMemoryError,
    CompositionError,
    ControllerError,
    NotASinkError,
    NotRefinableError,
    OutOfDomainError,
    PersistError,
    PrecisionError,
    RedaxError,
    SignatureMismatchError,
    SpaceError,
    SynthesisError,
    UnknownVariableError,
)
from redax.interface import Interface
from redax.interval import Interval
from redax.ops import (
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
from redax.overapprox import Empirical, GrowthBound, SoundBox
from redax.parallel import LocalPool, open_executor
from redax.samplers import Exhaustive, RandomBoxes, ShiftedGrids
from redax.spaces import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, Space
from redax.synthesis import (
    CoarseningPre,
    ControlPre,
    DecompCPre,
    GameResult,
    IterationRecord,
    MemorylessController,
    ReachAvoidGame,
    ReachGame,
    SafetyGame,
    downsample_with_progress,
    greedy_quantization,
)

__version__ = "0.1.0"

__all__ = [
    "BDDMemoryError", "CompositionError", "ControllerError", "DiscreteSet", "DynamicCover",
    "EmbeddedGrid", "FixedCover", "Interface", "Manager", "NotASinkError", "NotRefinableError",
    "OutOfDomainError", "PersistError", "PrecisionError", "RedaxError", "SignatureMismatchError",
    "Space", "SpaceError", "SynthesisError", "UnknownVariableError", "coarsen", "compose", "ihide",
    "nonblock", "ohide", "parallel", "refine", "refine_all", "refines", "rename", "series",
    "shared_refinable",
    "Empirical", "Exhaustive", "GrowthBound", "InterfaceSpec", "Interval", "RandomBoxes",
    "ShiftedGrids", "SoundBox", "abstract",
]
__all__ += [
    "CoarseningPre", "ControlPre", "DecompCPre", "GameResult", "IterationRecord",
    "MemorylessController", "ReachAvoidGame", "ReachGame", "SafetyGame",
    "downsample_with_progress", "greedy_quantization",
]
__all__ += ["Checkpoint", "GameCheckpoint", "LocalPool", "build_in_workers",
            "load_game_checkpoint", "open_executor"]
