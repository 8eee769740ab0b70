"""What the classic-control programs (pendulum.py, mountain_car.py) share: a `GymTask` declares
the grid, the dynamics and the objective with `redax.pipeline.system`; `run_task` synthesizes,
saves the controller, and flies it on the unmodified Gymnasium environment from `reset(seed=i)`."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import gymnasium
import numpy as np

from controllers import (
    ControllerPolicy,
    HoldAction,
    ValidationReport,
    validate,
    validate_from_reset,
)
from controllers.gym_simulator import GymSimulator
from controllers.gym_tasks import SetStateOnReset
from controllers.validate import Success
from redax.abstraction.overapprox import Empirical
from redax.abstraction.parallel import KINDS
from redax.core.interval import Interval
from redax.core.types import JSONObject
from redax.errors import SynthesisError
from redax.pipeline.system import (
    BlackBox,
    Component,
    Control,
    Enclosure,
    Objective,
    Solution,
    State,
    synthesize_controller,
)
from redax.synthesis.controller import MemorylessController
from redax.synthesis.controller_files import save_controller
from redax_cli.exits import stop
from redax_cli.flags import real, whole
from redax_cli.jsondata import section
from redax_cli.outdir import OutputFolder
from redax_cli.summary import closed_loop_summary, from_reset_summary


@dataclass
class GymTask:
    """One Gymnasium task: its declarations (`redax.pipeline.system`), the model's interval function
    (`box`), how observations give states (`obs_to_state`), how controls give actions
    (`action`), the controls outside the winning set (`idle`), its success rule, a figure;
    optionally its `components` (default: one interface of every state), the environment
    state of a controller state point (`to_env_state`, default: the point itself) and more
    metadata for the controller file (`controller_meta`, e.g. an action table)."""

    env_id: str
    states: list[State]
    controls: list[Control]
    objective: Objective
    box: Callable[[Interval, np.ndarray], Interval]
    obs_to_state: Callable[[np.ndarray], np.ndarray]
    action: Callable[[Mapping[str, float]], np.ndarray]
    idle: dict[str, float]
    success: Success
    period: int = 1
    measurement: float = 1e-6
    figure: Callable[[OutputFolder, Solution, ValidationReport], None] | None = None
    extra: JSONObject = field(default_factory=dict)
    components: list[Component] | None = None
    to_env_state: Callable[[np.ndarray], np.ndarray] | None = None
    controller_meta: JSONObject = field(default_factory=dict)


def task_parser(doc: str, out: str, bits: int, period: int) -> argparse.ArgumentParser:
    """The parser of a classic-control program: its grid and period (defaults `bits` and
    `period`), then the flags every such program takes (`--out` defaults to `out`); a program
    adds its own flags to it."""
    p = argparse.ArgumentParser(description=doc,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bits", type=whole(2, 14), default=bits,
                   help=f"bits per state: a (2^bits)^2 grid (default: {bits})")
    p.add_argument("--period", type=whole(1, 20), default=period,
                   help=f"environment steps per controller step (default: {period})")
    p.add_argument("--out", default=out, help=f"output folder (default: {out})")
    p.add_argument("--overapprox", choices=["sound", "empirical"], default="sound",
                   help="sound: the interval function of the environment's own update rule; "
                        "empirical: sample the Gymnasium environment itself as a black box "
                        "(slow: about 10 us per environment step) (default: sound)")
    p.add_argument("--episodes", type=whole(1), default=100,
                   help="closed-loop runs from random winning states (default: 100)")
    p.add_argument("--reset-episodes", type=whole(1), default=500,
                   help="closed-loop runs from env.reset(seed=i), i = seed, seed + 1, ... "
                        "(default: 500)")
    p.add_argument("--seed", type=int, default=0, help="first reset seed (default: 0)")
    p.add_argument("--executor", choices=list(KINDS), default="auto",
                   help="where sampling runs (default: auto)")
    p.add_argument("--margin", type=real(0.0), default=1e-3,
                   help="inflation of empirical boxes (default: 0.001)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    return p


def task_main(p: argparse.ArgumentParser, make_task: Callable[[argparse.Namespace], GymTask],
              argv: list[str] | None) -> int:
    """Parse `argv`, synthesize and roll out `make_task(args)`; exit code 3 when no episode
    from the environment's resets succeeded."""
    args = p.parse_args(argv)
    summary = run_task(make_task(args), args)
    return 0 if section(summary["from_reset"])["successes"] else 3


def dynamics_of(task: GymTask, args: argparse.Namespace) -> Enclosure | BlackBox:
    """The sound enclosure of the model, or the environment sampled as a black box."""
    if args.overapprox == "sound":
        return Enclosure(task.box, measurement=task.measurement)
    states = [s.cover()[0] for s in task.states]
    sim = GymSimulator(task.env_id, [s.name for s in task.states],
                       [(c.lb, c.ub) for c in states], [c.name for c in task.controls],
                       [(min(c.values), max(c.values)) for c in task.controls],
                       [s.periodic for s in task.states])
    return BlackBox(sim, Empirical(k=4, axes=2, margin=args.margin))


def run_task(task: GymTask, args: argparse.Namespace) -> JSONObject:
    """Synthesize, save, fly from resets; writes summary.json (and figures) into `args.out`."""
    with OutputFolder(args.out) as folder:
        sol = synthesize_controller(task.states, task.controls, dynamics_of(task, args),
                                    task.objective, components=task.components,
                                    period=task.period, name=task.env_id,
                                    executor=args.executor, progress=not args.no_progress,
                                    env_id=task.env_id, idle=task.idle, action_of=task.action)
        save_controller(folder.path("controller.redax"), _controller(task, sol), system=task.env_id,
                        env_id=task.env_id, period=task.period, idle=task.idle,
                        sound=sol.sound, game_steps=sol.game.steps, **task.controller_meta)
        empty = sol.why_empty()
        if empty is not None:
            stop(folder, 2, f"FAILED: {empty}", [folder.final("controller.redax")], None)
        env = held(task, gymnasium.make(task.env_id))
        policy = policy_of(task, sol, env)
        report = validate_from_reset(env, policy, episodes=args.reset_episodes, seed=args.seed,
                                     obs_to_state=lambda o: task.obs_to_state(o[None])[0],
                                     success=task.success, progress=not args.no_progress)
        from_winning = validate(held(task, SetStateOnReset(gymnasium.make(task.env_id),
                                                           to_state=task.to_env_state)),
                                policy, episodes=args.episodes, seed=args.seed,
                                winning=sol.controller, success=task.success,
                                progress=not args.no_progress)
        summary = summary_of(task, sol, report, from_winning)
        with open(folder.path("summary.json"), "w") as fh:
            json.dump(summary, fh, indent=2, sort_keys=True)
        if not args.no_figures and task.figure is not None:
            task.figure(folder, sol, report)
        files = folder.publish()
    print(json.dumps({k: summary[k] for k in ("env_id", "sound", "winning_states",
                                              "states_total", "seconds", "closed_loop",
                                              "from_reset")},
                     indent=1))
    print("files", ", ".join(files))
    return summary


def held(task: GymTask, env: gymnasium.Env) -> gymnasium.Env:
    """`env` with each action held for the task's period."""
    return HoldAction(env, task.period) if task.period > 1 else env


def policy_of(task: GymTask, sol: Solution, env: gymnasium.Env) -> ControllerPolicy:
    """The controller as a policy for `env`: observations to states, controls to actions in
    its action space (integers for a `Discrete` one), the idle controls outside the winning
    set."""
    return ControllerPolicy(
        _controller(task, sol), obs_map=task.obs_to_state, action_map=task.action,
        action_space=env.action_space, on_outside="fallback",
        fallback_action=task.action(task.idle))


def _controller(task: GymTask, sol: Solution) -> MemorylessController:
    if sol.controller is None:
        raise SynthesisError(f"the game on {task.env_id} gave no controller ({sol.game.reason})")
    return sol.controller


def summary_of(task: GymTask, sol: Solution, report: ValidationReport,
               from_winning: ValidationReport) -> JSONObject:
    """The summary: the task, the abstraction, the games, the seconds, the runs from random
    winning states (`closed_loop`) and from reset (`from_reset`)."""
    prob = sol.problem
    return {
        "env_id": task.env_id,
        "sound": sol.sound,
        "abstraction": "interval function of the environment's update rule (sound)"
        if sol.sound else "black-box samples of the environment (empirical)",
        "grid": {s.name: prob.states[s.name].ncells(prob.bits[s.name]) for s in task.states},
        "controls": {c.name: list(c.values) for c in task.controls},
        "period": task.period,
        "states_total": prob.states_total,
        "winning_states": sol.game.winning.count(),
        "game_steps": sol.game.steps,
        "fixed_point": sol.game.fixed_point,
        **({"invariant_states": sol.stay.winning.count(), "safety_steps": sol.stay.steps}
           if sol.stay is not None else {}),
        "seconds": {k: round(v, 3) for k, v in sol.seconds.items()},
        "engine": sol.problem.mgr.backend,
        "variable_order": sol.problem.mgr.order_record(),
        "closed_loop": closed_loop_summary(from_winning),
        "from_reset": from_reset_summary(report),
        **task.extra,
    }
