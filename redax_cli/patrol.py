"""Dubins patrol: visit region A and region B, on either side of an obstacle, forever (Büchi).

The automaton `patrol(["A", "B"], avoid="O")` waits for A, then for B, enters `lap` (accepting)
and waits for A again; touching O traps it in `crash`. The product game is the Büchi game
νZ. μY. (lap ∩ cpre(Z)) ∪ cpre(Y) over the decomposed Dubins interfaces and the automaton's
interface. The controller with memory is run on redax/Dubins-v0 (no target) from random winning
starts; every episode must complete --laps laps and never touch the obstacle.

Writes to --out: summary.json (closed_loop: episodes, min_laps, obstacle_hits), controller.redax,
patrol.png (trajectories over the regions; one run coloured by automaton state), trace.png.
"""

from __future__ import annotations

import argparse
import sys

from redax.synthesis.automaton import patrol
from redax_cli.objectives import (
    add_flags,
    figures,
    obstacle_hits,
    summary_of,
    synthesize_then_rollout,
    visits_in_order,
)
from redax_cli.outdir import OutputFolder
from redax_cli.summary import write_summary

REGIONS = {"A": ((-1.7, -1.0), (-0.5, 0.5)), "B": ((1.0, 1.7), (-0.5, 0.5))}
OBSTACLES = {"O": ((-0.5, 0.5), (-0.5, 0.5))}


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_flags(p, default_out="out/dubins_patrol", max_steps=400)
    p.add_argument("--laps", type=int, default=10,
                   help="laps every episode must complete; exit code 3 otherwise (default: 10)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    with OutputFolder(args.out) as folder:
        return run_into(args, folder)


def run_into(args: argparse.Namespace, folder: OutputFolder) -> int:
    """Synthesize, run and write the results into `folder`; the exit code."""
    run = synthesize_then_rollout(args, folder, patrol(["A", "B"], avoid="O"), REGIONS, OBSTACLES)
    rep = run.report
    boxes = [REGIONS["A"], REGIONS["B"]]
    laps = [visits_in_order(t, boxes) for t in rep.trajectories]
    closed = {"episodes": rep.episodes, "min_laps": min(laps, default=0),
              "mean_laps": sum(laps) / max(len(laps), 1), "automaton_min_laps": rep.min_visits,
              "obstacle_hits": obstacle_hits(run), "steps_per_episode": args.max_steps}
    summary = summary_of(run, closed)
    write_summary(folder, summary)
    if not args.no_figures:
        figures(run, f"patrol: {rep.episodes} runs, at least {closed['min_laps']} laps "
                     f"each, {closed['obstacle_hits']} obstacle hits", "patrol")
    print(f"winning states {summary['winning_states']:,} of {summary['states_total']:,} "
          f"(product {summary['product_winning_states']:,}), "
          f"{summary['game_steps']} outer iterations, "
          f"synthesis {summary['synthesis_seconds']:.1f} s\n"
          f"closed loop: {rep.episodes} episodes, min laps {closed['min_laps']}, "
          f"obstacle hits {closed['obstacle_hits']}\nfiles {', '.join(folder.publish())}")
    ok = closed["min_laps"] >= args.laps and closed["obstacle_hits"] == 0
    if not ok:
        print(f"FAILED: fewer than {args.laps} laps in some episode, or an obstacle hit",
              file=sys.stderr)
    return 0 if ok else 3

