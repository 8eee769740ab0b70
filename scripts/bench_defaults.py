"""Benchmark: what the defaults give, side by side, in one run.

1. Every problem of `bench_problems.py` on both engines, with the default variable order and
   with the best order `bench_orders.py` found (BEST_ORDERS), CPU seconds of the abstraction
   and of the synthesis.
2. SCOTS's vehicle against SCOTS's published seconds.
3. The paper's Dubins problem, the whole process from the first import (a fresh interpreter
   each), on each engine.
4. `python -c "import redax"`, CPU seconds of a fresh interpreter.
5. The boost converter's million-sample abstraction against SCOTS's 0.45 s.

Each figure is the median of `--repeat` runs, the engines' runs alternating so the machine's
noise spreads over both; each run of (1) is a forked process on a fresh manager.

    python scripts/bench_defaults.py --repeat 3 --out bench_defaults.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from bench_orders import measure
from bench_problems import PROBLEMS, problem_name

ENGINES = ("oxidd", "cudd")
HERE = Path(__file__).resolve().parent

BEST_ORDERS: dict[str, list[str]] = {
    "dubins_random": ["v", "omega", "theta", "py", "px"],
    "dubins_exhaustive": ["theta", "omega", "v", "py", "px"],
    "pendulum": ["theta", "omega", "torque"],
    "mountain_car": ["velocity", "position", "action"],
    "double_integrator": ["v", "u", "p"],
    "scots_vehicle": ["x1", "x2", "x3", "u1", "u2"],
    "scots_dcdc": ["i_l", "v_c", "u"],
    "lander_tiny": ["theta", "omega", "u2", "u1", "vx", "vy", "py", "px"],
}
"""The fastest order per problem found by `bench_orders.py` (oxidd, CPU seconds)."""

SCOTS = {"scots_vehicle": {"abstraction": 5.05, "synthesis": 0.29},
         "scots_dcdc": {"abstraction": 0.45}}
"""SCOTS v0.2's published seconds for its vehicle and dcdc examples."""


def _median(values: list[float]) -> float:
    return statistics.median(values)


def problems_table(names: list[str], repeat: int) -> list[dict]:
    """(1): per problem and engine, the default order's and the best order's CPU seconds."""
    rows = []
    for name in names:
        for which, order in (("default", None), ("best", BEST_ORDERS.get(name))):
            if which == "best" and order is None:
                continue
            runs: dict[str, list] = {e: [] for e in ENGINES}
            for _ in range(repeat):
                for engine in ENGINES:
                    runs[engine].append(measure(name, engine, order))
            for engine in ENGINES:
                rs = runs[engine]
                rows.append({
                    "problem": name, "order": which, "engine": engine,
                    "groups": rs[0].order, "steps": rs[0].steps, "winning": rs[0].winning,
                    "abstraction_cpu": _median([r.abstraction_cpu for r in rs]),
                    "synthesis_cpu": _median([r.synthesis_cpu for r in rs]),
                    "cpu": _median([r.cpu for r in rs]),
                    "wall": _median([r.abstraction_wall + r.synthesis_wall for r in rs])})
            print(_row(rows[-2]), _row(rows[-1]), sep="\n", flush=True)
    return rows


def _row(r: dict) -> str:
    return (f"{r['problem']:18s} {r['order']:8s} {r['engine']:6s} "
            f"{r['abstraction_cpu']:8.2f} {r['synthesis_cpu']:9.2f} {r['cpu']:8.2f} "
            f"{r['wall']:8.2f}  {' '.join(r['groups'])}")


def _fresh(code: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """CPU (user + sys of the child) and wall seconds of a fresh interpreter, and its output."""
    before = os.times()
    import time
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, *code], capture_output=True, text=True, env=env,
                         cwd=HERE.parent, check=True)
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user) + \
        (after.children_system - before.children_system)
    return cpu, wall, out.stdout.strip()


def process_table(repeat: int) -> list[dict]:
    """(3) and (4): the Dubins process and `import redax`, fresh interpreters."""
    rows = []
    jobs = [("import redax", ["-c", "import redax"], None),
            *((f"dubins process ({e})", [str(HERE / "bench_process.py")], e) for e in ENGINES)]
    for label, code, engine in jobs:
        env = dict(os.environ)
        if engine is not None:
            env["REDAX_BDD_ENGINE"] = engine
        else:
            env.pop("REDAX_BDD_ENGINE", None)
        runs = [_fresh(code, env) for _ in range(repeat)]
        rows.append({"what": label, "cpu": _median([r[0] for r in runs]),
                     "wall": _median([r[1] for r in runs]), "output": runs[-1][2]})
        print(f"{label:28s} {rows[-1]['cpu']:6.2f} s CPU {rows[-1]['wall']:6.2f} s wall  "
              f"{rows[-1]['output']}", flush=True)
    return rows


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--problems", nargs="+", default=list(PROBLEMS), type=problem_name)
    p.add_argument("--repeat", type=int, default=3, help="runs per figure; medians reported")
    p.add_argument("--out", default=None, help="write every figure as JSON")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    print(f"{'problem':18s} {'order':8s} {'engine':6s} {'abstr.':>8s} {'synth.':>9s} "
          f"{'CPU s':>8s} {'wall s':>8s}  groups, top first")
    table = problems_table(args.problems, args.repeat)
    processes = process_table(args.repeat)
    for name, scots in SCOTS.items():
        ours = [r for r in table if r["problem"] == name and r["order"] == "default"
                and r["engine"] == ENGINES[0]]
        for r in ours:
            print(f"{name}: redax defaults {r['abstraction_cpu']:.2f} s abstraction, "
                  f"{r['synthesis_cpu']:.2f} s synthesis; SCOTS "
                  + ", ".join(f"{v:.2f} s {k}" for k, v in scots.items()))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"problems": table, "processes": processes, "scots": SCOTS}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
