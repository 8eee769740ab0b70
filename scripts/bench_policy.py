"""Decisions per second of the continuous policy refined from the Dubins reach controller.

Usage: ``python scripts/bench_policy.py [--bits 7] [--n 20000] [--out results.json]``.
Synthesizes the paper's Dubins controller (sound abstraction, `bits` per state), builds
`ControllerPolicy` with the dense tables and with BDD lookups (cached per cell), and times:
single observations through `policy(obs)`, `decide(obs)` and SB3's `predict(obs)` (each a
Python call per observation, observations drawn from the winning set), and batches of 1024.
The BDD path is timed after one pass over the same observations (the cache is warm).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import envs
from controllers import ControllerPolicy, sample_winning
from redax.abstraction.samplers import Exhaustive
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, synthesize


def per_second(fn, items) -> float:
    """Calls of `fn` per second over `items` (one call each)."""
    start = time.perf_counter()
    for it in items:
        fn(it)
    return len(items) / (time.perf_counter() - start)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bits", type=int, default=7)
    ap.add_argument("--n", type=int, default=20_000, help="single observations per measurement")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    t0 = time.perf_counter()
    problem = dubins_problem(bits=args.bits)
    comps = abstract_problem(problem, envs.DubinsSimulator(), Exhaustive(), dubins_sound(),
                             executor="serial")
    controller = synthesize(problem, comps).controller
    t_synth = time.perf_counter() - t0
    obs = sample_winning(controller, args.n, rng=0)
    rows = []
    for mode, max_cells in (("dense", 4_000_000), ("bdd", 0)):
        t0 = time.perf_counter()
        policy = ControllerPolicy(controller, action_map=problem.action_of, max_cells=max_cells)
        build = time.perf_counter() - t0
        items = obs if mode == "dense" else obs[: min(len(obs), 5000)]
        if mode == "bdd":
            warm = per_second(policy, items)
            rows.append((mode, "policy(obs), cold cache", warm, build))
        rows.append((mode, "policy(obs)", per_second(policy, items), build))
        rows.append((mode, "decide(obs)", per_second(policy.decide, items), build))
        rows.append((mode, "predict(obs)", per_second(policy.predict, items), build))
        batches = [items[i:i + 1024] for i in range(0, len(items) - 1023, 1024)]
        start = time.perf_counter()
        for b in batches:
            policy(b)
        rows.append((mode, "policy(batch of 1024), rows/s",
                     len(batches) * 1024 / (time.perf_counter() - start), build))

    print(f"Dubins controller, {args.bits} bits per state, grid {controller.shape}, "
          f"{len(controller.levels)} levels; abstraction + synthesis {t_synth:.1f} s")
    print(f"{'lookup':<7} {'call':<32} {'decisions/s':>14} {'table build s':>14}")
    for mode, call, rate, build in rows:
        print(f"{mode:<7} {call:<32} {rate:>14,.0f} {build:>14.2f}")
    if args.out:
        args.out.write_text(json.dumps({
            "machine": platform.platform(), "bits": args.bits, "synthesis_seconds": t_synth,
            "results": [{"lookup": m, "call": c, "per_second": r, "build_seconds": b}
                        for m, c, r, b in rows]}, indent=2))


if __name__ == "__main__":
    main()
