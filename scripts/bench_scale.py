"""Benchmark: sampling on 1 and 2 local workers, per-task overhead, and where the BDDs are built.

    python scripts/bench_scale.py [--executors process dask ray] [--workers 1 2]
                                  [--chunk-size 512] [--repeat 3] [--tasks 200] [--out f.json]
                                  [--figure f.png]

Tables:
- overhead: `--tasks` tiny tasks (a 100-float array back) per executor with 2 workers; the
  wall time per task is what a task costs beyond its own work;
- lander: the six interfaces of the lunar lander `--preset small` (shifted grids, empirical
  over-approximator, pymunk, 9-frame period) sampled then built, on each executor with each
  number of workers: cold (a new simulator, so each worker first builds its pymunk worlds) and
  warm (a second run with the same simulator, whose worlds the workers keep), medians over
  `--repeat` rounds that interleave the worker counts (every run is listed too); cluster
  start-up excluded and reported apart; `speedup_*` is against the first worker count of the
  same executor; all interfaces must be equal;
- build: the BDDs of the same samples built in the parent (`build`) or by 2 workers in their own
  managers and merged by shared refinement (`redax.abstraction.distbuild`);
- capacity (before and after): the speed-up 2 processes of pure Python get right now.
The machine may be shared: `load` is the 1-minute load average before and after each row.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from envs import LanderSimulator, paper_to_action
from redax.abstraction.build import build, sample
from redax.abstraction.distbuild import build_in_workers
from redax.abstraction.parallel import LocalPool, open_executor, run_tasks
from redax.abstraction.samplers import ShiftedGrids
from redax.models.lander import lander_empirical, lander_problem


def _tiny(shared: object, k: int) -> np.ndarray:
    return np.full(100, float(k))


def _burn(n: int) -> float:
    t0, acc = time.perf_counter(), 0
    for i in range(n):
        acc += i * i
    return time.perf_counter() - t0


def capacity(n: int = 10_000_000) -> list[dict]:
    """What the machine offers now: one pure-Python job alone, then one on each of 2
    processes; `available` = 2 t1 / t2 is the best speed-up 2 workers can reach."""
    from concurrent.futures import ProcessPoolExecutor

    one = _burn(n)
    with ProcessPoolExecutor(2) as ex:
        t0 = time.perf_counter()
        list(ex.map(_burn, [n, n]))
        two = time.perf_counter() - t0
    return [{"one_job_s": one, "two_jobs_2_procs_s": two, "available": 2 * one / two,
             "load": load()}]


def load() -> float:
    return round(os.getloadavg()[0], 2)


def overhead(kinds: list[str], tasks: int) -> list[dict]:
    rows = []
    for kind in ["serial", *kinds]:
        t0 = time.perf_counter()
        with open_executor(kind, workers=2) as ex:
            start = time.perf_counter() - t0
            l0, t1 = load(), time.perf_counter()
            out = run_tasks(_tiny, [(k,) for k in range(tasks)], None, ex)
            wall = time.perf_counter() - t1
        assert len(out) == tasks and out[-1][0] == tasks - 1
        rows.append({"executor": kind, "tasks": tasks, "startup_s": start, "wall_s": wall,
                     "per_task_ms": 1000 * wall / tasks, "load": [l0, load()]})
    return rows


def lander_run(ex, chunk: int, sim, emp) -> tuple[dict, float, float]:
    """Sample and build the six lander interfaces on `ex`: their sizes and the seconds of
    sampling and of building."""
    problem = lander_problem(paper_to_action, "small", 9)
    t0 = time.perf_counter()
    samples = {n: sample(spec, sim, ShiftedGrids(), emp, executor=ex, chunk_size=chunk, seed=k)
               for k, (n, spec) in enumerate(problem.specs.items())}
    t1 = time.perf_counter()
    comps = {n: build(problem.mgr, s) for n, s in samples.items()}
    t2 = time.perf_counter()
    return {n: (c.count_nb(), c.nodes) for n, c in comps.items()}, t1 - t0, t2 - t1


def lander(kinds: list[str], workers: list[int], chunk: int, repeat: int) -> list[dict]:
    """Per executor and worker count, `repeat` rounds (worker counts interleaved, so a change
    in the machine's load hits all alike) of a cold run (a new executor and simulator: every
    worker builds its pymunk worlds) then a warm one (the same objects: the workers keep their
    worlds); the median of each is kept."""
    rows, reference = [], None
    for kind in kinds:
        runs: dict[int, list[tuple[float, float, float, float]]] = {n: [] for n in workers}
        for _ in range(repeat):
            for n in workers:
                t0 = time.perf_counter()
                with open_executor(kind, workers=n) as ex:
                    start = time.perf_counter() - t0
                    sim, emp = LanderSimulator(), lander_empirical()
                    counts, cold, build_s = lander_run(ex, chunk, sim, emp)
                    warm = lander_run(ex, chunk, sim, emp)[1]
                reference = reference or counts
                if counts != reference:
                    raise SystemExit(f"{kind} x{n} gave other interfaces than the first run")
                runs[n].append((start, cold, warm, build_s))
        med = {n: np.median(np.array(r), axis=0) for n, r in runs.items()}
        base = med[workers[0]]
        for n in workers:
            start, cold, warm, build_s = med[n]
            rows.append({"executor": kind, "workers": n, "startup_s": start,
                         "cold_sample_s": cold, "warm_sample_s": warm, "build_s": build_s,
                         "speedup_cold": base[1] / cold, "speedup_warm": base[2] / warm,
                         "cold_runs": [round(r[1], 1) for r in runs[n]],
                         "warm_runs": [round(r[2], 1) for r in runs[n]], "load": load()})
    return rows


def builds(chunk: int) -> list[dict]:
    problem = lander_problem(paper_to_action, "small", 9)
    sim, emp = LanderSimulator(), lander_empirical()
    samples = [sample(spec, sim, ShiftedGrids(), emp, executor=LocalPool(2), chunk_size=chunk,
                      seed=k) for k, spec in enumerate(problem.specs.values())]
    t0 = time.perf_counter()
    parent = [build(problem.mgr, s) for s in samples]
    t1 = time.perf_counter()
    workers = [build_in_workers(problem.mgr, s, LocalPool(2), parts=4) for s in samples]
    t2 = time.perf_counter()
    if any(a.pred != b.pred for a, b in zip(parent, workers, strict=True)):
        raise SystemExit("the worker-built interfaces differ from the parent's")
    return [{"build": "parent", "seconds": t1 - t0},
            {"build": "2 workers, 4 parts, tree of refine", "seconds": t2 - t1}]


def figure(rows: list[dict], path: str) -> None:
    """Sampling seconds of each executor and worker count: every run as a dot, the median as a
    bar, cold and warm side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    labels = [f"{r['executor']}\n{r['workers']} worker{'s' * (r['workers'] > 1)}" for r in rows]
    for j, (key, color) in enumerate([("cold", "tab:blue"), ("warm", "tab:orange")]):
        xs = np.arange(len(rows)) + (j - 0.5) * 0.38
        ax.bar(xs, [r[f"{key}_sample_s"] for r in rows], 0.36, color=color, alpha=0.6,
               label=f"{key} (median)")
        for x, r in zip(xs, rows, strict=True):
            ax.plot([x] * len(r[f"{key}_runs"]), r[f"{key}_runs"], "k.", ms=4)
    for x, r in enumerate(rows):
        if r["workers"] > 1:
            top = max(r["cold_runs"] + r["warm_runs"])
            ax.annotate(f"{r['speedup_cold']:.2f}x / {r['speedup_warm']:.2f}x", (x, top),
                        xytext=(0, 6), textcoords="offset points", ha="center")
    ax.set_xticks(range(len(rows)), labels)
    ax.set_ylabel("sampling seconds, lunar lander --preset small")
    ax.set_title("2 workers against 1 (speed-up cold / warm)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def table(rows: list[dict], title: str) -> None:
    print(f"\n{title}")
    keys = list(rows[0])
    print("  ".join(f"{k:>12}" for k in keys))
    for r in rows:
        print("  ".join(f"{v:>12.3f}" if isinstance(v, float) else f"{str(v):>12}"
                        for v in r.values()))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--executors", nargs="+", default=["process", "dask"],
                   choices=["process", "dask", "ray"], help="(default: process dask)")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="(default: 1 2)")
    p.add_argument("--chunk-size", type=int, default=512,
                   help="simulated boxes per task (default: 512)")
    p.add_argument("--repeat", type=int, default=3, help="rounds per row, median kept (default: 3)")
    p.add_argument("--tasks", type=int, default=200, help="tiny tasks for the overhead table")
    p.add_argument("--out", default=None, help="also write the tables to this JSON file")
    p.add_argument("--figure", default=None, metavar="PNG",
                   help="also draw the lander rows (every run and the medians) to this PNG")
    args = p.parse_args(argv)
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()}")
    result = {"cores": os.cpu_count(), "capacity": capacity()}
    table(result["capacity"], "machine capacity now (a shared machine offers less than 2x)")
    result["overhead"] = overhead(args.executors, args.tasks)
    table(result["overhead"], "per-task overhead (2 workers)")
    result["lander"] = lander(args.executors, args.workers, args.chunk_size, args.repeat)
    table(result["lander"], f"lunar lander --preset small, chunks of {args.chunk_size} boxes")
    if args.figure:
        figure(result["lander"], args.figure)
    result["build"] = builds(args.chunk_size)
    table(result["build"], "building the lander interfaces from the same samples")
    result["capacity_after"] = capacity()
    table(result["capacity_after"], "machine capacity after")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(result, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
