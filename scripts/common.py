"""What the synthesize-then-rollout programs share: timing, summaries, figures, exit codes."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from flags import not_a_folder, out_folder, real, whole
from outdir import OutputFolder

from controllers import ControllerPolicy, HoldAction, validate, validate_from_reset
from redax.bdd import is_memory_error
from redax.checkpoint import Checkpoint, checkpoint_config
from redax.errors import PersistError
from redax.overapprox import SoundBox
from redax.parallel import KINDS, open_executor
from redax.persist import remove_stale_temporaries, save_controller
from redax.pipeline import abstract_problem, synthesize
from redax.problem import Problem

EXIT_MEMORY = 4
"""Exit code of a run stopped by the CUDD memory cap (--max-memory)."""
EXIT_INTERRUPTED = 130
"""Exit code of a run stopped by Ctrl-C (SIGINT)."""
CHECKPOINT_SHARE = 0.05
"""At most this fraction of a run's time goes into periodic checkpoint saves."""
RUN_ONLY = frozenset({
    "out", "episodes", "executor", "scheduler", "workers", "checkpoint", "checkpoint_every",
    "checkpoint_seconds", "resume", "max_memory", "no_progress", "no_figures",
    "require_success", "engine_noise", "steps", "reset_episodes"})
"""Flags that do not change a run's result (a resume may change them)."""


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
    parser.add_argument("--out", default=default_out, type=out_folder,
                        help="output folder for summary.json, the controller and the figures; "
                             "one run at a time owns it (default: {default_out})"
                             .replace("{default_out}", default_out))
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the samplers, the over-approximator and the initial "
                             "states; the same seed prints the same numbers (default: 0)")
    parser.add_argument("--episodes", type=whole(1), default=200,
                        help="closed-loop episodes from random winning states (default: 200)")
    parser.add_argument("--reset-episodes", type=whole(0), default=200,
                        help="closed-loop episodes from the environment's own reset(seed=i) "
                             "distribution, i = seed, seed + 1, ...; 0 skips them "
                             "(default: 200)")
    parser.add_argument("--steps", type=whole(0), default=None,
                        help="cap on game iterations (default: run to the fixed point)")
    parser.add_argument("--executor", default="auto", choices=list(KINDS),
                        help="where sampling runs: in-process for small jobs and a process pool "
                             "for large ones (auto), forced, or on a Dask / Ray cluster "
                             "(pip install 'redax[dask]' / 'redax[ray]') (default: auto)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler (tcp://host:8786) or Ray address; without it "
                             "dask / ray start local workers (default: none)")
    parser.add_argument("--workers", type=whole(1), default=None,
                        help="local workers of process / thread / dask / ray (default: cores)")
    parser.add_argument("--chunk-size", type=whole(1), default=None,
                        help="simulated boxes per sampling task (each task's random numbers "
                             "are seeded by its index, so a result depends on this, never on "
                             "the executor) (default: 512 when simulating, 16384 for interval "
                             "enclosures)")
    parser.add_argument("--checkpoint", default=None, metavar="FILE", type=not_a_folder,
                        help="save the game (winning set, controller so far, trace) to FILE and "
                             "the finished sampling tasks to FILE.samples.npz while the run "
                             f"goes, spending at most {CHECKPOINT_SHARE:.0%}% of its time on "
                             "saving, and when it is interrupted (a finished run's result is "
                             "in --out) (default: none)")
    parser.add_argument("--checkpoint-every", type=whole(1), default=1, metavar="K",
                        help="save the game checkpoint every K iterations (default: 1)")
    parser.add_argument("--checkpoint-seconds", type=real(0.0), default=None, metavar="T",
                        help="also save it every T seconds (default: none)")
    parser.add_argument("--resume", default=None, metavar="FILE",
                        help="continue the game saved in FILE (and reuse FILE.samples.npz), "
                             "saving to it unless --checkpoint is given; the run's flags must "
                             "be those FILE was saved with, and the result equals an "
                             "uninterrupted run (default: none)")
    parser.add_argument("--max-memory", type=whole(1), default=None, metavar="BYTES",
                        help="cap CUDD's memory; past it the program stops cleanly with exit code "
                             f"{EXIT_MEMORY}, saving the last sound result (default: no cap)")
    parser.add_argument("--coarsen-memory", type=real(0.0, 1.0, open_low=True), default=None,
                        metavar="FRACTION",
                        help="with --pre coarsening and --max-memory: also coarsen whenever CUDD "
                             "uses more than FRACTION of the cap (default: node budget only)")
    parser.add_argument("--no-progress", action="store_true",
                        help="hide the tqdm progress bars")
    parser.add_argument("--no-figures", action="store_true",
                        help="skip the PNG figures (faster)")


def run_config(args: argparse.Namespace) -> dict[str, Any]:
    """The flags that determine a run's result (recorded in its checkpoints), as JSON data."""
    return _plain({k: v for k, v in sorted(vars(args).items()) if k not in RUN_ONLY})


def check_resume(args: argparse.Namespace, config: dict[str, Any]) -> None:
    """Refuse `--resume FILE` when FILE was saved by a run with other flags, naming them."""
    saved = checkpoint_config(args.resume)
    diff = [k for k in config if k in saved and saved[k] != config[k]]
    if diff:
        was = ", ".join(f"{_flag(k, saved[k])}" for k in diff)
        now = ", ".join(f"{_flag(k, config[k])}" for k in diff)
        raise PersistError(f"--resume {args.resume!r} was saved by a run with {was}, not {now}: "
                           "resume with the flags it was saved with, or start afresh without "
                           "--resume")


def _flag(key: str, value: Any) -> str:
    name = "--" + key.replace("_", "-")
    if isinstance(value, bool):
        return name if value else f"no {name}"
    return f"{name} {value}"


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


def synthesize_then_rollout(problem: Problem, system: Any, sampler: Any, overapprox: Any,
                            args: argparse.Namespace, folder: OutputFolder, *, mode: str,
                            max_nodes: int | None = None, budgets: list[int] | None = None,
                            env_kwargs: dict[str, Any] | None = None, **save_meta: Any) -> Run:
    """Abstract, synthesize, save the controller (in `folder`'s staging area), and validate it
    in closed loop (each stage timed; actions held for the problem's period): from the winning
    set (the target counts as reached when the environment's info says so under the problem's
    `reached_info`, see `controllers.validate`) and from the environment's resets. A hit of the
    memory cap or an interrupt publishes the partial result and exits (`EXIT_MEMORY`, 130)."""
    watch = Stopwatch()
    progress = not args.no_progress
    config = run_config(args)
    if args.resume is not None:
        check_resume(args, config)
    if args.max_memory is not None:
        problem.mgr.set_max_memory(args.max_memory)
    asked = args.checkpoint or args.resume
    game_file = folder.final("checkpoint.redax") if asked is None else asked
    samples_file = asked + ".samples.npz" if asked else None
    samples_ck = samples_file and Checkpoint(
        _staged(folder, samples_file, keep=True), every=args.checkpoint_every,
        seconds=args.checkpoint_seconds, share=CHECKPOINT_SHARE, final=False)
    checkpoint = None if asked is None and args.max_memory is None else Checkpoint(
        _staged(folder, game_file, keep=False),
        every=args.checkpoint_every if asked else None,
        seconds=args.checkpoint_seconds, share=CHECKPOINT_SHARE, final=False, config=config)
    try:
        with watch.time("abstraction"), open_executor(
                args.executor, scheduler=args.scheduler, workers=args.workers) as executor:
            comps = abstract_problem(problem, system, sampler, overapprox, executor=executor,
                                     seed=args.seed, progress=progress,
                                     chunk_size=args.chunk_size or (
                                         16384 if isinstance(overapprox, SoundBox) else 512),
                                     checkpoint=samples_ck)
        with watch.time("synthesis"):
            result = synthesize(problem, comps, mode=mode, steps=args.steps,
                                max_nodes=max_nodes, budgets=budgets, progress=progress,
                                checkpoint=checkpoint, resume=args.resume,
                                memory_fraction=args.coarsen_memory)
    except (KeyboardInterrupt, Exception) as exc:
        # numpy's MemoryError ("Unable to allocate ...") is no hit of CUDD's cap: run_main
        memory = is_memory_error(exc) and not str(exc).startswith("Unable to allocate")
        if not (memory or isinstance(exc, KeyboardInterrupt)):
            raise
        saved = [samples_file] if samples_ck and os.path.exists(samples_ck.path) else []
        reuse = f"--checkpoint {asked} (it reuses the finished sampling tasks)" if saved else None
        if memory:
            stop(folder, EXIT_MEMORY, memory_message(args, str(exc)) + " Nothing sound was "
                 "complete yet (the cap was hit before the game).", saved, reuse)
        stop(folder, EXIT_INTERRUPTED, "interrupted before the game began: the result is "
             "partial, nothing sound is complete yet.", saved, reuse)
    env_kwargs = problem.env_kwargs if env_kwargs is None else env_kwargs
    meta = dict(system=problem.name, env_id=problem.env_id, env_kwargs=env_kwargs,
                game_steps=result.steps, period=problem.period, idle=problem.idle,
                reached_info=problem.reached_info, **save_meta)
    path = folder.path("controller.redax")
    if result.interrupted and result.reason and (
            "memory" in result.reason or "KeyboardInterrupt" in result.reason):
        saved = [game_file] if checkpoint and os.path.exists(checkpoint.path) else []
        if result.controller is not None:
            save_controller(path, result.controller, partial=True, **meta)
            saved.append(folder.final("controller.redax"))
        won = f"{result.trace[-1].states if result.trace else 0:,} winning states"
        if "memory" in result.reason:
            stop(folder, EXIT_MEMORY, memory_message(args, f"{result.reason} after "
                 f"{result.steps} complete iterations ({won})."), saved,
                 f"--resume {game_file}" if saved and saved[0] == game_file else None)
        stop(folder, EXIT_INTERRUPTED, f"interrupted: the result is partial ({result.steps} "
             f"complete game iterations, {won}; the controller is sound on them).", saved,
             f"--resume {game_file}" if saved and saved[0] == game_file else None)
    save_controller(path, result.controller, abstraction=next(iter(comps.values())).meta,
                    **meta)
    env = gymnasium.make(problem.env_id, **env_kwargs)
    if problem.period > 1:
        env = HoldAction(env, problem.period)
    fallback = problem.action_of(problem.idle) if problem.idle else None
    policy = ControllerPolicy(result.controller, action_map=problem.action_of,
                              action_space=env.action_space, choice=cheapest(problem.cost),
                              on_outside="fallback" if fallback is not None else "raise",
                              fallback_action=fallback)
    with watch.time("rollout"):
        report = validate(env, policy, episodes=args.episodes,
                          max_steps=None if fallback is not None else result.steps + 1,
                          seed=args.seed, winning=result.controller, progress=progress,
                          reached=reached_by(problem.reached_info))
    from_reset = None
    if args.reset_episodes > 0:
        with watch.time("rollout_from_reset"):
            from_reset = validate_from_reset(env, policy, episodes=args.reset_episodes,
                                             seed=args.seed, progress=progress)
    return Run(problem, comps, result, report, watch, folder.final("controller.redax"),
               from_reset)


def reached_by(key: str | None) -> Callable[[dict[str, Any]], bool] | None:
    """`validate`'s `reached`: the environment's step info holds `key` true (None: no key)."""
    if key is None:
        return None
    return lambda info: bool(info.get(key))


def cheapest(cost: Callable[[dict[str, Any]], float] | None) -> Any:
    """A policy `choice` picking the allowed input of least `cost` ("first" without one)."""
    if cost is None:
        return "first"

    def choose(obs: np.ndarray, candidates: list[dict[str, Any]]) -> int:
        return min(range(len(candidates)), key=lambda k: cost(candidates[k]))

    return choose


def memory_message(args: argparse.Namespace, what: str) -> str:
    """What hitting the CUDD memory cap means, with dd's message."""
    what = what.replace("pointer.", "pointer").rstrip(".")  # dd's message ends in '.'
    return (f"FAILED: the BDD memory cap --max-memory {args.max_memory} bytes was exceeded: "
            f"{what}. Raise --max-memory, coarsen (--pre coarsening), or use fewer bits.")


def stop(folder: OutputFolder, code: int, message: str, saved: list[str],
         resume: str | None) -> None:
    """Publish what the run has (a partial result: no summary.json), say what and where it is
    on stderr, and exit with `code`."""
    folder.publish()
    lines = [message]
    lines.append(f"The partial result is saved in {', '.join(saved)}." if saved
                 else "Nothing was saved.")
    if resume:
        lines.append(f"Continue with {resume}.")
    print("\n".join(lines), file=sys.stderr)
    raise SystemExit(code)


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


def write_summary(folder: OutputFolder, summary: dict[str, Any]) -> str:
    """Write `summary.json` into `folder` (numpy values become plain JSON); returns where it
    lies once published."""
    with open(folder.path("summary.json"), "w") as fh:
        json.dump(_plain(summary), fh, indent=2, sort_keys=True)
    return folder.final("summary.json")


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
    gives 130, an allocation numpy cannot make `EXIT_MEMORY`; anything else is a bug and keeps
    its traceback."""
    from envs import EnvInputError
    from redax.errors import RedaxError

    try:
        return main()
    except (RedaxError, EnvInputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: the result is partial, and none of it was written to --out",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError as exc:  # numpy: CUDD's cap is handled where it can be hit
        print(f"error: out of memory: {exc} Use fewer bits (or a smaller grid).",
              file=sys.stderr)
        return EXIT_MEMORY
