"""`redax lander` (the default design): synthesize the lander's cascade, save it, fly it.

The inner attitude loop and the outer descent loop (`redax.models.lander_cascade`) are synthesized
in one manager and saved as one `controller.redax`; the file is loaded back with
`controllers.load_policy` and flown frame by frame in `redax/LunarLander-v0`, from the
environment's own resets and from random winning states. Writes `summary.json`,
`controller.redax`, `landings.png` (flights from resets over the ground and the pad),
`attitude.png` (theta against the tubes), `trace.png` (the outer game) and `landing.gif` (the
first flight from a reset).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping

import numpy as np

from controllers import plot_landings, validate_from_reset
from controllers.cascade_policy import CascadePolicy
from controllers.closed_loop import make_env
from controllers.gym_tasks import StatesInTurn
from controllers.load import load_policy
from controllers.validate import ValidationReport
from envs import LunarLanderEnv
from redax.core.bdd import Manager
from redax.core.types import JSONObject
from redax.export.plot import plot_trace
from redax.models.lander_cascade import (
    CONTACT_HEIGHT,
    DESCENT_BITS,
    LanderCascade,
    cascade_manager,
    synthesize_lander_cascade,
)
from redax.pipeline.cascade_file import save_cascade
from redax_cli.exits import EXIT_INTERRUPTED, stop
from redax_cli.jsondata import section
from redax_cli.outdir import OutputFolder
from redax_cli.summary import closed_loop_summary, from_reset_summary

ENV_ID = "redax/LunarLander-v0"
GUARANTEE = ("sound with respect to the identified free-flight model "
             "(redax.models.lander_model) and the inner loop's abstraction, under the assumptions "
             "listed: from every winning start the cascade touches down inside the landing box")
ASSUMPTIONS = [
    "in flight the environment follows the identified model (pymunk agrees to ~1e-14 per "
    "frame, cross-checked on 10^6 random frames in the tests)",
    "the environment starts with the attitude in the reset box theta, omega in [-0.1, 0.1]",
    f"a foot touches the ground only at a frame with py <= {CONTACT_HEIGHT} (normalized)",
    "from a first contact with |px| <= 0.109, |vx| <= 0.125, vy >= -0.4375 and the attitude "
    "within |theta|, |omega| <= 0.25, the environment lands with the engines off (measured, "
    "not proved)",
    "the policy flies the inner loop's least-|side power| rule, and cuts the engines from the "
    "first frame whose observation departs from free flight (the frame after contact)",
]


def run_cascade(args: argparse.Namespace, folder: OutputFolder) -> dict[str, object]:
    """Synthesize, save, load back and fly the cascade into `folder`; the summary (the caller
    writes it)."""
    progress = not args.no_progress
    mgr = cascade_manager()
    cascade = synthesize_lander_cascade(mgr=mgr, steps=args.steps, progress=progress)
    game = cascade.game
    env_kwargs: JSONObject = {"engine_noise": args.engine_noise}
    meta: JSONObject = {"model": "lunar_lander", "env_id": ENV_ID, "env_kwargs": env_kwargs,
                        "guarantee": GUARANTEE, "assumptions": list(ASSUMPTIONS),
                        "game_steps": game.steps, "fixed_point": game.fixed_point}
    path = folder.path("controller.redax")
    controller = game.controller
    if controller is None:
        stop(folder, EXIT_INTERRUPTED, f"the outer game stopped without a controller "
             f"({game.reason})", [], None)
    save_cascade(path, controller, cascade.inner, **meta)
    if game.interrupted:
        stop(folder, EXIT_INTERRUPTED, f"interrupted: the outer game is partial ({game.steps} "
             "complete iterations; the saved cascade is sound on its winning set)",
             [folder.final("controller.redax")], None)
    policy = load_policy(path)
    assert isinstance(policy, CascadePolicy)  # a cascade file loads as one
    env = make_env(ENV_ID, env_kwargs)
    from_reset = validate_from_reset(env, policy, episodes=args.reset_episodes, seed=args.seed,
                                     progress=progress) if args.reset_episodes else None
    lander = env.unwrapped
    if not isinstance(lander, LunarLanderEnv):  # ENV_ID names one
        raise TypeError(f"{ENV_ID} made a {type(lander).__name__}")
    starts = policy.winning_starts(args.episodes, args.seed, within=lander.region)
    from_winning = None
    if len(starts):
        env_w = make_env(ENV_ID, {**env_kwargs, "initial_state": StatesInTurn(starts)})
        from_winning = validate_from_reset(env_w, policy, episodes=len(starts), seed=args.seed,
                                           progress=progress)
    summary = cascade_summary(cascade, from_reset, from_winning, mgr)
    flights = from_reset or from_winning
    if not args.no_figures and flights is not None:
        figures(folder, cascade, policy, flights, args.seed)
    return summary


def cascade_summary(cascade: LanderCascade, from_reset: ValidationReport | None,
                    from_winning: ValidationReport | None, mgr: Manager
                    ) -> dict[str, object]:
    """The summary of a cascade run (the keys every summary has, plus the two loops; the
    tubes and boxes as tuples, which `write_summary` writes as lists)."""
    game, problem, inner = cascade.game, cascade.problem, cascade.inner
    sec = cascade.seconds
    trace = game.trace
    return {
        "system": "lunar_lander", "design": "cascade", "sound": True, "engine": mgr.backend,
        "guarantee": GUARANTEE, "assumptions": ASSUMPTIONS,
        "states_total": problem.states_total, "target_states": problem.target().count(),
        "winning_states": trace[-1].states if trace else 0,
        "game_steps": game.steps, "fixed_point": game.fixed_point,
        "bdd_nodes": game.winning.nodes, "max_nodes": max((r.nodes for r in trace), default=0),
        "dynamics_nodes": int(sum(c.nodes for c in cascade.components.values())),
        "abstraction_seconds": sec["inner"] + sec["abstraction"],
        "abstraction_cpu_seconds": sec["inner_cpu"] + sec["abstraction_cpu"],
        "synthesis_seconds": sec["synthesis"], "synthesis_cpu_seconds": sec["synthesis_cpu"],
        "inner": {
            "references": {k: v["theta"] for k, v in inner.references.items()},
            "tubes": inner.references, "start_box": inner.initial,
            "switch_frames": {f"{s}->{t}": st.frames for (s, t), st in inner.steps.items()},
            "seconds": sec["inner"], "cpu_seconds": sec["inner_cpu"],
        },
        "outer": {"bits": dict(DESCENT_BITS), "period_frames": inner.period,
                  "seconds": sec["abstraction"] + sec["synthesis"],
                  "cells_won_per_level": game.controller.level_counts()
                  if game.controller is not None else []},
        "closed_loop": closed_loop_summary(from_winning) if from_winning is not None else {
            "episodes": 0, "successes": 0, "success_rate": 0.0, "failure_reasons": {}},
        "from_reset": from_reset_summary(from_reset),
        "trace": [{"step": r.step, "states": r.states, "nodes": r.nodes, "seconds": r.seconds}
                  for r in trace],
    }


def figures(folder: OutputFolder, cascade: LanderCascade, policy: CascadePolicy,
            report: ValidationReport, seed: int) -> None:
    """Landings over the ground and the pad, theta against the tubes, the outer game's trace,
    and a GIF of the first flight."""
    from redax_cli.rollout import write_gif

    plot_landings(report, path=folder.path("landings.png"),
                  title="lunar lander cascade: flights from env.reset()")
    plot_attitude(report, cascade, folder.path("attitude.png"))
    trace = cascade.game.trace
    plot_trace([r.states for r in trace], [r.nodes for r in trace],
               path=folder.path("trace.png"), title="lunar lander: the outer descent game")
    write_gif(folder.path("landing.gif"), {"env_id": ENV_ID, "env_kwargs": {}}, policy,
              [{"seed": seed}], 1000, 25)


def plot_attitude(report: ValidationReport, cascade: LanderCascade, path: str,
                  episodes: int = 20) -> None:
    """Theta over the frames of the first flights, with each reference's tube shaded."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    for name, tube in cascade.inner.references.items():
        ax.axhspan(*tube["theta"], color="tab:green", alpha=0.3)
        ax.text(0, float(np.mean(tube["theta"])), f" r = {name}", va="center", fontsize=8)
    for traj in report.trajectories[:episodes]:
        ax.plot(np.arange(len(traj)), traj[:, 4], lw=0.7, color="black", alpha=0.6)
    ax.set_xlabel("frame (1/50 s)")
    ax.set_ylabel("theta (rad)")
    ax.set_title(f"attitude of {min(episodes, len(report.trajectories))} flights; tubes "
                 f"|theta - r| <= 1/128 shaded, outer step {cascade.inner.period} frames")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def print_cascade(summary: Mapping[str, object], files: list[str]) -> None:
    """The one-screen text summary of a cascade run."""
    inner, fr = section(summary["inner"]), summary["from_reset"]
    cl = section(summary["closed_loop"])
    lines = [
        "system               lunar_lander (cascade: inner attitude, outer descent)",
        f"guarantee            {summary['guarantee']}",
        f"inner loop           references {inner['references']}, switch frames "
        f"{inner['switch_frames']}, {inner['cpu_seconds']:.1f} s CPU",
        f"outer game           {summary['game_steps']} steps "
        f"({'fixed point' if summary['fixed_point'] else 'step cap'}), at most "
        f"{summary['max_nodes']:,} nodes, {summary['winning_states']:,} winning states",
        f"abstraction          {summary['abstraction_seconds']:.1f} s "
        f"({summary['abstraction_cpu_seconds']:.1f} s CPU)",
        f"synthesis            {summary['synthesis_seconds']:.1f} s "
        f"({summary['synthesis_cpu_seconds']:.1f} s CPU, {summary['engine']})",
        f"from winning states  {cl['successes']}/{cl['episodes']} landed",
    ]
    if fr:
        fr = section(fr)
        lines.append(f"from env.reset()     {fr['successes']}/{fr['episodes']} landed, "
                     f"{fr['winning_starts']} started in the winning set; {fr['reasons']}")
    lines.append("files                " + ", ".join(files))
    print("\n".join(lines))
