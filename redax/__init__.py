"""redax: abstraction-based control synthesis with relational interfaces over BDDs."""

from redax.abstraction import InterfaceSpec, abstract, declare_by_sharing
from redax.automaton import Automaton, Guard, patrol, persistence, sequence
from redax.bdd import Manager
from redax.cascade import InnerLoop, inner_loop
from redax.cascade_file import load_cascade, save_cascade
from redax.checkpoint import Checkpoint, GameCheckpoint, load_game_checkpoint
from redax.distbuild import build_in_workers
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
    SpaceError,
    SynthesisError,
    UnknownVariableError,
)
from redax.export_c import export_c
from redax.grids import grid_cover, scots_points
from redax.interface import Interface
from redax.interval import Interval
from redax.lookup_table import LookupTable, export_npz, lookup_table
from redax.memory import AutomatonController
from redax.objectives import ObjectiveResult, solve
from redax.omega import BuchiGame, CoBuchiGame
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
from redax.persist import (
    load_automaton_controller,
    load_controller,
    load_interface,
    save_automaton_controller,
    save_controller,
    save_interface,
)
from redax.pipeline import NodeBudget, abstract_problem, node_schedule, predecessor, synthesize
from redax.problem import Problem
from redax.product import Product, declare_automaton, obstacle
from redax.reachability import cell_box, forward_reach, least_cost_rule
from redax.samplers import Exhaustive, RandomBoxes, ShiftedGrids
from redax.scots_dcdc import DcdcRun, run_dcdc
from redax.scots_vehicle import VehicleRun, solve_vehicle, vehicle_problem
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
from redax.system import (
    ODE,
    BlackBox,
    Component,
    Control,
    Enclosure,
    Reach,
    ReachAndStay,
    Safety,
    Solution,
    State,
    build_problem,
    synthesize_controller,
)

__version__ = "0.1.0"

__all__ = [
    "Automaton", "AutomatonController", "BuchiGame", "CoBuchiGame", "Guard", "ObjectiveResult",
    "Product", "declare_automaton", "load_automaton_controller", "obstacle", "patrol",
    "persistence", "save_automaton_controller", "sequence", "solve",
    "BDDMemoryError", "Checkpoint", "CoarseningPre", "CompositionError", "ControlPre",
    "EngineError",
    "ControllerError", "DecompCPre", "DiscreteSet", "DynamicCover", "EmbeddedGrid", "Empirical",
    "Exhaustive", "FixedCover", "GameCheckpoint", "GameResult", "GrowthBound", "Interface",
    "InterfaceSpec", "Interval", "IterationRecord", "LocalPool", "Manager", "MemorylessController",
    "NodeBudget", "NotASinkError", "NotRefinableError", "OutOfDomainError", "PersistError",
    "PrecisionError", "Problem", "RandomBoxes", "ReachAvoidGame", "ReachGame", "RedaxError",
    "RunFolderError", "SafetyGame", "ShiftedGrids", "SignatureMismatchError", "SizeError",
    "SoundBox", "Space", "SpaceError",
    "SynthesisError", "UnknownVariableError", "abstract", "abstract_problem", "build_in_workers",
    "coarsen", "compose", "declare_by_sharing", "downsample_with_progress", "greedy_quantization",
    "ihide", "load_controller", "load_game_checkpoint", "load_interface", "node_schedule",
    "nonblock", "ohide", "open_executor", "parallel", "predecessor", "refine", "refine_all",
    "refines", "rename", "save_controller", "save_interface", "series", "shared_refinable",
    "synthesize",
    "BlackBox", "Component", "Control", "Enclosure", "ODE", "Reach", "ReachAndStay", "Safety",
    "Solution", "State", "build_problem", "grid_cover", "scots_points", "synthesize_controller",
    "LookupTable", "export_c", "export_npz", "lookup_table",
    "InnerLoop", "cell_box", "forward_reach", "inner_loop", "least_cost_rule", "load_cascade",
    "save_cascade",
    "DcdcRun", "VehicleRun", "run_dcdc", "solve_vehicle", "vehicle_problem",
]
