"""Synthesize a controller for the pymunk lunar lander, then roll it out in redax/LunarLander-v0.

Pipeline (paper, appendix "Lunar Lander"): sample the real pymunk simulator over a 9-frame period
into six interfaces with heterogeneous bits (F_px, F_py, F_vx, F_vy, F_theta, F_omega) using two
coarse shifted grids and the EMPIRICAL over-approximator (bounding boxes of simulated corners,
centres and random points, inflated), run the reach game with the decomposed predecessor
(greedy coarsening with a node budget growing from 10^5 to 10^6 for --preset paper), save the
controller, and validate the policy in closed loop, holding each action for the period.

Default objective: reach px in [-.1, .1], py in [.05, .15], theta in [-.15, .15],
vy in [-.2, .3] (just above the pad, upright, slow) while staying in the region of interest.

Writes to --out: summary.json, controller.redax, winning_set.png, trajectories.png, trace.png.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import (  # noqa: E402
    add_common_flags,
    exit_code,
    print_summary,
    run_main,
    summary_of,
    synthesize_then_rollout,
    write_summary,
)
from flags import real, whole  # noqa: E402
from outdir import OutputFolder  # noqa: E402

import envs  # noqa: E402,F401  (registers redax/LunarLander-v0)
from controllers import plot_validation  # noqa: E402
from envs import LanderSimulator, paper_to_action  # noqa: E402
from redax.lander import LANDER_PRESETS, lander_empirical, lander_problem  # noqa: E402
from redax.pipeline import node_schedule  # noqa: E402
from redax.plot import plot_slices, plot_trace  # noqa: E402
from redax.samplers import Exhaustive, ShiftedGrids  # noqa: E402


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--preset", choices=sorted(LANDER_PRESETS), default="small",
                   help="bits per variable: 'small' (about a minute on 2 cores), 'tiny' (seconds; "
                        "a coarse grid for large targets) or "
                        "'paper' (256x256x64x64x32x16, about 137 billion states) "
                        "(default: small)")
    p.add_argument("--period", type=whole(1), default=9,
                   help="frames per controller step (zero-order hold) (default: 9)")
    p.add_argument("--sampler", choices=["shifted", "exhaustive"], default="shifted",
                   help="two coarse shifted grids (the paper's), or every input cell "
                        "(default: shifted)")
    p.add_argument("--k", type=whole(0), default=4,
                   help="random interior points per box besides corners and centre (default: 4)")
    p.add_argument("--relative-margin", type=real(0.0), default=0.05,
                   help="inflate each empirical box by this fraction of its width "
                        "(default: 0.05)")
    p.add_argument("--pre", choices=["decomposed", "coarsening"], default=None,
                   help="decomposed predecessor, or decomposed with greedy coarsening under a "
                        "node budget (default: decomposed for small, coarsening for paper)")
    p.add_argument("--min-nodes", type=whole(1), default=100_000,
                   help="first node budget of the coarsening schedule (default: 10^5)")
    p.add_argument("--max-nodes", type=whole(1), default=1_000_000,
                   help="last node budget of the coarsening schedule (default: 10^6)")
    p.add_argument("--engine-noise", type=real(0.0), default=0.0,
                   help="engine dispersion in the closed-loop environment, as a robustness "
                        "check (default: 0, as abstracted)")
    p.add_argument("--require-success", type=real(0.0, 1.0), default=None,
                   help="exit non-zero when the closed-loop success rate is below this")
    add_common_flags(p, default_out="out/lunar_lander")
    args = p.parse_args(argv)
    if args.pre is None:
        args.pre = "coarsening" if args.preset == "paper" else "decomposed"
    if args.steps is None and args.preset == "paper":
        args.steps = 25
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    with OutputFolder(args.out) as folder:
        return run_into(args, folder)


def run_into(args: argparse.Namespace, folder: OutputFolder) -> int:
    """Synthesize, validate and write the results into `folder`; the exit code."""
    problem = lander_problem(paper_to_action, args.preset, args.period)
    sampler = ShiftedGrids() if args.sampler == "shifted" else Exhaustive()
    overapprox = lander_empirical(k=args.k, relative=args.relative_margin)
    budgets = node_schedule(args.min_nodes, args.max_nodes, 11) \
        if args.pre == "coarsening" else None
    env_kwargs = {**problem.env_kwargs, "engine_noise": args.engine_noise}
    run = synthesize_then_rollout(problem, LanderSimulator(), sampler, overapprox, args, folder,
                                  mode=args.pre, budgets=budgets, env_kwargs=env_kwargs,
                                  preset=args.preset)
    comps = run.components
    summary = summary_of(
        run, preset=args.preset, predecessor=args.pre, engine_noise=args.engine_noise,
        abstraction={"sampler": args.sampler, "overapprox": repr(overapprox),
                     "bits": LANDER_PRESETS[args.preset],
                     "samples": {k: c.meta.get("samples") for k, c in comps.items()},
                     "simulated_points": {k: c.meta.get("simulated_points")
                                          for k, c in comps.items()}})
    write_summary(folder, summary)
    if not args.no_figures:
        paths = [folder.path(n) for n in ("winning_set.png", "trajectories.png", "trace.png")]
        result = run.result
        plot_slices(result.winning, "px", "py", "vy", [-0.5, 0.0, 0.25],
                    target=problem.target(), path=paths[0])
        plot_validation(run.report, result.controller, "px", "py", path=paths[1])
        plot_trace([r.states for r in result.trace], [r.nodes for r in result.trace],
                   path=paths[2], title=f"lunar lander reach game ({args.preset})")
    print_summary(summary, folder.publish())
    return exit_code(summary, args.require_success)


if __name__ == "__main__":
    sys.exit(run_main(main))
