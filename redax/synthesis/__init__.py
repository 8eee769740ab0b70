"""Synthesis: controlled predecessors (monolithic, decomposed, coarsening), reach, safety,
reach-avoid and omega-regular games, automata and their products, and the controllers they
produce, with their files."""

from redax.synthesis.automaton import Automaton, Guard, patrol, persistence, sequence
from redax.synthesis.coarsening import (
    CoarsenContext,
    Coarsening,
    CoarseningPre,
    DownsampleWithProgress,
    GreedyQuantization,
    Heuristic,
    downsample_with_progress,
    greedy_quantization,
)
from redax.synthesis.controller import MemorylessController
from redax.synthesis.controller_files import (
    load_automaton_controller,
    load_controller,
    save_automaton_controller,
    save_controller,
)
from redax.synthesis.game_checkpoint import GameCheckpoint, load_game_checkpoint
from redax.synthesis.games import GameResult, IterationRecord, ReachAvoidGame, ReachGame, SafetyGame
from redax.synthesis.memory import AutomatonController
from redax.synthesis.objectives import ObjectiveResult, solve
from redax.synthesis.omega import BuchiGame, CoBuchiGame
from redax.synthesis.predecessors import ControlPre, DecompCPre, Predecessor
from redax.synthesis.product import Product, declare_automaton, obstacle
from redax.synthesis.reachability import cell_box, forward_reach, least_cost_rule

__all__ = [
    "Predecessor",
    "Heuristic",
    "GreedyQuantization",
    "DownsampleWithProgress",
    "Coarsening",
    "CoarsenContext",
    "Automaton", "AutomatonController", "BuchiGame", "cell_box", "CoarseningPre", "CoBuchiGame",
    "ControlPre", "declare_automaton", "DecompCPre", "downsample_with_progress", "forward_reach",
    "GameCheckpoint", "GameResult", "greedy_quantization", "Guard", "IterationRecord",
    "least_cost_rule", "load_automaton_controller", "load_controller", "load_game_checkpoint",
    "MemorylessController", "ObjectiveResult", "obstacle", "patrol", "persistence", "Product",
    "ReachAvoidGame", "ReachGame", "SafetyGame", "save_automaton_controller", "save_controller",
    "sequence", "solve",
]
