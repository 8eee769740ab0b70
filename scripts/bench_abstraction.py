"""Benchmark: building the paper's abstractions (Dubins and the lunar lander).

    python scripts/bench_abstraction.py [--skip-lander] [--axes 2] [--k 0] [--corners]
                                        [--relative 0.05] [--out bench.json]

Rows:
- dubins-random: F_x, F_y, F_theta at 7 bits from 15 000 random boxes of width 4% each, sound
  interval enclosure (the paper's own implementation: about 4 s);
- dubins-exhaustive: every cell of each component interface at 7 bits;
- lander-*: the six interfaces of the paper's table of heterogeneous bits, coarse shifted
  grids, 9-frame period, the empirical over-approximator on the pymunk simulator, a local
  process pool.
Times are wall-clock seconds: `sample` (simulation / box arithmetic) and `build` (BDD work);
`cpu` is the CPU time of this process and its pool workers (robust to a shared machine).
"""

from __future__ import annotations

import argparse
import json
import resource
import time

import numpy as np

from redax import DiscreteSet, DynamicCover, EmbeddedGrid, Manager
from redax.abstraction.build import InterfaceSpec, build, declare_by_sharing, sample
from redax.abstraction.overapprox import Empirical, SoundBox
from redax.abstraction.samplers import Exhaustive, RandomBoxes, ShiftedGrids
from redax.models.dubins import DubinsModel, dubins_box, dubins_specs

U1 = np.array([0.0, 0.66, 0.83, 1.0])


def cpu_seconds() -> float:
    """CPU time of this process and of its finished children (the process-pool workers)."""
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + kids.ru_utime + kids.ru_stime


def time_specs(specs, system, sampler, overapprox, **kw) -> list[dict]:
    mgr = Manager()
    declare_by_sharing(mgr, specs)
    rows = []
    for spec in specs:
        c0, t0 = cpu_seconds(), time.perf_counter()
        s = sample(spec, system, sampler, overapprox, **kw)
        t1 = time.perf_counter()
        f = build(mgr, s, check=False)
        t2, c2 = time.perf_counter(), cpu_seconds()
        rows.append({"interface": "->".join(spec.outputs), "samples": len(s),
                     "points": s.meta["simulated_points"], "sample_s": t1 - t0,
                     "build_s": t2 - t1, "total_s": t2 - t0, "cpu_s": c2 - c0, "nodes": f.nodes,
                     "nb_cells": f.count_nb(), "merge": f.meta["merge"]})
    return rows


def lander_specs() -> list[InterfaceSpec]:
    """The paper's table of lander interfaces (appendix, "Lunar Lander")."""
    from envs import paper_to_action

    px, py = DynamicCover(-1.0, 1.0), DynamicCover(0.0, 1.3)
    vx, vy = DynamicCover(-1.0, 1.0), DynamicCover(-1.0, 1.0)
    th, om = DynamicCover(-np.pi / 5, np.pi / 5), DynamicCover(-0.6, 0.6)
    u1, u2 = DiscreteSet(4), EmbeddedGrid(3, -0.5, 0.5)

    def controls(c):  # u1 is an index into U1, u2 the lateral power
        return paper_to_action(U1[np.rint(c["u1"]).astype(int)], c["u2"])

    both = {"u1": u1, "u2": u2}
    table = [
        ({"px": (px, 8), "vx": (vx, 6), "theta": (th, 3), "omega": (om, 0)}, "px_next", px, 8),
        ({"py": (py, 8), "vy": (vy, 6), "theta": (th, 3), "omega": (om, 0)}, "py_next", py, 8),
        ({"vx": (vx, 6), "theta": (th, 5), "omega": (om, 4)}, "vx_next", vx, 6),
        ({"vy": (vy, 6), "theta": (th, 5), "omega": (om, 4)}, "vy_next", vy, 6),
    ]
    specs = [InterfaceSpec(inputs={**ins, **both}, outputs={out: (space, bits)}, period=9,
                           to_controls=controls) for ins, out, space, bits in table]
    hidden = {"u1": (0, 1, 2, 3)}  # indices into U1
    specs += [
        InterfaceSpec(inputs={"theta": (th, 5), "omega": (om, 4), "u2": u2},
                      outputs={"theta_next": (th, 5)}, period=9, hidden_controls=hidden,
                      to_controls=controls),
        InterfaceSpec(inputs={"omega": (om, 4), "u2": u2}, outputs={"omega_next": (om, 4)},
                      period=9, hidden_controls=hidden, to_controls=controls),
    ]
    return specs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-lander", action="store_true")
    ap.add_argument("--k", type=int, default=0, help="random interior points per lander box")
    ap.add_argument("--corners", action="store_true", help="also simulate the 64 box corners")
    ap.add_argument("--axes", type=int, default=2, choices=(0, 1, 2),
                    help="axis design of the empirical bound: 0 off, 1 c + r_j e_j, 2 both sides")
    ap.add_argument("--relative", type=float, default=0.05, help="relative empirical margin")
    ap.add_argument("--chunk", type=int, default=2048)
    ap.add_argument("--out", help="write the rows as JSON")
    args = ap.parse_args()

    results: dict[str, list[dict]] = {}
    box = SoundBox(dubins_box)
    runs = [time_specs(dubins_specs(7), DubinsModel(), RandomBoxes(15000, 0.04, seed=0), box,
                       executor="serial") for _ in range(3)]
    results["dubins-random"] = min(runs, key=lambda r: sum(x["total_s"] for x in r))
    results["dubins-exhaustive"] = time_specs(dubins_specs(7), DubinsModel(), Exhaustive(), box,
                                              executor="serial")
    if not args.skip_lander:
        from envs import LanderSimulator

        emp = Empirical(k=args.k, relative=args.relative, corners=args.corners, axes=args.axes)
        results["lander-shifted-empirical"] = time_specs(
            lander_specs(), LanderSimulator(), ShiftedGrids(), emp, executor="process",
            chunk_size=args.chunk)

    print(f"{'run':26s} {'interface':12s} {'samples':>8s} {'points':>9s} {'sample s':>9s} "
          f"{'build s':>8s} {'total s':>8s} {'cpu s':>8s} {'nodes':>8s} {'nb cells':>9s}")
    for run, rows in results.items():
        for r in rows:
            print(f"{run:26s} {r['interface']:12s} {r['samples']:8d} {r['points']:9d} "
                  f"{r['sample_s']:9.3f} {r['build_s']:8.3f} {r['total_s']:8.3f} "
                  f"{r['cpu_s']:8.3f} {r['nodes']:8d} {r['nb_cells']:9d}")
        print(f"{run:26s} {'TOTAL':12s} {'':8s} {'':9s} {sum(r['sample_s'] for r in rows):9.3f} "
              f"{sum(r['build_s'] for r in rows):8.3f} {sum(r['total_s'] for r in rows):8.3f} "
              f"{sum(r['cpu_s'] for r in rows):8.3f}")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
