"""The BDD engines side by side on the Dubins games: dd.cudd against oxidd at 1 and 2 threads.

Each game is the paper's Dubins problem at `--bits` bits, target [1, 1.5]^2 at any heading, the
decomposed reach game, on an abstraction from `--samples` random boxes of width 4% (seed 0) or
from the exhaustive traversal. Every run makes a fresh manager on its engine, abstracts (the same
samples give the same BDDs on every engine: BDDs are canonical) and runs the game; runs of the
engines alternate (`--repeat` rounds) so that the machine's noise spreads over all of them, and
the median of each is reported, wall and CPU seconds (CPU counts every thread).

    python scripts/bench_engines.py --repeat 3 --out bench_engines.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from envs import DubinsSimulator
from redax import Manager
from redax.abstraction.samplers import Exhaustive, RandomBoxes
from redax.core.bdd import ENGINES
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, synthesize

TARGET = ((1.0, 1.5), (1.0, 1.5))


def parse_engine(text: str) -> tuple[str, int]:
    """`cudd`, `autoref`, `oxidd` or `oxidd:<threads>`."""
    name, _, threads = text.partition(":")
    if name not in ENGINES:
        raise argparse.ArgumentTypeError(f"unknown engine {name!r}; use one of {ENGINES}")
    try:
        return name, int(threads or 1)
    except ValueError:
        raise argparse.ArgumentTypeError(f"bad thread count in {text!r}") from None


def one_run(engine: tuple[str, int], game: str, bits: int, samples: int) -> dict:
    """Abstract and solve one game on a fresh manager of `engine`."""
    name, threads = engine
    problem = dubins_problem(bits, target=TARGET, mgr=Manager(name, threads=threads))
    sampler = RandomBoxes(samples, 0.04, 0) if game == "random" else Exhaustive()
    t0, c0 = time.perf_counter(), time.process_time()
    comps = abstract_problem(problem, DubinsSimulator(), sampler, dubins_sound(),
                             executor="serial", seed=0)
    t1, c1 = time.perf_counter(), time.process_time()
    res = synthesize(problem, comps)
    t2, c2 = time.perf_counter(), time.process_time()
    return {"abstraction_s": t1 - t0, "abstraction_cpu_s": c1 - c0, "game_s": t2 - t1,
            "game_cpu_s": c2 - c1, "steps": res.steps, "winning": res.trace[-1].states,
            "nodes": sum(c.nodes for c in comps.values())}


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--engines", type=parse_engine, nargs="+",
                   default=[("cudd", 1), ("oxidd", 1), ("oxidd", 2)],
                   help="engines to compare: cudd, autoref, oxidd or oxidd:<threads>")
    p.add_argument("--games", nargs="+", choices=["random", "exhaustive"],
                   default=["random", "exhaustive"])
    p.add_argument("--bits", type=int, default=7, help="bits per state (default: 7)")
    p.add_argument("--samples", type=int, default=15000, help="random boxes (default: 15000)")
    p.add_argument("--repeat", type=int, default=3, help="rounds; medians are reported")
    p.add_argument("--out", default=None, help="write every run and the medians as JSON")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    runs: list[dict] = []
    for game in args.games:
        for _ in range(args.repeat):
            for engine in args.engines:
                r = one_run(engine, game, args.bits, args.samples)
                r.update(game=game, engine=f"{engine[0]}:{engine[1]}")
                runs.append(r)
                print(json.dumps(r), file=sys.stderr, flush=True)
    rows = []
    print("| game | engine | abstraction s (CPU) | game s (CPU) | steps | winning | speed-up |")
    print("|---|---|---|---|---|---|---|")
    for game in args.games:
        base = None
        for engine in args.engines:
            key = f"{engine[0]}:{engine[1]}"
            mine = [r for r in runs if r["game"] == game and r["engine"] == key]
            med = {k: statistics.median(r[k] for r in mine)
                   for k in ("abstraction_s", "abstraction_cpu_s", "game_s", "game_cpu_s")}
            base = med["game_s"] if base is None else base
            row = {"game": game, "engine": key, **med, "steps": mine[0]["steps"],
                   "winning": mine[0]["winning"], "speedup": base / med["game_s"]}
            rows.append(row)
            print(f"| {game} | {key} | {med['abstraction_s']:.2f} ({med['abstraction_cpu_s']:.2f})"
                  f" | {med['game_s']:.2f} ({med['game_cpu_s']:.2f}) | {row['steps']} | "
                  f"{row['winning']} | {row['speedup']:.2f}x |", flush=True)
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"runs": runs, "medians": rows, "args": sys.argv[1:]}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
