"""Reproduce the paper's Dubins tables on this machine.

1. Decomposition table (section 6): the reach-game runtime with the monolithic predecessor
   (F = comp(F_x, F_y, F_theta)), the three partially decomposed ones ((F_ytheta, F_x),
   (F_xtheta, F_y), (F_xy, F_theta)) and the fully decomposed one, plus the time to build each
   composition; every variant uses the same 15 000 random samples of width 4% at 7 bits.
2. Random-samples figure (section 5): the winning-set size in the 128^3 grid against the number
   of random samples (500 ... 32 000), with the exhaustive traversal's size as the upper line.

Writes decomposition.md, decomposition.json, random_samples.json and random_samples.png to --out.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from envs import DubinsSimulator
from redax import compose
from redax.abstraction.samplers import Exhaustive, RandomBoxes
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, synthesize
from redax.synthesis.games import ReachGame
from redax.synthesis.predecessors import ControlPre, DecompCPre

VARIANTS = [
    ("F (monolithic)", [("F_x", "F_y", "F_theta")]),
    ("F_ytheta, F_x (partially decomposed)", [("F_y", "F_theta"), ("F_x",)]),
    ("F_xtheta, F_y (partially decomposed)", [("F_x", "F_theta"), ("F_y",)]),
    ("F_xy, F_theta (partially decomposed)", [("F_x", "F_y"), ("F_theta",)]),
    ("F_x, F_y, F_theta (fully decomposed)", [("F_x",), ("F_y",), ("F_theta",)]),
]


def decomposition_table(bits: int, samples: int, seed: int, repeat: int) -> list[dict]:
    """Time each predecessor variant's reach game on the same samples.

    Every run gets a fresh manager (and so a cold CUDD cache): rerunning a game in the same
    manager would mostly replay CUDD's computed table.
    """
    rows = []
    for label, groups in VARIANTS:
        times, cpu, compose_s = [], [], None
        for _ in range(repeat):
            problem = dubins_problem(bits)
            comps = abstract_problem(problem, DubinsSimulator(),
                                     RandomBoxes(samples, 0.04, seed), dubins_sound(),
                                     executor="serial", seed=seed)
            target = problem.target()
            t0 = time.perf_counter()
            parts = [compose(*(comps[n] for n in g)) if len(g) > 1 else comps[g[0]]
                     for g in groups]
            if any(len(g) > 1 for g in groups):
                compose_s = min(compose_s or 1e9, time.perf_counter() - t0)
            if len(parts) == 1:
                pre = ControlPre(parts[0], problem.state_pairs, list(problem.controls))
            else:
                pre = DecompCPre(parts, problem.state_pairs, list(problem.controls))
            t0, c0 = time.perf_counter(), time.process_time()
            result = ReachGame(pre, target).run(progress=False)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        rows.append({"decomposition": label, "compose_seconds": compose_s,
                     "reach_game_seconds": min(times), "reach_game_cpu_seconds": min(cpu),
                     "steps": result.steps, "winning_states": result.trace[-1].states})
        print(f"{label:42s} compose {_fmt(compose_s):>8s}  reach game {min(times):8.3f} s "
              f"(CPU {min(cpu):.3f} s, {result.steps} steps, {result.trace[-1].states} states)",
              flush=True)
    return rows


def random_samples_curve(bits: int, counts: list[int], seed: int) -> dict:
    """Winning-set size against the number of random samples, and the exhaustive size."""
    sim = DubinsSimulator()
    out: dict = {"samples": [], "winning_states": []}
    for n in counts:
        problem = dubins_problem(bits)
        comps = abstract_problem(problem, sim, RandomBoxes(n, 0.04, seed), dubins_sound(),
                                 executor="serial", seed=seed)
        res = synthesize(problem, comps)
        out["samples"].append(n)
        out["winning_states"].append(res.trace[-1].states)
        print(f"{n:6d} random samples: {res.trace[-1].states} winning states", flush=True)
    problem = dubins_problem(bits)
    comps = abstract_problem(problem, sim, Exhaustive(), dubins_sound(), executor="serial")
    out["exhaustive"] = synthesize(problem, comps).trace[-1].states
    out["target"] = problem.target().count()
    print(f"exhaustive traversal: {out['exhaustive']} winning states; target {out['target']}")
    return out


def _fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3f} s"


def write_outputs(out: str, rows: list[dict], curve: dict, machine: str) -> None:
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "decomposition.json"), "w") as fh:
        json.dump({"machine": machine, "rows": rows}, fh, indent=2)
    lines = ["| Decomposition | Compose runtime (s) | Reach game runtime (s) "
             "| Reach game CPU (s) |", "|---|---|---|---|"]
    for r in rows:
        c = "n/a" if r["compose_seconds"] is None else f"{r['compose_seconds']:.3f}"
        lines.append(f"| {r['decomposition']} | {c} | {r['reach_game_seconds']:.3f} | "
                     f"{r['reach_game_cpu_seconds']:.3f} |")
    with open(os.path.join(out, "decomposition.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.join(out, "random_samples.json"), "w") as fh:
        json.dump(curve, fh, indent=2)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogx(curve["samples"], curve["winning_states"], "s-", color="tab:blue",
                label="random samples")
    ax.axhline(curve["exhaustive"], color="tab:gray", ls="--", label="exhaustive traversal")
    ax.axhline(curve["target"], color="tab:green", ls=":", label="target")
    ax.set_xlabel("# random samples")
    ax.set_ylabel("# reach basin states in 128^3 grid")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "random_samples.png"), dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bits", type=int, default=7, help="bits per state (default: 7)")
    p.add_argument("--samples", type=int, default=15000,
                   help="random samples for the decomposition table (default: 15000)")
    p.add_argument("--counts", type=int, nargs="+",
                   default=[500, 1000, 2000, 4000, 8000, 16000, 32000],
                   help="sample counts of the random-samples figure")
    p.add_argument("--repeat", type=int, default=3,
                   help="runs per variant; the fastest is reported (default: 3)")
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default: 0)")
    p.add_argument("--skip-monolithic", action="store_true",
                   help="leave out the monolithic variant (the slowest)")
    p.add_argument("--out", default="out/bench_paper", help="output folder")
    args = p.parse_args(argv)
    if args.skip_monolithic:
        VARIANTS.pop(0)
    machine = f"{os.cpu_count()} cores, Python {sys.version.split()[0]}"
    rows = decomposition_table(args.bits, args.samples, args.seed, args.repeat)
    curve = random_samples_curve(args.bits, args.counts, args.seed)
    write_outputs(args.out, rows, curve, machine)
    print(f"wrote {args.out}/decomposition.md, decomposition.json, random_samples.json, "
          "random_samples.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
