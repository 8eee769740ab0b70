"""What the synthesize-then-rollout programs share: timing, summaries, figures, exit codes."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from controllers import ControllerPolicy, HoldAction, validate, validate_from_reset
from redax.bdd import is_memory_error
from redax.checkpoint import Checkpoint
from redax.overapprox import SoundBox
from redax.parallel import KINDS, open_executor
from redax.persist import save_controller
from redax.pipeline import abstract_problem, synthesize
from redax.problem import Problem

EXIT_MEMORY = 4
"""Exit code of a run stopped by the CUDD memory cap (--max-memory)."""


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
    components: dict[str, Any]
    result: Any
    report: Any
    watch: Stopwatch
    controller_path: str
    from_reset: Any = None



def add_common_flags(parser: argparse.ArgumentParser, default_out: str) -> None:
    """Flags every program takes."""
    parser.add_argument("--out", default=default_out,
                        help="output folder for summary.json, the controller and the figures "
                             f"(default: {default_out})")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the samplers, the over-approximator and the initial "
                             "states; the same seed prints the same numbers (default: 0)")
    parser.add_argument("--episodes", type=int, default=200,
                        help="closed-loop episodes from random winning states (default: 200)")
    parser.add_argument("--reset-episodes", type=int, default=200,
                        help="closed-loop episodes from the environment's own reset(seed=i) "
                             "distribution, i = seed, seed + 1, ...; 0 skips them "
                             "(default: 200)")
    parser.add_argument("--steps", type=int, default=None,
                        help="cap on game iterations (default: run to the fixed point)")
    parser.add_argument("--executor", default="auto", choices=list(KINDS),
                        help="where sampling runs: in-process for small jobs and a process pool "
                             "for large ones (auto), forced, or on a Dask / Ray cluster "
                             "(pip install 'redax[dask]' / 'redax[ray]') (default: auto)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler (tcp://host:8786) or Ray address; without it "
                             "dask / ray start local workers (default: none)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local workers of process / thread / dask / ray (default: cores)")
    parser.add_argument("--chunk-size", type=int, default=None,
                        help="simulated boxes per sampling task (each task's random numbers "
                             "are seeded by its index, so a result depends on this, never on "
                             "the executor) (default: 512 when simulating, 16384 for interval "
                             "enclosures)")
    parser.add_argument("--checkpoint", default=None, metavar="FILE",
                        help="save the game (winning set, controller so far, trace) to FILE and "
                             "the finished sampling tasks to FILE.samples.npz (default: none)")
    parser.add_argument("--checkpoint-every", type=int, default=1, metavar="K",
                        help="save the game checkpoint every K iterations (default: 1)")
    parser.add_argument("--checkpoint-seconds", type=float, default=None, metavar="T",
                        help="also save it every T seconds (default: none)")
    parser.add_argument("--resume", default=None, metavar="FILE",
                        help="continue the game saved in FILE (and reuse FILE.samples.npz), "
                             "saving to it unless --checkpoint is given; the result equals an "
                             "uninterrupted run (default: none)")
    parser.add_argument("--max-memory", type=int, default=None, metavar="BYTES",
                        help="cap CUDD's memory; past it the program stops cleanly with exit code "
                             f"{EXIT_MEMORY}, saving the last sound result (default: no cap)")
    parser.add_argument("--coarsen-memory", type=float, default=None, metavar="FRACTION",
                        help="with --pre coarsening and --max-memory: also coarsen whenever CUDD "
                             "uses more than FRACTION of the cap (default: node budget only)")
    parser.add_argument("--no-progress", action="store_true",
                        help="hide the tqdm progress bars")
    parser.add_argument("--no-figures", action="store_true",
                        help="skip the PNG figures (faster)")


def synthesize_then_rollout(problem: Problem, system: Any, sampler: Any, overapprox: Any,
                            args: argparse.Namespace, *, mode: str,
                            max_nodes: int | None = None, budgets: list[int] | None = None,
                            env_kwargs: dict[str, Any] | None = None,
                            reached: Callable[[dict[str, Any]], bool] | None = None,
                            **save_meta: Any) -> Run:
    """Abstract, synthesize, save the controller, and validate it in closed loop (each stage
    timed; actions held for the problem's period): from the winning set (`reached(info)`: the
    environment says the target was reached, see `controllers.validate`) and from resets."""
    watch = Stopwatch()
    progress = not args.no_progress
    if args.max_memory is not None:
        problem.mgr.set_max_memory(args.max_memory)
    game_file = args.checkpoint or args.resume
    if game_file is None and args.max_memory is not None:
        game_file = os.path.join(args.out, "checkpoint.redax")
    samples_file = game_file + ".samples.npz" if game_file else None
    checkpoint = None if game_file is None else Checkpoint(
        game_file, every=args.checkpoint_every if args.checkpoint or args.resume else None,
        seconds=args.checkpoint_seconds)
    try:
        with watch.time("abstraction"), open_executor(
                args.executor, scheduler=args.scheduler, workers=args.workers) as executor:
            comps = abstract_problem(problem, system, sampler, overapprox, executor=executor,
                                     seed=args.seed, progress=progress,
                                     chunk_size=args.chunk_size or (
                                         16384 if isinstance(overapprox, SoundBox) else 512),
                                     checkpoint=samples_file)
        with watch.time("synthesis"):
            result = synthesize(problem, comps, mode=mode, steps=args.steps,
                                max_nodes=max_nodes, budgets=budgets, progress=progress,
                                checkpoint=checkpoint, resume=args.resume,
                                memory_fraction=args.coarsen_memory)
    except Exception as exc:
        if not is_memory_error(exc):
            raise
        saved = samples_file if samples_file and os.path.exists(samples_file) else None
        memory_failure(args, f"{exc}", saved and f"{saved} (the finished sampling tasks; "
                       f"--checkpoint {game_file} reuses them)")
    env_kwargs = problem.env_kwargs if env_kwargs is None else env_kwargs
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "controller.redax")
    if result.interrupted and "memory" in (result.reason or ""):
        saved = [game_file]
        if result.controller is not None:
            save_controller(path, result.controller, system=problem.name, env_id=problem.env_id,
                            env_kwargs=env_kwargs, game_steps=result.steps, partial=True,
                            period=problem.period, **save_meta)
            saved.append(path)
        memory_failure(args, f"{result.reason} after {result.steps} complete iterations "
                       f"({result.trace[-1].states if result.trace else 0:,} winning states)",
                       f"{', '.join(saved)}; continue with --resume {game_file}")
    save_controller(path, result.controller, system=problem.name, env_id=problem.env_id,
                    env_kwargs=env_kwargs, abstraction=next(iter(comps.values())).meta,
                    game_steps=result.steps, period=problem.period, idle=problem.idle,
                    **save_meta)
    env = gymnasium.make(problem.env_id, **env_kwargs)
    if problem.period > 1:
        env = HoldAction(env, problem.period)
    fallback = problem.action_of(problem.idle) if problem.idle else None
    policy = ControllerPolicy(result.controller, action_map=problem.action_of,
                              action_space=env.action_space,
                              on_outside="fallback" if fallback is not None else "raise",
                              fallback_action=fallback)
    with watch.time("rollout"):
        report = validate(env, policy, episodes=args.episodes,
                          max_steps=None if fallback is not None else result.steps + 1,
                          seed=args.seed, winning=result.controller, progress=progress,
                          reached=reached)
    from_reset = None
    if args.reset_episodes > 0:
        with watch.time("rollout_from_reset"):
            from_reset = validate_from_reset(env, policy, episodes=args.reset_episodes,
                                             seed=args.seed, progress=progress)
    return Run(problem, comps, result, report, watch, path, from_reset)


def memory_failure(args: argparse.Namespace, what: str, saved: str | None) -> None:
    """Explain a hit of the CUDD memory cap on stderr and exit with `EXIT_MEMORY`."""
    lines = [f"FAILED: the BDD memory cap --max-memory {args.max_memory} bytes was exceeded: "
             f"{what.replace('pointer.', 'pointer').rstrip('.')}.",  # dd's message ends in '.'
             f"The last sound result is saved in {saved}." if saved
             else "Nothing sound was complete yet (the cap was hit before the game).",
             "Raise --max-memory, coarsen (--pre coarsening), or use fewer bits."]
    print("\n".join(lines), file=sys.stderr)
    raise SystemExit(EXIT_MEMORY)


def summary_of(run: Run, **extra: Any) -> dict[str, Any]:
    """The keys every `summary.json` has, plus `extra`."""
    problem, result, comps = run.problem, run.result, run.components
    target_states = problem.target().count()
    meta = next(iter(comps.values())).meta
    return {
        "system": problem.name,
        "states_total": problem.states_total,
        "target_states": target_states,
        "winning_states": result.trace[-1].states if result.trace else target_states,
        "game_steps": result.steps,
        "fixed_point": result.fixed_point,
        "abstraction_seconds": run.watch.seconds["abstraction"],
        "synthesis_seconds": run.watch.seconds["synthesis"],
        "rollout_seconds": run.watch.seconds["rollout"],
        "bdd_nodes": result.winning.nodes,
        "dynamics_nodes": int(sum(c.nodes for c in comps.values())),
        "sound": bool(meta.get("sound", False)),
        "period": problem.period,
        "closed_loop": closed_loop_summary(run.report),
        "from_reset": from_reset_summary(run.from_reset),
        "trace": [{"step": r.step, "states": r.states, "nodes": r.nodes, "seconds": r.seconds,
                   "coarsened": r.coarsened} for r in result.trace],
        **extra,
    }


def write_summary(out: str, summary: dict[str, Any]) -> str:
    """Write `summary.json` in `out` (numpy values become plain JSON)."""
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "summary.json")
    with open(path, "w") as fh:
        json.dump(_plain(summary), fh, indent=2, sort_keys=True)
    return path


def _plain(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def print_summary(summary: dict[str, Any], files: list[str]) -> None:
    """The one-screen text summary."""
    cl = summary["closed_loop"]
    lines = [
        f"system               {summary['system']}",
        f"abstraction          {summary['abstraction']['sampler']} / "
        f"{summary['abstraction']['overapprox']} ({'sound' if summary['sound'] else 'EMPIRICAL'})",
        f"states in grid       {summary['states_total']:,}",
        f"target states        {summary['target_states']:,}",
        f"winning states       {summary['winning_states']:,}",
        f"game steps           {summary['game_steps']} "
        f"({'fixed point' if summary['fixed_point'] else 'step cap / interrupted'})",
        f"BDD nodes            {summary['bdd_nodes']:,} (winning set), "
        f"{summary['dynamics_nodes']:,} (dynamics)",
        f"abstraction          {summary['abstraction_seconds']:.2f} s",
        f"synthesis            {summary['synthesis_seconds']:.2f} s",
        f"closed loop          {cl['successes']}/{cl['episodes']} reached the target "
        f"(success rate {cl['success_rate']:.3f}, mean {cl['mean_steps'] or 0:.1f} steps)",
    ]
    if cl.get("failure_reasons"):
        lines.append(f"failures             {cl['failure_reasons']}")
    fr = summary.get("from_reset")
    if fr:
        lines.append(f"from env.reset()     {fr['successes']}/{fr['episodes']} succeeded "
                     f"(success rate {fr['success_rate']:.3f}), {fr['winning_starts']} started "
                     f"in the winning set; {fr['reasons']}")
    lines.append("files                " + ", ".join(files))
    print("\n".join(lines))


def closed_loop_summary(report: Any) -> dict[str, Any]:
    """The closed-loop part of `summary.json` from a `ValidationReport`."""
    reasons: dict[str, int] = {}
    for f in report.failures:
        reasons[f.reason] = reasons.get(f.reason, 0) + 1
    mean = report.mean_steps_to_target
    return {
        "episodes": report.episodes,
        "successes": report.successes,
        "success_rate": report.success_rate,
        "mean_steps": None if np.isnan(mean) else mean,
        "max_steps": max(report.steps_to_target) if report.steps_to_target else None,
        "all_met_spec": report.all_met_spec,
        "failure_reasons": reasons,
    }


def from_reset_summary(report: Any) -> dict[str, Any] | None:
    """The `from_reset` part of `summary.json`: runs from the environment's own reset
    distribution, how many started in the winning set, and every termination reason."""
    if report is None:
        return None
    reasons: dict[str, int] = {}
    for r in report.reasons:
        reasons[str(r)] = reasons.get(str(r), 0) + 1
    winning = np.asarray(report.started_winning, dtype=bool)
    failed = {f.episode for f in report.failures}
    ok = np.array([k not in failed for k in range(report.episodes)])
    return {
        "episodes": report.episodes,
        "winning_starts": int(winning.sum()),
        "successes": report.successes,
        "success_rate": report.success_rate,
        "success_rate_from_winning_starts": float(ok[winning].mean()) if winning.any() else None,
        "reasons": reasons,
    }


def exit_code(summary: dict[str, Any], require_success: float | None) -> int:
    """Non-zero when nothing was won or the closed loop fell short of `require_success`."""
    if summary["winning_states"] <= summary["target_states"]:
        print("FAILED: the winning set is no larger than the target", file=sys.stderr)
        return 2
    rate = summary["closed_loop"]["success_rate"]
    if require_success is not None and rate < require_success:
        print(f"FAILED: closed-loop success rate {rate:.3f} < required {require_success}",
              file=sys.stderr)
        return 3
    return 0


def run_main(main: Callable[[], int]) -> int:
    """Run a program's `main`: a redax or environment error (a corrupt file, a point outside
    a space, a bad flag value) is printed as one clear line with exit code 1, an interrupt
    before any result exists gives 130; anything else is a bug and keeps its traceback."""
    from envs import EnvInputError
    from redax.errors import RedaxError

    try:
        return main()
    except (RedaxError, EnvInputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
