"""Dubins sequence: visit regions A, B and C in this order, never touching the obstacle (reach).

The automaton `sequence(["A", "B", "C"], avoid="O")` waits for A, then B, then C and enters the
final state `done`; touching O traps it in `crash`. The product game is the reach game to
`done` over the decomposed Dubins interfaces and the automaton's interface. The controller with
memory is run on redax/Dubins-v0 (no target) from random winning starts until the automaton is
done; every episode must get there, visit the boxes in order and never touch the obstacle.

Writes to --out: summary.json (closed_loop: episodes, completed, in_order, obstacle_hits),
controller.redax, sequence.png (trajectories over the regions; one run coloured by automaton
state), trace.png.
"""

from __future__ import annotations

import argparse
import sys

from redax.synthesis.automaton import sequence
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

REGIONS = {"A": ((-1.6, -0.8), (0.8, 1.6)), "B": ((0.8, 1.6), (0.8, 1.6)),
           "C": ((-0.4, 0.4), (-1.7, -1.0))}
OBSTACLES = {"O": ((-0.4, 0.4), (-0.4, 0.4))}


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_flags(p, default_out="out/dubins_sequence", max_steps=200)
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    with OutputFolder(args.out) as folder:
        return run_into(args, folder)


def run_into(args: argparse.Namespace, folder: OutputFolder) -> int:
    """Synthesize, run and write the results into `folder`; the exit code."""
    run = synthesize_then_rollout(args, folder, sequence(list(REGIONS), avoid="O"), REGIONS,
                                  OBSTACLES)
    rep = run.report
    in_order = sum(visits_in_order(t, list(REGIONS.values())) >= 1 for t in rep.trajectories)
    done = [s for s, r in zip(rep.steps, rep.reasons, strict=True) if r == "accepted"]
    closed = {"episodes": rep.episodes, "completed": len(done), "in_order": int(in_order),
              "obstacle_hits": obstacle_hits(run),
              "mean_steps": sum(done) / len(done) if done else None,
              "max_steps": max(done, default=None)}
    summary = summary_of(run, closed)
    write_summary(folder, summary)
    if not args.no_figures:
        figures(run, f"sequence A, B, C: {closed['in_order']}/{rep.episodes} runs in "
                     f"order, {closed['obstacle_hits']} obstacle hits", "sequence")
    print(f"winning states {summary['winning_states']:,} of {summary['states_total']:,} "
          f"(product {summary['product_winning_states']:,}), {summary['game_steps']} steps, "
          f"synthesis {summary['synthesis_seconds']:.1f} s\n"
          f"closed loop: {closed['completed']}/{rep.episodes} done, {closed['in_order']} in "
          f"order, obstacle hits {closed['obstacle_hits']}\nfiles {', '.join(folder.publish())}")
    ok = closed["completed"] == closed["in_order"] == rep.episodes and not closed["obstacle_hits"]
    if not ok:
        print("FAILED: some episode did not visit A, B, C in order or touched the obstacle",
              file=sys.stderr)
    return 0 if ok else 3

