"""Benchmark: building a fine two-dimensional interface, two 10-bit axes, from exhaustive boxes.

The system is a switched linear one, `x' = A_u x + b_u` (two modes, a damped rotation each),
over-approximated by the growth bound (`GrowthBound`, L = the Metzler part of A_u, tau = 0.1, one
step); the interface has inputs (x1, x2, u) and outputs (x1_next, x2_next), both states on a
566-bin FixedCover of [-1, 1] at 10 bits, so 566^2 * 2 = 640,712 boxes. Reported per run: the
sampling seconds (the growth bound), the BDD build seconds (`build`, method "table"), the
transitions and the nodes, wall and CPU, on each engine given.

    python scripts/bench_build.py --engines cudd oxidd --repeat 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np

from redax import DiscreteSet, FixedCover, GrowthBound, InterfaceSpec, Manager
from redax.abstraction.build import build, declare_by_sharing, sample
from redax.abstraction.samplers import Exhaustive

BINS, BITS, TAU = 566, 10, 0.1
ANGLES, DAMPING = (0.3, -0.5), (-0.2, -0.4)


def _matrices() -> np.ndarray:
    out = []
    for a, d in zip(ANGLES, DAMPING, strict=True):
        out.append(np.array([[d, -a], [a, d]]))
    return np.array(out)


A = _matrices()
B = np.array([[0.05, 0.0], [-0.05, 0.02]])


class Switched:
    """`x' = x + tau (A_u x + b_u)` as a batched simulator (two states, one mode control)."""

    state_names = ("x1", "x2")
    control_names = ("u",)
    periodic = (False, False)
    state_bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    control_bounds = np.array([[0.0, 1.0]])

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        x = np.array(states, dtype=float)
        for _ in range(steps):
            x = x + TAU * _field(x, controls)
        return x


def _field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    mode = u[:, 0].astype(int)
    return np.einsum("nij,nj->ni", A[mode], x) + B[mode]


def _metzler(u: np.ndarray) -> np.ndarray:
    m = A[u[:, 0].astype(int)]
    return np.where(np.eye(2, dtype=bool), m, np.abs(m))


def spec() -> InterfaceSpec:
    cover = FixedCover(-1.0, 1.0, BINS)
    return InterfaceSpec(inputs={"x1": (cover, BITS), "x2": (cover, BITS), "u": DiscreteSet(2)},
                         outputs={"x1_next": (cover, BITS), "x2_next": (cover, BITS)})


def one_run(engine: str) -> dict:
    mgr = Manager(engine)
    s = spec()
    declare_by_sharing(mgr, [s])
    t0, c0 = time.perf_counter(), time.process_time()
    samples = sample(s, Switched(), Exhaustive(), GrowthBound(_field, _metzler, TAU, 1),
                     executor="serial")
    t1, c1 = time.perf_counter(), time.process_time()
    f = build(mgr, samples, method="table")
    t2, c2 = time.perf_counter(), time.process_time()
    return {"engine": engine, "boxes": len(samples), "sample_s": t1 - t0, "sample_cpu_s": c1 - c0,
            "build_s": t2 - t1, "build_cpu_s": c2 - c1, "transitions": f.meta["transitions"],
            "nodes": f.nodes}


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--engines", nargs="+", default=["cudd"], help="cudd, autoref, oxidd")
    p.add_argument("--repeat", type=int, default=3, help="rounds; medians are reported")
    p.add_argument("--out", default=None, help="write every run as JSON")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    runs = []
    for _ in range(args.repeat):
        for engine in args.engines:
            runs.append(one_run(engine))
            print(json.dumps(runs[-1]), file=sys.stderr, flush=True)
    print("| engine | boxes | sample s (CPU) | build s (CPU) | transitions | nodes |")
    print("|---|---|---|---|---|---|")
    for engine in args.engines:
        mine = [r for r in runs if r["engine"] == engine]
        med = {k: statistics.median(r[k] for r in mine)
               for k in ("sample_s", "sample_cpu_s", "build_s", "build_cpu_s")}
        print(f"| {engine} | {mine[0]['boxes']} | {med['sample_s']:.2f} ({med['sample_cpu_s']:.2f})"
              f" | {med['build_s']:.2f} ({med['build_cpu_s']:.2f}) | {mine[0]['transitions']} | "
              f"{mine[0]['nodes']} |")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"runs": runs, "args": sys.argv[1:]}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
