"""Synthesize a controller for the paper's Dubins vehicle, then roll it out in redax/Dubins-v0.

Pipeline: sample the simulator into the decomposed interfaces F_x, F_y, F_theta (shared
refinement of input-output boxes), run the reach game Z_{k+1} = cpre(Z_k) | T with
cpre = ihide(u, ohide(x+, comp(F, Z))) (decomposed by default), save the controller, refine it
to a continuous policy and validate it in closed loop from random winning states.

Writes to --out: summary.json, controller.redax, winning_set.png, trajectories.png, trace.png.
"""

from __future__ import annotations

import argparse

import numpy as np

from controllers import plot_validation
from envs import DubinsSimulator
from redax.abstraction.overapprox import Empirical
from redax.abstraction.samplers import Exhaustive, RandomBoxes, ShiftedGrids
from redax.export.plot import plot_slices, plot_trace
from redax.models.dubins import dubins_problem, dubins_sound
from redax_cli.exits import exit_code
from redax_cli.flags import real, whole
from redax_cli.options import add_common_flags
from redax_cli.outdir import OutputFolder
from redax_cli.run import synthesize_then_rollout
from redax_cli.summary import print_summary, summary_of, write_summary

MAX_BITS = 20
"""(2^20)^3 = 2^60 cells: the largest Dubins grid a 64-bit flat cell index numbers."""


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bits", type=whole(1, MAX_BITS), default=7,
                   help="bits per state dimension: a (2^bits)^3 grid; at most "
                        f"{MAX_BITS}, as the closed-loop policy numbers the cells by one "
                        "64-bit integer (default: 7, the paper's)")
    p.add_argument("--sampler", choices=["exhaustive", "random", "shifted"], default="exhaustive",
                   help="exhaustive traversal of every input cell, random boxes (the paper's "
                        "experiment), or two coarse shifted grids (default: exhaustive)")
    p.add_argument("--samples", type=whole(1), default=15000,
                   help="number of random boxes per interface, with --sampler random "
                        "(default: 15000)")
    p.add_argument("--width", type=real(0.0, 1.0, open_low=True), default=0.04,
                   help="random box width as a fraction of each dimension (default: 0.04)")
    p.add_argument("--overapprox", choices=["sound", "empirical"], default="sound",
                   help="sound interval arithmetic, or empirical bounding boxes of simulated "
                        "points (default: sound)")
    p.add_argument("--margin", type=real(0.0), default=0.01,
                   help="absolute inflation of empirical boxes (default: 0.01)")
    p.add_argument("--pre", choices=["decomposed", "monolithic", "coarsening"],
                   default="decomposed",
                   help="controlled predecessor: decomposed (never composes F), monolithic "
                        "(composes F first), or decomposed with greedy coarsening of Z "
                        "(default: decomposed)")
    p.add_argument("--max-nodes", type=whole(1), default=3000,
                   help="BDD node budget of Z for --pre coarsening (default: 3000)")
    p.add_argument("--obstacle", type=real(), nargs=4, action="append", default=[],
                   metavar=("PX_LO", "PX_HI", "PY_LO", "PY_HI"),
                   help="an obstacle box to avoid (repeatable): turns the game into reach-avoid")
    p.add_argument("--require-success", type=real(0.0, 1.0), default=None,
                   help="exit non-zero when the closed-loop success rate is below this")
    add_common_flags(p, default_out="out/dubins")
    args = p.parse_args(argv)
    for a, b, c, d in args.obstacle:
        if a > b or c > d:
            p.error(f"argument --obstacle: {a} {b} {c} {d} is empty (a lower end above its "
                    "upper end)")
    return args


def make_sampler(args: argparse.Namespace):
    if args.sampler == "random":
        return RandomBoxes(args.samples, args.width, seed=args.seed)
    if args.sampler == "shifted":
        return ShiftedGrids()
    return Exhaustive()


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    with OutputFolder(args.out) as folder:
        obstacles = [((a, b), (c, d)) for a, b, c, d in args.obstacle]
        problem = dubins_problem(args.bits, obstacles=obstacles)
        overapprox = dubins_sound() if args.overapprox == "sound" else Empirical(
            k=8, margin=args.margin)
        run = synthesize_then_rollout(problem, DubinsSimulator(), make_sampler(args),
                                      overapprox, args, folder, mode=args.pre,
                                      max_nodes=args.max_nodes)
        summary = summary_of(
            run,
            abstraction={"sampler": args.sampler, "overapprox": args.overapprox,
                         "bits": args.bits,
                         "samples": {k: c.meta.get("samples") for k, c in run.components.items()}},
            predecessor=args.pre, obstacles=args.obstacle)
        write_summary(folder, summary)
        if not args.no_figures:
            figures(folder, problem, run.result, run.report)
        print_summary(summary, folder.publish())
        return exit_code(summary, args.require_success)


def figures(folder: OutputFolder, problem, result, report) -> None:
    """The winning set in theta slices, closed-loop trajectories over it, the game trace, into
    the folder's staging area."""
    paths = [folder.path(n) for n in ("winning_set.png", "trajectories.png", "trace.png")]
    thetas = [-np.pi / 2, 0.0, np.pi / 2, np.pi - 1e-9]
    plot_slices(result.winning, "px", "py", "theta", thetas, target=problem.target(),
                path=paths[0])
    plot_validation(report, result.controller, "px", "py", path=paths[1])
    plot_trace([r.states for r in result.trace], [r.nodes for r in result.trace], path=paths[2],
               title="Dubins reach game")

