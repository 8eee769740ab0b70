"""Measurement: how the 6-D landing game grows, and whether its basin reaches the resets.

The landing problem of `redax.models.lander` on a grid of `--bits` (px, py, vx, vy, theta, omega),
the vx, theta and omega domains narrowed to +-`--domain`, abstracted from every input cell with the
sound enclosure of the identified model, and its reach-avoid game with the exact decomposed
predecessor (with `--max-nodes`, the coarsening one under that node budget). After each step
it reports the step's wall and CPU seconds, the iterate's BDD nodes and states, the fraction
of the environment's start box (its cells) that is winning, and the highest py row holding a
winning cell of the start box's other coordinates: how far up the basin has grown where the
resets are. It stops at the fixed point, after `--steps`, or once the start box is won.

    python scripts/lander_game_growth.py --bits 7,6,6,5,4,5 --domain 0.25 --out growth.json

The engine is the default one (`REDAX_BDD_ENGINE=oxidd` for oxidd).
"""

from __future__ import annotations

import argparse
import json
import time

from envs import paper_to_action
from envs.lunar_lander import DEFAULT_INITIAL
from redax import Interface
from redax.abstraction.samplers import Exhaustive
from redax.models.lander import STATES, lander_model, lander_problem, lander_sound
from redax.pipeline.stages import abstract_problem, predecessor
from redax.synthesis.games import ReachAvoidGame


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bits", default="7,6,6,5,4,5",
                    help="bits of px,py,vx,vy,theta,omega (default: 7,6,6,5,4,5)")
    ap.add_argument("--domain", type=float, default=0.25,
                    help="half-width of the vx, theta and omega domains (the region's is .5)")
    ap.add_argument("--period", type=int, default=None, help="frames per step (default: 9)")
    ap.add_argument("--steps", type=int, default=40, help="game-step cap (default: 40)")
    ap.add_argument("--max-nodes", type=int, default=None,
                    help="coarsen the iterate above this many nodes (default: exact)")
    ap.add_argument("--out", default=None, help="write the measurements as JSON")
    args = ap.parse_args(argv)
    values = args.bits.split(",")
    if len(values) != len(STATES) or not all(v.isdigit() and int(v) > 0 for v in values):
        ap.error(f"--bits takes {len(STATES)} positive integers ({','.join(STATES)}), got "
                 f"{args.bits!r}")
    args.bits = dict(zip(STATES, map(int, values), strict=True))
    if args.max_nodes is not None and args.max_nodes < 1:
        ap.error(f"--max-nodes must be positive, got {args.max_nodes}")
    if not 0 < args.domain <= 0.5:
        ap.error(f"--domain must lie in (0, 0.5], got {args.domain}")
    return args


def py_rows(pb) -> list[tuple[float, object]]:
    """The grid's py rows as (upper edge, the row's cells over the py bits alone)."""
    space, n = pb.states["py"], pb.bits["py"]
    width = (space.ub - space.lb) / 2 ** n
    edges = [space.lb + (j + 1) * width for j in range(2 ** n)]
    return [(hi, Interface.box_pred(pb.mgr, {"py": space}, {"py": (hi - width, hi)}, pb.bits,
                                    inner=True)) for hi in edges]


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    d = args.domain
    region = {"vx": (-d, d), "theta": (-d, d), "omega": (-d, d)}
    t0, c0 = time.perf_counter(), time.process_time()
    pb = lander_problem(paper_to_action, "small", period=args.period, region=region,
                        bits=args.bits)
    comps = abstract_problem(pb, lander_model(region), Exhaustive(), lander_sound(),
                             executor="serial")
    out = {"bits": args.bits, "domain": d, "period": pb.period, "max_nodes": args.max_nodes,
           "abstraction_s": round(time.perf_counter() - t0, 1),
           "abstraction_cpu_s": round(time.process_time() - c0, 1), "steps": []}
    mgr, nbits = pb.mgr, sum(pb.bits.values())
    start = dict(zip(STATES, DEFAULT_INITIAL.tolist(), strict=True))
    reset = Interface.box_sink(mgr, pb.states, start, pb.bits).pred
    reset_cells = mgr.count(reset, nbits)
    others = [x for x in STATES if x != "py"]
    inside = Interface.box_pred(mgr, pb.states, {x: start[x] for x in others}, pb.bits,
                                inner=True)
    other_bits = mgr.bits_of(others)
    rows = py_rows(pb)
    mode = "decomposed" if args.max_nodes is None else "coarsening"
    game = ReachAvoidGame(predecessor(pb, comps, mode, args.max_nodes), pb.target(), pb.safe())
    fixed = False
    for it in game.iterates():
        r = it.record
        won = mgr.count(it.z & reset, nbits) / reset_cells
        heights = mgr.and_exists(it.z, inside, other_bits)  # the winning rows' py bits
        top = max((edge for edge, row in rows if (heights & row) != mgr.false), default=None)
        step = {"step": r.step, "s": round(r.seconds, 1),
                "cpu_s": round(time.process_time() - c0, 1), "nodes": r.nodes,
                "states": r.states, "coarsened": r.coarsened, "start_box_won": round(won, 4),
                "top_py": top}
        out["steps"].append(step)
        print(json.dumps(step), flush=True)
        fixed = it.fixed_point
        if fixed or r.step >= args.steps or won == 1.0:
            break
    out["fixed_point"] = fixed
    if args.out:
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
