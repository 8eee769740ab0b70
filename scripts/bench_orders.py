"""Benchmark: the default variable order against every order of the groups.

For each problem of `bench_problems.py`, the run with the library's default order, then every
order of its groups (all of them for at most 5 groups, else `--sample` random ones), each in a
forked process on a fresh manager of `--engine`. A run whose CPU seconds pass `--cutoff` times
the best so far is stopped (it cannot be the best) and shown as `>limit`. Prints, per problem,
the default's CPU seconds (abstraction plus synthesis), the best order's, and their ratio:

    python scripts/bench_orders.py --problems dubins_random pendulum --engine oxidd
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import random
import resource
import sys
from dataclasses import asdict

from bench_problems import PROBLEMS, Run, problem_name

from redax import Manager


def _child(conn, problem: str, engine: str, order: list[str] | None, limit: float) -> None:
    if limit:
        soft = max(1, int(limit + 1))
        resource.setrlimit(resource.RLIMIT_CPU, (soft, soft + 5))
    run = PROBLEMS[problem](Manager(engine), order)
    conn.send(asdict(run))
    conn.close()


def measure(problem: str, engine: str, order: list[str] | None, limit: float = 0.0
            ) -> Run | None:
    """One run in a forked process; None when it passed `limit` CPU seconds."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, problem, engine, order, limit))
    proc.start()
    child.close()
    try:
        out = parent.recv()
    except EOFError:
        out = None
    proc.join()
    return None if out is None else Run(**out)


def candidates(groups: list[str], sample: int, seed: int) -> list[list[str]]:
    """Every order of `groups` (at most 5), else `sample` distinct random ones."""
    if len(groups) <= 5:
        return [list(p) for p in itertools.permutations(groups)]
    rng, seen = random.Random(seed), set()
    while len(seen) < sample:
        seen.add(tuple(rng.sample(groups, len(groups))))
    return [list(p) for p in sorted(seen)]


def study(problem: str, engine: str, sample: int, cutoff: float, seed: int,
          extra: list[list[str]]) -> dict:
    """The default run, every candidate order, the best, the default's ratio to it."""
    default = measure(problem, engine, None)
    if default is None:
        raise SystemExit(f"{problem}: the default run failed")
    best = default
    rows = []
    for order in [*extra, *candidates(default.order, sample, seed)]:
        run = measure(problem, engine, order, cutoff * best.cpu)
        rows.append({"order": order, "cpu": None if run is None else run.cpu,
                     "steps": None if run is None else run.steps})
        if run is not None:
            if run.winning != default.winning:
                raise SystemExit(f"{problem}: order {order} wins {run.winning} cells, the "
                                 f"default {default.winning}")
            if run.cpu < best.cpu:
                best = run
        shown = f">{cutoff * best.cpu:.1f}" if run is None else f"{run.cpu:.2f}"
        print(f"  {problem} {' '.join(order):40s} {shown} s", file=sys.stderr, flush=True)
    return {"problem": problem, "engine": engine, "default_order": default.order,
            "default_cpu": default.cpu, "best_order": best.order, "best_cpu": best.cpu,
            "ratio": default.cpu / best.cpu, "winning": default.winning, "runs": rows}


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--problems", nargs="+", default=list(PROBLEMS), type=problem_name)
    p.add_argument("--engine", default="oxidd", choices=["oxidd", "cudd"])
    p.add_argument("--sample", type=int, default=30, help="orders tried past 5 groups")
    p.add_argument("--cutoff", type=float, default=3.0,
                   help="stop a run past this many times the best CPU seconds so far")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--order", action="append", default=[],
                   help="one more order to try, comma separated (repeatable)")
    p.add_argument("--out", default=None, help="write every run as JSON")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    extra = [o.split(",") for o in args.order]
    results = [study(name, args.engine, args.sample, args.cutoff, args.seed, extra)
               for name in args.problems]
    print(f"{'problem':20s} {'default (s)':>11s} {'best (s)':>9s} {'ratio':>6s}  best order")
    for r in results:
        print(f"{r['problem']:20s} {r['default_cpu']:11.2f} {r['best_cpu']:9.2f} "
              f"{r['ratio']:6.2f}  {' '.join(r['best_order'])}")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(results, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
