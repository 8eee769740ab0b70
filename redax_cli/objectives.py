"""What the Dubins automaton-objective programs share: flags, synthesis, closed loop, outputs.

Pipeline: declare the automaton variable first (top of the BDD order: the product's sets split
on it into small per-state parts), abstract the Dubins dynamics into F_x, F_y, F_theta, play the
automaton's game on the product with the decomposed predecessor, save the controller with memory,
and run it in closed loop on `redax/Dubins-v0` (no target: the episode ends at the border, an
obstacle or the step cap) from random winning starts. Regions are labels of the cells inside
their box; obstacles are labels of every cell meeting the closed box (widened by one cell).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

import envs
from controllers import AutomatonPolicy, AutomatonReport, plot_automaton_runs, run_automaton
from controllers.closed_loop import make_env
from redax import Manager
from redax.abstraction.samplers import Exhaustive
from redax.core.types import JSONObject
from redax.errors import SynthesisError
from redax.export.plot import plot_trace
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.problem import Problem
from redax.pipeline.stages import abstract_problem, predecessor
from redax.synthesis.automaton import Automaton
from redax.synthesis.controller_files import save_automaton_controller
from redax.synthesis.objectives import ObjectiveResult, solve
from redax.synthesis.product import Label, declare_automaton, obstacle
from redax_cli.outdir import OutputFolder
from redax_cli.run import Stopwatch

Box2 = tuple[tuple[float, float], tuple[float, float]]


def add_flags(p: argparse.ArgumentParser, default_out: str, max_steps: int) -> None:
    """Flags both programs take."""
    p.add_argument("--out", default=default_out,
                   help=f"output folder for summary.json, the controller and the figures "
                        f"(default: {default_out})")
    p.add_argument("--bits", type=int, default=7,
                   help="bits per state dimension: a (2^bits)^3 grid (default: 7)")
    p.add_argument("--episodes", type=int, default=200,
                   help="closed-loop episodes from random winning starts (default: 200)")
    p.add_argument("--max-steps", type=int, default=max_steps,
                   help=f"environment steps per episode (default: {max_steps})")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the initial states (default: 0)")
    p.add_argument("--no-progress", action="store_true", help="hide the tqdm progress bars")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")


@dataclass
class ObjectiveRun:
    """What one synthesize-then-rollout of an automaton objective produced."""

    automaton: Automaton
    regions: dict[str, Box2]
    obstacles: list[Box2]
    problem: Problem
    result: ObjectiveResult
    report: AutomatonReport
    watch: Stopwatch
    folder: OutputFolder


def synthesize_then_rollout(args: argparse.Namespace, folder: OutputFolder,
                            automaton: Automaton, regions: dict[str, Box2],
                            obstacles: dict[str, Box2]) -> ObjectiveRun:
    """Abstract, solve the automaton's game, save into `folder`'s staging area, and run the
    closed loop (each timed)."""
    watch, progress = Stopwatch(), not args.no_progress
    mgr = Manager()
    declare_automaton(mgr, automaton)
    problem = dubins_problem(args.bits, mgr=mgr)
    with watch.time("abstraction"):
        comps = abstract_problem(problem, envs.DubinsSimulator(), Exhaustive(), dubins_sound(),
                                 progress=progress)
    labels: dict[str, Label] = {n: {"px": b[0], "py": b[1]} for n, b in regions.items()}
    labels.update({n: obstacle(mgr, problem.states, {"px": b[0], "py": b[1]}, problem.bits)
                   for n, b in obstacles.items()})
    with watch.time("synthesis"):
        result = solve(predecessor(problem, comps), automaton, labels, progress=progress)
    if result.controller is None:
        raise SystemExit(f"FAILED: the game gave no controller ({result.game.reason})")
    env_kwargs: JSONObject = {"physical_actions": True, "target": None,
                              "obstacles": [[list(a), list(b)] for a, b in obstacles.values()]}
    save_automaton_controller(folder.path("controller.redax"), result.controller,
                              system="dubins", env_id=problem.env_id, env_kwargs=env_kwargs,
                              regions=regions, obstacles=obstacles,
                              game_steps=result.game.steps)
    env = make_env(problem.env_id, env_kwargs, max_episode_steps=args.max_steps + 1)
    policy = AutomatonPolicy(result.controller, action_map=problem.action_of,
                             action_space=env.action_space, max_cells=1 << 24)
    with watch.time("rollout"):
        report = run_automaton(env, policy, episodes=args.episodes, max_steps=args.max_steps,
                               seed=args.seed, progress=progress)
    return ObjectiveRun(automaton, regions, list(obstacles.values()), problem, result, report,
                        watch, folder)


def in_box(traj: np.ndarray, box: Box2) -> np.ndarray:
    """Which points of a trajectory lie in the closed (px, py) box."""
    (x0, x1), (y0, y1) = box
    return (traj[:, 0] >= x0) & (traj[:, 0] <= x1) & (traj[:, 1] >= y0) & (traj[:, 1] <= y1)


def visits_in_order(traj: np.ndarray, boxes: Sequence[Box2]) -> int:
    """How many times the trajectory visits the boxes in order, one after the other (measured
    on the boxes themselves, independently of the cells of the labels)."""
    k, done = 0, 0
    for inside in np.stack([in_box(traj, b) for b in boxes], axis=1):
        if inside[k]:
            k += 1
            if k == len(boxes):
                k, done = 0, done + 1
    return done


def obstacle_hits(run: ObjectiveRun) -> int:
    """Runs with a point in a closed obstacle box, or ended by the environment's obstacle."""
    hits = 0
    for traj, reason in zip(run.report.trajectories, run.report.reasons, strict=True):
        touched = any(in_box(traj, b).any() for b in run.obstacles)
        hits += bool(touched or reason == "obstacle")
    return hits


def summary_of(run: ObjectiveRun, closed_loop: Mapping[str, object]) -> dict[str, object]:
    """The keys both `summary.json` files have (the boxes as tuples, which `write_summary`
    writes as lists)."""
    game, problem = run.result.game, run.problem
    reasons: dict[str, int] = {}
    for r in run.report.reasons:
        reasons[str(r)] = reasons.get(str(r), 0) + 1
    return {
        "system": "dubins", "objective": run.automaton.acceptance,
        "automaton": run.automaton.to_dict(),
        "regions": run.regions, "obstacles": run.obstacles,
        "states_total": problem.states_total,
        "product_states_total": problem.states_total * len(run.automaton.states),
        "winning_states": run.result.winning.count(),
        "product_winning_states": game.winning.count(),
        "game_steps": game.steps, "fixed_point": game.fixed_point, "sound": game.sound,
        "bdd_nodes": game.winning.nodes,
        "abstraction_seconds": run.watch.seconds["abstraction"],
        "synthesis_seconds": run.watch.seconds["synthesis"],
        "rollout_seconds": run.watch.seconds["rollout"],
        "closed_loop": {**closed_loop, "end_reasons": reasons},
        "trace": [{"step": r.step, "states": r.states, "nodes": r.nodes, "seconds": r.seconds}
                  for r in game.trace],
    }


def figures(run: ObjectiveRun, title: str, name: str) -> list[str]:
    """The runs over the labelled regions and the game trace (staged in the run's folder)."""
    paths = [run.folder.path(n) for n in (f"{name}.png", "trace.png")]
    controller = run.result.controller
    if controller is None:
        raise SynthesisError(f"the game gave no controller ({run.result.game.reason})")
    plot_automaton_runs(run.report, controller, run.regions, run.obstacles,
                        path=paths[0], title=title)
    trace = run.result.game.trace
    plot_trace([r.states for r in trace], [r.nodes for r in trace], path=paths[1],
               title=f"Dubins {run.automaton.acceptance} game on the product")
    return paths
