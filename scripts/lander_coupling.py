"""Measurement: can the lander's horizontal chain be held in the touchdown box, and by whom?

The horizontal components of the landing problem (F_px, F_vx, F_theta, F_omega over
h = (px, vx, theta, omega)) read both engines: the side engine u2 spins and pushes, the main
engine u1 pushes along the tilted axis. With pairs(Z) over (h, u1, u2) of their decomposed
predecessor, the safety iteration inside the horizontal touchdown box S,

    Z_0 = S,   Z_{k+1} = Z_k & Q(pairs(Z_k)) & S,

is run under six quantifier prefixes Q, i.e. six answers to who chooses the main engine:

    controlled        E u1 E u2   the horizontal chain chooses both engines
    powered           E u1 > 0 E u2   the same, the main engine never off (no coasting)
    low-or-high       A G E u1 in G E u2   the descent asks for a low ({0, .66}) or a high
                                  ({.83, 1}) power, the chain picks the power within it and u2
    vertical-first    A u1 E u2   any main-engine power (chosen for the descent), then u2
    robust            E u2 A u1   u2 that works for every main-engine power
    fixed u1 = c      E u2        the main engine held at LANDER_U1[c]

A decomposition of the 6-D game into a horizontal and a vertical game that share nothing but
the inputs needs a non-empty invariant under "vertical-first", "robust" or "low-or-high" (the
descent then steers by the group alone, whose powers all lie on one side of hovering); one that
lets the two take turns at the main engine needs one under "alternating" (the chain chooses
both engines on even steps and a u2 robust to every u1 on odd ones). The script then
runs the controlled reach game to the controlled invariant and reports which fraction of the
environment's start box (its horizontal part) each level wins: the number of steps the
horizontal chain needs, which the descent must leave it.

    python scripts/lander_coupling.py [--bits 7,6,4,5] [--domain 0.25] [--steps 30] [--out m.json]
"""

from __future__ import annotations

import argparse
import json
import time

from envs import paper_to_action
from envs.lunar_lander import DEFAULT_INITIAL
from redax import DecompCPre, Interface, ReachGame, abstract
from redax.abstraction.samplers import Exhaustive
from redax.models.lander import (
    LANDER_U1,
    LANDING_TARGET,
    STATES,
    lander_model,
    lander_problem,
    lander_sound,
)

HORIZONTAL = ("px", "vx", "theta", "omega")
COMPONENTS = ("F_px", "F_vx", "F_theta", "F_omega")


def quantifiers(pb, prefix: str):
    """`pairs -> Q(pairs)` over the bits of u1 and u2 for one prefix name."""
    mgr = pb.mgr
    u1, u2 = mgr.bits("u1"), mgr.bits("u2")
    if prefix == "controlled":
        return lambda p: mgr.exist(u1 + u2, p)
    if prefix == "vertical-first":
        return lambda p: mgr.forall(u1, mgr.exist(u2, p))
    power = [pb.controls["u1"].point_bdd(mgr, "u1", c) for c in range(len(LANDER_U1))]
    if prefix == "powered":
        return lambda p: mgr.exist(u1 + u2, p & ~power[0])
    if prefix == "low-or-high":
        low, high = power[0] | power[1], power[2] | power[3]
        return lambda p: mgr.exist(u1 + u2, p & low) & mgr.exist(u1 + u2, p & high)
    if prefix == "robust":
        return lambda p: mgr.exist(u2, mgr.forall(u1, p))
    fix = power[int(prefix.removeprefix("u1="))]
    return lambda p: mgr.exist(u1 + u2, p & fix)


def invariant(pb, pre: DecompCPre, safe: Interface, prefix: str, cap: int = 200
              ) -> tuple[object, int]:
    """Greatest fixed point of `Z & Q(pairs(Z)) & S` (and the iterations it took)."""
    q = quantifiers(pb, prefix)
    z = safe.pred
    for k in range(1, cap + 1):
        zn = z & q(pre.pairs_node(z)) & safe.pred
        if zn == z:
            return z, k
        z = zn
    return z, cap


def alternating_invariant(pb, pre: DecompCPre, safe: Interface, cap: int = 200
                          ) -> tuple[object, object, int]:
    """The invariant when the chain chooses the main engine every other step only: the
    greatest fixed point of `Z_e = S & E u1 E u2 pairs(Z_o)`, `Z_o = S & E u2 A u1 pairs(Z_e)`
    (e: the chain's step, o: the descent's step)."""
    own, other = quantifiers(pb, "controlled"), quantifiers(pb, "robust")
    ze = zo = safe.pred
    for k in range(1, cap + 1):
        ne = ze & own(pre.pairs_node(zo)) & safe.pred
        no = zo & other(pre.pairs_node(ze)) & safe.pred
        if (ne, no) == (ze, zo):
            return ze, zo, k
        ze, zo = ne, no
    return ze, zo, cap


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bits", default="7,6,4,5", help="bits of px,vx,theta,omega")
    ap.add_argument("--theta-pos", type=int, default=3, help="bits of theta that F_px reads")
    ap.add_argument("--domain", type=float, default=0.25,
                    help="half-width of the vx, theta and omega domains (the region's is .5)")
    ap.add_argument("--steps", type=int, default=30, help="reach-game steps")
    ap.add_argument("--out", default=None, help="write the measurements as JSON")
    args = ap.parse_args()
    bits = dict(zip(HORIZONTAL, (int(b) for b in args.bits.split(",")), strict=True))
    d = args.domain
    region = {"vx": (-d, d), "theta": (-d, d), "omega": (-d, d)}
    pb = lander_problem(paper_to_action, "small", region=region, bits=bits)
    t0 = time.process_time()
    comps = [abstract(pb.mgr, pb.specs[c], lander_model(region), Exhaustive(), lander_sound(),
                      executor="serial", chunk_size=16384) for c in COMPONENTS]
    out = {"bits": bits, "domain": d, "abstraction_cpu_s": round(time.process_time() - t0, 1)}
    pairs = [(x, x + "_next") for x in HORIZONTAL]
    pre = DecompCPre(comps, pairs, ["u1", "u2"])
    states = {x: pb.states[x] for x in HORIZONTAL}
    box = {x: LANDING_TARGET[x] for x in HORIZONTAL}
    safe = Interface.box_sink(pb.mgr, states, box, bits=bits, inner=True)
    nbits = sum(bits.values())
    valid = safe.valid()

    def cells(z) -> int:
        return pb.mgr.count(z & valid, nbits)

    out["touchdown_box_cells"] = cells(safe.pred)
    prefixes = ["controlled", "powered", "low-or-high", "vertical-first", "robust",
                *(f"u1={c}" for c in range(len(LANDER_U1)))]
    inv = {}
    for name in prefixes:
        t = time.process_time()
        z, k = invariant(pb, pre, safe, name)
        inv[name] = z
        out[f"invariant[{name}]"] = {"cells": cells(z), "iterations": k,
                                     "cpu_s": round(time.process_time() - t, 1)}
        print(f"{name:>15}: invariant {cells(z):>9,} of {out['touchdown_box_cells']:,} cells "
              f"({k} iterations)", flush=True)
    t = time.process_time()
    ze, zo, k = alternating_invariant(pb, pre, safe)
    out["invariant[alternating]"] = {"cells_chain_step": cells(ze), "cells_descent_step": cells(zo),
                                     "iterations": k, "cpu_s": round(time.process_time() - t, 1)}
    print(f"    alternating: invariant {cells(ze):>9,} (chain's step) / {cells(zo):,} (descent's "
          f"step) ({k} iterations)", flush=True)
    if inv["controlled"] != pb.mgr.false:
        target = Interface.from_checked(pb.mgr, states, {}, inv["controlled"], bits)
        t = time.process_time()
        res = ReachGame(pre, target).run(steps=args.steps, progress=False)
        start = dict(zip(STATES, DEFAULT_INITIAL.tolist(), strict=True))
        reset = Interface.box_sink(pb.mgr, states, {x: start[x] for x in HORIZONTAL}, bits=bits)
        total = cells(reset.pred)
        cover = [round(cells(level & reset.pred) / total, 3) for level in res.controller.levels]
        out["reach"] = {"steps": res.steps, "fixed_point": res.fixed_point,
                        "cpu_s": round(time.process_time() - t, 1),
                        "start_box_fraction_by_level": cover}
        print(f"reach: start box won by level k (k = 0..{len(cover) - 1}): {cover}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
