"""Benchmark: SCOTS v0.2's DC-DC boost converter (`examples/dcdc`), abstraction and safety game.

The model is `redax.models.scots_dcdc`: two states on SCOTS's grid (eta = 2 / 4000 over
[1.15, 1.55] x [5.45, 5.85], 800 x 799 cells), two switch modes, 1,278,400 (cell, mode) samples
over-approximated by the growth bound, one interface `(i_l, v_c, u) -> (i_l_next, v_c_next)`,
and the safety game of staying in the cells inside the box. Reported per engine: the medians of
`--repeat` runs of the wall and CPU seconds of each stage (sampling, merge, synthesis; the
abstraction is the first two), and the winning cells, game steps, transitions and BDD nodes.
SCOTS's own controller for this example wins 593,089 cells.

    python scripts/bench_dcdc.py --engines cudd oxidd --repeat 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

from redax.core.bdd import Manager
from redax.models.scots_dcdc import DCDC_ETA, run_dcdc

STAGES = ("sampling", "merge", "abstraction", "synthesis")


def one_run(engine: str, eta: float) -> dict:
    """One abstraction and game on a fresh manager of `engine`."""
    run = run_dcdc(Manager(engine), eta=eta)
    return {"engine": engine, "winning": run.winning, "steps": run.steps,
            "transitions": run.transitions, "nodes": run.interface.nodes,
            "blocked": run.blocked, **run.seconds}


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--engines", nargs="+", default=["cudd", "oxidd"], help="cudd, oxidd, autoref")
    p.add_argument("--repeat", type=int, default=3, help="runs per engine; medians are reported")
    p.add_argument("--eta", type=float, default=DCDC_ETA, help="grid spacing (SCOTS: 2 / 4000)")
    p.add_argument("--out", default=None, help="write every run as JSON")
    return p.parse_args(argv)


def table(runs: list[dict], engines: list[str]) -> list[str]:
    """The markdown table of the medians per engine and stage."""
    lines = ["| engine | stage | wall s | CPU s |", "|---|---|---|---|"]
    for engine in engines:
        mine = [r for r in runs if r["engine"] == engine]
        for stage in STAGES:
            wall = statistics.median(r[stage] for r in mine)
            cpu = statistics.median(r[stage + "_cpu"] for r in mine)
            lines.append(f"| {engine} | {stage} | {wall:.3f} | {cpu:.3f} |")
    lines.append("")
    lines.append("| engine | winning cells | steps | transitions | nodes | blocked samples |")
    lines.append("|---|---|---|---|---|---|")
    for engine in engines:
        r = next(r for r in runs if r["engine"] == engine)
        lines.append(f"| {engine} | {r['winning']:,} | {r['steps']} | {r['transitions']:,} | "
                     f"{r['nodes']:,} | {r['blocked']:,} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    runs = []
    for _ in range(args.repeat):
        for engine in args.engines:
            runs.append(one_run(engine, args.eta))
            print(json.dumps(runs[-1]), file=sys.stderr, flush=True)
    print("\n".join(table(runs, args.engines)))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"runs": runs, "args": sys.argv[1:]}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
