"""Control synthesis in one import: controlled predecessors, coarsening, games (section 2, 5.2, 6).

The parts live in `redax.predecessors` (`ControlPre`, `DecompCPre`), `redax.coarsening`
(`CoarseningPre` and the heuristics) and `redax.games` (`ReachGame`, `SafetyGame`,
`ReachAvoidGame`, `GameResult`, `IterationRecord`).
"""

from redax.coarsening import (
    CoarsenContext,
    Coarsening,
    CoarseningPre,
    DownsampleWithProgress,
    GreedyQuantization,
    Heuristic,
    downsample_with_progress,
    greedy_quantization,
)
from redax.controller import MemorylessController
from redax.games import GameResult, IterationRecord, ReachAvoidGame, ReachGame, SafetyGame
from redax.predecessors import ControlPre, DecompCPre, Predecessor

__all__ = [
    "CoarsenContext", "Coarsening", "CoarseningPre", "ControlPre", "DecompCPre",
    "DownsampleWithProgress", "GameResult", "GreedyQuantization", "Heuristic", "IterationRecord",
    "MemorylessController", "Predecessor", "ReachAvoidGame", "ReachGame", "SafetyGame",
    "downsample_with_progress", "greedy_quantization",
]
