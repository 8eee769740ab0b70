"""redax: abstraction-based control synthesis with relational interfaces over BDDs.

The names below load on first use (PEP 562): `import redax` reads this file alone, and
`from redax import Manager` imports `redax.core` then. `EXPORTS` says where each name lives;
the imports under `TYPE_CHECKING` are the same names for type checkers
(`tests/core/test_lazy_import.py` holds the two equal).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from redax.version import __version__ as __version__

EXPORTS: dict[str, tuple[str, ...]] = {
    "redax.abstraction": ("Empirical", "Exhaustive", "GrowthBound", "InterfaceSpec", "LocalPool",
        "RandomBoxes", "ShiftedGrids", "SoundBox", "abstract", "build_in_workers",
        "declare_by_sharing", "grid_cover", "open_executor", "scots_points"),
    "redax.core": ("DiscreteSet", "DynamicCover", "EmbeddedGrid", "FixedCover", "Interface",
        "Interval", "Manager", "Space", "coarsen", "compose", "ihide", "nonblock", "ohide",
        "parallel", "refine", "refine_all", "refines", "rename", "series", "shared_refinable"),
    "redax.errors": ("BDDMemoryError", "CompositionError", "ControllerError", "EngineError",
        "NotASinkError", "NotRefinableError", "OutOfDomainError", "PersistError",
        "PrecisionError", "RedaxError", "RunFolderError", "SignatureMismatchError", "SizeError",
        "SlowStepWarning", "SpaceError", "SynthesisError", "UnknownVariableError"),
    "redax.export": ("LookupTable", "export_c", "export_npz", "lookup_table"),
    "redax.files": ("Checkpoint", "load_interface", "save_interface"),
    "redax.models": ("DcdcRun", "VehicleRun", "run_dcdc", "solve_vehicle", "vehicle_problem"),
    "redax.pipeline": ("ODE", "BlackBox", "Component", "Control", "Enclosure", "InnerLoop",
        "NodeBudget", "Problem", "Reach", "ReachAndStay", "Safety", "Solution", "State",
        "abstract_problem", "build_problem", "inner_loop", "load_cascade", "node_schedule",
        "predecessor", "save_cascade", "synthesize", "synthesize_controller"),
    "redax.synthesis": ("Automaton", "AutomatonController", "BuchiGame", "CoarseningPre",
        "CoBuchiGame", "ControlPre", "DecompCPre", "GameCheckpoint", "GameResult", "Guard",
        "IterationRecord", "MemorylessController", "ObjectiveResult", "Product", "ReachAvoidGame",
        "ReachGame", "SafetyGame", "cell_box", "declare_automaton", "downsample_with_progress",
        "forward_reach", "greedy_quantization", "least_cost_rule", "load_automaton_controller",
        "load_controller", "load_game_checkpoint", "obstacle", "patrol", "persistence",
        "save_automaton_controller", "save_controller", "sequence", "solve"),
}
"""The public names of each subpackage that `redax` re-exports."""

_HOME = {name: module for module, names in EXPORTS.items() for name in names}
_SUBPACKAGES = ("abstraction", "core", "errors", "export", "files", "models", "pipeline",
                "synthesis", "version")

__all__ = sorted(_HOME)


def __getattr__(name: str) -> object:
    """A re-exported name (or a subpackage), imported on first use and kept."""
    if name in _HOME:
        value = getattr(importlib.import_module(_HOME[name]), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"redax.{name}")
    else:
        raise AttributeError(f"module 'redax' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_HOME})


if TYPE_CHECKING:
    from redax.abstraction import (
        Empirical,
        Exhaustive,
        GrowthBound,
        InterfaceSpec,
        LocalPool,
        RandomBoxes,
        ShiftedGrids,
        SoundBox,
        abstract,
        build_in_workers,
        declare_by_sharing,
        grid_cover,
        open_executor,
        scots_points,
    )
    from redax.core import (
        DiscreteSet,
        DynamicCover,
        EmbeddedGrid,
        FixedCover,
        Interface,
        Interval,
        Manager,
        Space,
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
    from redax.errors import (
        BDDMemoryError,
        CompositionError,
        ControllerError,
        EngineError,
        NotASinkError,
        NotRefinableError,
        OutOfDomainError,
        PersistError,
        PrecisionError,
        RedaxError,
        RunFolderError,
        SignatureMismatchError,
        SizeError,
        SlowStepWarning,
        SpaceError,
        SynthesisError,
        UnknownVariableError,
    )
    from redax.export import LookupTable, export_c, export_npz, lookup_table
    from redax.files import Checkpoint, load_interface, save_interface
    from redax.models import DcdcRun, VehicleRun, run_dcdc, solve_vehicle, vehicle_problem
    from redax.pipeline import (
        ODE,
        BlackBox,
        Component,
        Control,
        Enclosure,
        InnerLoop,
        NodeBudget,
        Problem,
        Reach,
        ReachAndStay,
        Safety,
        Solution,
        State,
        abstract_problem,
        build_problem,
        inner_loop,
        load_cascade,
        node_schedule,
        predecessor,
        save_cascade,
        synthesize,
        synthesize_controller,
    )
    from redax.synthesis import (
        Automaton,
        AutomatonController,
        BuchiGame,
        CoarseningPre,
        CoBuchiGame,
        ControlPre,
        DecompCPre,
        GameCheckpoint,
        GameResult,
        Guard,
        IterationRecord,
        MemorylessController,
        ObjectiveResult,
        Product,
        ReachAvoidGame,
        ReachGame,
        SafetyGame,
        cell_box,
        declare_automaton,
        downsample_with_progress,
        forward_reach,
        greedy_quantization,
        least_cost_rule,
        load_automaton_controller,
        load_controller,
        load_game_checkpoint,
        obstacle,
        patrol,
        persistence,
        save_automaton_controller,
        save_controller,
        sequence,
        solve,
    )
