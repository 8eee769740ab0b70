"""The pipeline of a `Problem`: abstraction, predecessor and game.

    monolithic:  cpre = ihide(u, ohide(x+, comp(comp(F_1, ..., F_n), Z)))
    decomposed:  the same, composing Z with one F_k at a time (never building comp(F_1..F_n))
    coarsening:  decomposed, with greedy quantization of Z above a BDD node budget

`abstract_problem` samples a system into the component interfaces, `synthesize` runs the reach
(or reach-avoid) game with the chosen predecessor.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import cast

from redax.abstraction.build import Sampler, abstract, declare_by_sharing
from redax.abstraction.overapprox import OverApproximator, SystemShape
from redax.abstraction.parallel import ExecutorChoice
from redax.core.bdd import Manager
from redax.core.interface import Interface
from redax.core.ops import compose
from redax.errors import SynthesisError
from redax.files.checkpoint import CheckpointLike, SamplingCheckpoint
from redax.pipeline.problem import Problem
from redax.synthesis.coarsening import CoarseningPre, greedy_quantization
from redax.synthesis.game_checkpoint import GameCheckpoint, ResumeLike, load_game_checkpoint
from redax.synthesis.games import GameResult, IterationRecord, ReachAvoidGame, ReachGame
from redax.synthesis.predecessors import ControlPre, DecompCPre, Predecessor


def abstract_problem(problem: Problem, system: SystemShape | None, sampler: Sampler,
                     overapprox: OverApproximator, *, executor: ExecutorChoice = "auto",
                     seed: int = 0, check: bool = True, progress: bool = False,
                     chunk_size: int | None = None, checkpoint: CheckpointLike | None = None
                     ) -> dict[str, Interface]:
    """Sample `system` into one interface per component spec of `problem`; `checkpoint` (a
    path or `redax.files.checkpoint.Checkpoint`) keeps the finished sampling tasks of all of them in
    one file, and a rerun samples only what it lacks."""
    store = None
    if checkpoint is not None:
        store = SamplingCheckpoint(checkpoint)
    declare_by_sharing(problem.mgr, list(problem.specs.values()))  # no-op where declared
    out = {}
    for k, (name, spec) in enumerate(problem.specs.items()):
        out[name] = abstract(problem.mgr, spec, system, sampler, overapprox, executor=executor,
                             seed=seed + k, check=check, progress=progress,
                             chunk_size=chunk_size, checkpoint=store)
    return out


def predecessor(problem: Problem, components: Mapping[str, Interface],
                mode: str = "decomposed", budget: NodeBudget | int | None = None
                ) -> Predecessor:
    """The controlled predecessor: `monolithic`, `decomposed` or `coarsening` (greedy
    quantization of Z whenever `budget` is exceeded: a `NodeBudget`, which a schedule may raise
    between iterations, or a node count; 10^5 nodes by default)."""
    comps = list(components.values())
    pairs, control = problem.state_pairs, list(problem.controls)
    if mode == "monolithic":
        return ControlPre(compose(*comps), pairs, control)
    if mode == "decomposed":
        return DecompCPre(comps, pairs, control)
    if mode == "coarsening":
        if not isinstance(budget, NodeBudget):
            budget = NodeBudget(budget or 100_000, problem.mgr)
        return CoarseningPre(DecompCPre(comps, pairs, control), greedy_quantization(),
                             max_nodes=budget.value, condition=budget.exceeded)
    raise SynthesisError(f"unknown predecessor mode {mode!r}; use monolithic, decomposed or "
                         "coarsening")


class NodeBudget:
    """A node budget that a schedule can raise while a game runs; with `memory_fraction`, also
    exceeded when CUDD uses more than that fraction of `mgr.max_memory` (the memory cap)."""

    def __init__(self, value: int, mgr: Manager | None = None,
                 memory_fraction: float | None = None) -> None:
        self.value = int(value)
        self.mgr, self.memory_fraction = mgr, memory_fraction

    def exceeded(self, z: Interface) -> bool:
        if z.nodes > self.value:
            return True
        mgr = self.mgr
        cap = getattr(mgr, "max_memory", None)
        return (self.memory_fraction is not None and cap is not None and mgr is not None
                and mgr.memory_in_use() > self.memory_fraction * cap)


def node_schedule(start: int, stop: int, steps: int) -> list[int]:
    """Node budgets growing geometrically from `start` to `stop` over `steps` iterations, then
    staying at `stop` (the paper's lander: 10^5 up to 10^6)."""
    if steps <= 1:
        return [stop]
    ratio = (stop / start) ** (1.0 / (steps - 1))
    return [int(round(start * ratio**k)) for k in range(steps)]


def synthesize(problem: Problem, components: Mapping[str, Interface], *,
               mode: str = "decomposed", steps: int | None = None, max_nodes: int | None = None,
               budgets: Sequence[int] | None = None, progress: bool = False,
               time_budget: float | None = None,
               callback: Callable[[IterationRecord], None] | None = None,
               checkpoint: CheckpointLike | None = None, resume: ResumeLike | None = None,
               memory_fraction: float | None = None) -> GameResult:
    """Run the reach (or, with avoid boxes, reach-avoid) game of `problem`.

    With `mode="coarsening"`, `budgets[k]` is the node budget of iteration k + 1 (the last one
    holds afterwards); otherwise the budget is `max_nodes` throughout. `checkpoint` / `resume`:
    see `redax.synthesis.games` (a resumed run continues the budget schedule where it stopped);
    `memory_fraction`: see `NodeBudget`.
    """
    done = 0
    if resume is not None:
        if not isinstance(resume, GameCheckpoint):
            resume = load_game_checkpoint(resume, problem.mgr)
        done = len(resume.trace)
    budget = NodeBudget(budgets[min(done, len(budgets) - 1)] if budgets else
                        (max_nodes or 100_000), problem.mgr, memory_fraction)
    pre = predecessor(problem, components, mode, budget)
    target, safe = problem.target(), problem.safe()
    game = ReachGame(pre, target) if safe is None else ReachAvoidGame(pre, target, safe)
    hook = callback
    if budgets and mode == "coarsening":
        plan = list(budgets)
        coarse = cast(CoarseningPre, pre)  # the coarsening mode's predecessor

        def hook(record: IterationRecord) -> None:
            coarse.max_nodes = budget.value = plan[min(record.step, len(plan) - 1)]
            if callback is not None:
                callback(record)

    return game.run(steps=steps, progress=progress, time_budget=time_budget, callback=hook,
                    checkpoint=checkpoint, resume=resume)
