"""Synthesize, then roll out: each stage of a synthesis program, one function each.

`synthesize_then_rollout` chains them: `plan_checkpoints` (where the run saves while it goes),
`abstract_and_solve` (sampling and the game, timed), `stop_if_partial` (an interrupted or
memory-capped game publishes its partial result and exits), `save_result` (the controller file
with the metadata that replays it), and `roll_out` (the closed loop from the winning set and
from the environment's resets).
"""

from __future__ import annotations

import argparse
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import gymnasium

from controllers import ControllerPolicy, ValidationReport, validate, validate_from_reset
from controllers.closed_loop import action_table, make_env, policy_for, reached_by
from redax.abstraction.build import Sampler, System
from redax.abstraction.overapprox import OverApproximator, SoundBox
from redax.abstraction.parallel import open_executor
from redax.core.bdd import is_memory_error
from redax.core.interface import Interface
from redax.core.types import JSON, JSONObject
from redax.errors import SynthesisError
from redax.files.checkpoint import Checkpoint
from redax.files.persist import remove_stale_temporaries
from redax.pipeline.problem import Problem
from redax.pipeline.stages import abstract_problem, synthesize
from redax.synthesis.controller_files import save_controller
from redax.synthesis.games import GameResult
from redax_cli.exits import EXIT_INTERRUPTED, EXIT_MEMORY, memory_message, stop
from redax_cli.options import CHECKPOINT_SHARE, check_resume, run_config
from redax_cli.outdir import OutputFolder


class Stopwatch:
    """Named wall-clock durations, in seconds."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextmanager
    def time(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0


@dataclass
class Run:
    """What one synthesize-then-rollout produced."""

    problem: Problem
    components: dict[str, Interface]
    result: GameResult
    report: ValidationReport
    watch: Stopwatch
    controller_path: str
    from_reset: ValidationReport | None = None


@dataclass
class CheckpointPlan:
    """Where a run saves while it goes. `asked`: the file of --checkpoint or --resume (None:
    a game checkpoint only under --max-memory, into the run's folder)."""

    asked: str | None
    game_file: str
    samples_file: str | None
    samples: Checkpoint | None
    game: Checkpoint | None


def _staged(folder: OutputFolder, path: str, keep: bool) -> str:
    """Where a run writes a file it was given: inside --out, in the staging folder (a copy of
    the current one when `keep`), so that --out only ever receives finished files."""
    if os.path.dirname(os.path.abspath(path)) != folder.out:
        remove_stale_temporaries(os.path.dirname(os.path.abspath(path)))
        return path
    staged = folder.path(os.path.basename(path))
    if keep and os.path.exists(path):
        shutil.copy2(path, staged)
    return staged


def plan_checkpoints(args: argparse.Namespace, folder: OutputFolder,
                     config: JSONObject) -> CheckpointPlan:
    """The game and sampling checkpoints the flags ask for (see `CheckpointPlan`)."""
    asked = args.checkpoint or args.resume
    game_file = folder.final("checkpoint.redax") if asked is None else asked
    samples_file = asked + ".samples.npz" if asked else None
    samples = Checkpoint(
        _staged(folder, samples_file, keep=True), every=args.checkpoint_every,
        seconds=args.checkpoint_seconds, share=CHECKPOINT_SHARE, final=False) \
        if samples_file else None
    game = None if asked is None and args.max_memory is None else Checkpoint(
        _staged(folder, game_file, keep=False),
        every=args.checkpoint_every if asked else None,
        seconds=args.checkpoint_seconds, share=CHECKPOINT_SHARE, final=False, config=config)
    return CheckpointPlan(asked, game_file, samples_file, samples, game)


def abstract_and_solve(problem: Problem, system: System, sampler: Sampler,
                       overapprox: OverApproximator, args: argparse.Namespace,
                       folder: OutputFolder, plan: CheckpointPlan, watch: Stopwatch, *,
                       mode: str, max_nodes: int | None, budgets: list[int] | None
                       ) -> tuple[dict[str, Interface], GameResult]:
    """The interfaces and the game's result, each stage timed. A hit of the memory cap or an
    interrupt before the game publishes what was sampled and exits (`EXIT_MEMORY`, 130)."""
    progress = not args.no_progress
    try:
        with watch.time("abstraction"), open_executor(
                args.executor, scheduler=args.scheduler, workers=args.workers) as executor:
            comps = abstract_problem(problem, system, sampler, overapprox, executor=executor,
                                     seed=args.seed, progress=progress,
                                     chunk_size=args.chunk_size or (
                                         16384 if isinstance(overapprox, SoundBox) else 512),
                                     checkpoint=plan.samples)
        with watch.time("synthesis"):
            result = synthesize(problem, comps, mode=mode, steps=args.steps,
                                max_nodes=max_nodes, budgets=budgets, progress=progress,
                                checkpoint=plan.game, resume=args.resume,
                                memory_fraction=args.coarsen_memory)
    except (KeyboardInterrupt, Exception) as exc:
        # numpy's MemoryError ("Unable to allocate ...") is no hit of CUDD's cap: run_main
        memory = is_memory_error(exc) and not str(exc).startswith("Unable to allocate")
        if not (memory or isinstance(exc, KeyboardInterrupt)):
            raise
        saved = [plan.samples_file] if plan.samples_file and plan.samples \
            and os.path.exists(plan.samples.path) else []
        reuse = f"--checkpoint {plan.asked} (it reuses the finished sampling tasks)" \
            if saved else None
        if memory:
            stop(folder, EXIT_MEMORY, memory_message(args, str(exc)) + " Nothing sound was "
                 "complete yet (the cap was hit before the game).", saved, reuse)
        stop(folder, EXIT_INTERRUPTED, "interrupted before the game began: the result is "
             "partial, nothing sound is complete yet.", saved, reuse)
    return comps, result


def controller_meta(problem: Problem, result: GameResult, env_kwargs: JSONObject,
                    **save_meta: JSON) -> JSONObject:
    """What the controller file says besides the controller: its environment, period, idle
    controls and action table (all a replay needs), and the game."""
    return dict(system=problem.name, env_id=problem.env_id, env_kwargs=env_kwargs,
                game_steps=result.steps, period=problem.period, idle=dict(problem.idle),
                reached_info=problem.reached_info,
                actions=None if result.controller is None
                else list(action_table(result.controller, problem.action_of, problem.cost)),
                **save_meta)


def stop_if_partial(result: GameResult, args: argparse.Namespace, folder: OutputFolder,
                    plan: CheckpointPlan, meta: JSONObject) -> None:
    """Exit (`EXIT_MEMORY`, 130) after a game stopped by the memory cap or an interrupt, or
    one whose controller hit the cap after its last iteration, publishing its partial
    controller and saying how to resume."""
    reason = result.reason or ""
    capped = result.controller is None and "memory" in reason
    if not capped and not (result.interrupted and (
            "memory" in reason or "KeyboardInterrupt" in reason)):
        return
    saved = [plan.game_file] if plan.game and os.path.exists(plan.game.path) else []
    if result.controller is not None:
        save_controller(folder.path("controller.redax"), result.controller, partial=True,
                        **meta)
        saved.append(folder.final("controller.redax"))
    won = f"{result.trace[-1].states if result.trace else 0:,} winning states"
    resume = f"--resume {plan.game_file}" if saved and saved[0] == plan.game_file else None
    if "memory" in reason:
        stop(folder, EXIT_MEMORY, memory_message(args, f"{reason} after "
             f"{result.steps} complete iterations ({won})."), saved, resume)
    stop(folder, EXIT_INTERRUPTED, f"interrupted: the result is partial ({result.steps} "
         f"complete game iterations, {won}; the controller is sound on them).", saved, resume)


def roll_out(problem: Problem, result: GameResult, policy: ControllerPolicy, env: gymnasium.Env,
             args: argparse.Namespace, watch: Stopwatch
             ) -> tuple[ValidationReport, ValidationReport | None]:
    """The closed loop from random winning states and (unless --reset-episodes 0) from the
    environment's resets, each timed."""
    progress = not args.no_progress
    with watch.time("rollout"):
        report = validate(env, policy, episodes=args.episodes,
                          max_steps=None if policy.on_outside == "fallback"
                          else result.steps + 1,
                          seed=args.seed, winning=result.controller, progress=progress,
                          reached=reached_by(problem.reached_info))
    from_reset = None
    if args.reset_episodes > 0:
        with watch.time("rollout_from_reset"):
            from_reset = validate_from_reset(env, policy, episodes=args.reset_episodes,
                                             seed=args.seed, progress=progress)
    return report, from_reset


def synthesize_then_rollout(problem: Problem, system: System, sampler: Sampler,
                            overapprox: OverApproximator, args: argparse.Namespace,
                            folder: OutputFolder, *, mode: str, max_nodes: int | None = None,
                            budgets: list[int] | None = None,
                            env_kwargs: JSONObject | None = None, **save_meta: JSON) -> Run:
    """Abstract, synthesize, save the controller (in `folder`'s staging area), and validate it
    in closed loop (actions held for the problem's period): from the winning set (the target
    counts as reached when the environment's info says so under the problem's
    `reached_info`, see `controllers.validate`) and from the environment's resets."""
    watch = Stopwatch()
    config = run_config(args)
    if args.resume is not None:
        check_resume(args, config)
    if args.max_memory is not None:
        problem.mgr.set_max_memory(args.max_memory)
    plan = plan_checkpoints(args, folder, config)
    comps, result = abstract_and_solve(problem, system, sampler, overapprox, args, folder, plan,
                                       watch, mode=mode, max_nodes=max_nodes, budgets=budgets)
    env_kwargs = problem.env_kwargs if env_kwargs is None else env_kwargs
    meta = controller_meta(problem, result, env_kwargs, **save_meta)
    stop_if_partial(result, args, folder, plan, meta)
    controller = result.controller
    if controller is None:
        raise SynthesisError(f"the game gave no controller ({result.reason})")
    save_controller(folder.path("controller.redax"), controller,
                    abstraction=next(iter(comps.values())).meta, **meta)
    env = make_env(problem.env_id, env_kwargs, problem.period)
    policy = policy_for(controller, env, problem.action_of, problem.idle, problem.cost)
    report, from_reset = roll_out(problem, result, policy, env, args, watch)
    return Run(problem, comps, result, report, watch, folder.final("controller.redax"),
               from_reset)
