"""Synthesize a landing controller for the pymunk lunar lander, then fly it in redax/LunarLander-v0.

--design cascade (the default): an inner attitude loop (one frame per step) under an outer
descent loop (19 frames per step), both synthesized on sound interval enclosures of the
identified free-flight model, saved as one controller.redax, loaded back with
controllers.load_policy and flown frame by frame from env.reset(seed=i) and from random winning
states (redax_cli.lander_cascade). Writes summary.json, controller.redax, landings.png,
attitude.png, trace.png and landing.gif.

--design monolithic: the paper's one 6-D game on a --preset grid. Abstract the free flight over
a period of frames into six interfaces with heterogeneous bits (F_px, F_py, F_vx, F_vy,
F_theta, F_omega) -- by default every input cell through the SOUND interval enclosure of the
identified free-flight model, or, with --overapprox empirical, by sampling the real pymunk
simulator (bounding boxes of simulated points, inflated: EMPIRICAL) -- run the reach game for a
touchdown on the pad (redax.models.lander), save the controller, and fly the policy in closed loop,
holding each action for the period. Writes summary.json, controller.redax, winning_set.png,
trajectories.png, landings.png, trace.png.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping

from controllers import plot_landings, plot_validation
from envs import LanderSimulator, paper_to_action
from redax.abstraction.build import System
from redax.abstraction.overapprox import OverApproximator
from redax.abstraction.samplers import Exhaustive, ShiftedGrids
from redax.errors import SynthesisError
from redax.export.plot import plot_slices, plot_trace
from redax.models.lander import (
    LANDER_PRESETS,
    lander_empirical,
    lander_model,
    lander_problem,
    lander_sound,
)
from redax.pipeline.problem import Problem
from redax.pipeline.stages import node_schedule
from redax_cli.exits import exit_code
from redax_cli.flags import real, whole
from redax_cli.lander_cascade import print_cascade, run_cascade
from redax_cli.options import add_common_flags
from redax_cli.outdir import OutputFolder
from redax_cli.run import Run, synthesize_then_rollout
from redax_cli.summary import print_summary, summary_of, write_summary

MONOLITHIC_ONLY = ("preset", "period", "overapprox", "sampler", "k", "relative_margin", "pre",
                   "min_nodes", "max_nodes", "executor", "scheduler", "workers", "chunk_size",
                   "checkpoint", "checkpoint_every", "checkpoint_seconds", "resume",
                   "coarsen_memory", "max_memory")
"""The flags of the one-game design, which a cascade run refuses rather than ignores."""


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    presets = "; ".join(f"{k}: {v.purpose}" for k, v in LANDER_PRESETS.items())
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--design", choices=["cascade", "monolithic"], default="cascade",
                   help="cascade: an inner attitude loop every frame under an outer descent "
                        "loop every 19 frames, landing from the environment's own resets; "
                        "monolithic: one 6-D game on a --preset grid, the paper's table "
                        "(default: cascade)")
    p.add_argument("--preset", choices=list(LANDER_PRESETS), default="small",
                   help=f"--design monolithic: the grid and its objective ({presets}) "
                        "(default: small)")
    p.add_argument("--period", type=whole(1), default=None,
                   help="frames per controller step (zero-order hold) (default: the preset's)")
    p.add_argument("--overapprox", choices=["sound", "empirical"], default="sound",
                   help="interval enclosure of the identified model, or bounding boxes of "
                        "simulated pymunk points (default: sound)")
    p.add_argument("--sampler", choices=["shifted", "exhaustive"], default=None,
                   help="every input cell, or two coarse shifted grids (the paper's) "
                        "(default: exhaustive when sound, shifted when empirical)")
    p.add_argument("--k", type=whole(0), default=4,
                   help="empirical: random interior points per box besides corners and centre "
                        "(default: 4)")
    p.add_argument("--relative-margin", type=real(0.0), default=0.05,
                   help="empirical: inflate each box by this fraction of its width "
                        "(default: 0.05)")
    p.add_argument("--pre", choices=["decomposed", "coarsening"], default=None,
                   help="decomposed predecessor, or decomposed with greedy coarsening under a "
                        "node budget (default: coarsening where the preset has a budget)")
    p.add_argument("--min-nodes", type=whole(1), default=None,
                   help="first node budget of the coarsening schedule (default: the preset's "
                        "budget, 10^5 for paper)")
    p.add_argument("--max-nodes", type=whole(1), default=None,
                   help="last node budget of the coarsening schedule (default: the preset's)")
    p.add_argument("--engine-noise", type=real(0.0), default=0.0,
                   help="engine dispersion in the closed-loop environment, as a robustness "
                        "check (default: 0, as abstracted)")
    p.add_argument("--require-success", type=real(0.0, 1.0), default=None,
                   help="exit non-zero when the closed-loop success rate is below this")
    add_common_flags(p, default_out="out/lunar_lander")
    args = p.parse_args(argv)
    if args.design == "cascade":
        given = [f"--{k.replace('_', '-')}" for k in MONOLITHIC_ONLY
                 if getattr(args, k) != p.get_default(k)]
        if given:
            verb = "applies" if len(given) == 1 else "apply"
            p.error(f"{', '.join(given)} {verb} to --design monolithic only (the cascade "
                    "samples its interval enclosures in-process and runs its games to the end)")
    preset = LANDER_PRESETS[args.preset]
    if args.sampler is None:
        args.sampler = "exhaustive" if args.overapprox == "sound" else "shifted"
    if args.max_nodes is None:
        args.max_nodes = preset.max_nodes or 1_000_000
    if args.min_nodes is None:
        args.min_nodes = min(100_000, args.max_nodes)
    if args.pre is None:
        args.pre = "coarsening" if preset.max_nodes else "decomposed"
    if args.steps is None:
        args.steps = preset.steps
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    with OutputFolder(args.out) as folder:
        return run_into(args, folder)


def run_into(args: argparse.Namespace, folder: OutputFolder) -> int:
    """Synthesize, validate and write the results into `folder`; the exit code."""
    summary: Mapping[str, object]
    if args.design == "cascade":
        summary = run_cascade(args, folder)
        write_summary(folder, summary)
        print_cascade(summary, folder.publish())
        return exit_code(summary, args.require_success)
    problem = lander_problem(paper_to_action, args.preset, args.period)
    sampler = ShiftedGrids() if args.sampler == "shifted" else Exhaustive()
    system: System
    overapprox: OverApproximator
    if args.overapprox == "sound":
        system, overapprox = lander_model(), lander_sound()
    else:
        system, overapprox = LanderSimulator(), lander_empirical(args.k, args.relative_margin)
    budgets = node_schedule(args.min_nodes, args.max_nodes, 11) \
        if args.pre == "coarsening" else None
    env_kwargs = {**problem.env_kwargs, "engine_noise": args.engine_noise}
    run = synthesize_then_rollout(problem, system, sampler, overapprox, args, folder,
                                  mode=args.pre, budgets=budgets, env_kwargs=env_kwargs,
                                  preset=args.preset)
    comps = run.components
    summary = summary_of(
        run, preset=args.preset, predecessor=args.pre, engine_noise=args.engine_noise,
        objective=LANDER_PRESETS[args.preset].purpose,
        abstraction={"sampler": args.sampler, "overapprox": repr(overapprox),
                     "soundness": "sound with respect to the identified free-flight model"
                     if args.overapprox == "sound" else "empirical (sampled pymunk simulator)",
                     "bits": dict(problem.bits),
                     "samples": {k: c.meta.get("samples") for k, c in comps.items()},
                     "simulated_points": {k: c.meta.get("simulated_points")
                                          for k, c in comps.items()}})
    write_summary(folder, summary)
    if not args.no_figures:
        figures(folder, problem, run)
    print_summary(summary, folder.publish())
    return exit_code(summary, args.require_success)


def figures(folder: OutputFolder, problem: Problem, run: Run) -> None:
    """Winning-set slices, trajectories from the winning set and from resets, the game trace."""
    names = ("winning_set.png", "trajectories.png", "landings.png", "trace.png")
    paths = [folder.path(n) for n in names]
    result = run.result
    plot_slices(result.winning, "px", "py", "vy", [-0.3, -0.1, 0.0],
                target=problem.target(), path=paths[0],
                fixed={"vx": 0.0, "theta": 0.0, "omega": 0.0})
    if result.controller is None:  # synthesize_then_rollout refuses such a result
        raise SynthesisError(f"the game gave no controller ({result.reason})")
    plot_validation(run.report, result.controller, "px", "py", path=paths[1])
    if run.from_reset is not None:
        plot_landings(run.from_reset, path=paths[2],
                      title=f"lunar lander ({run.problem.name}): flights from env.reset()")
    plot_trace([r.states for r in result.trace], [r.nodes for r in result.trace],
               path=paths[3], title="lunar lander landing game")

