"""Benchmark: monolithic vs decomposed controlled predecessor on a Dubins-like reach game.

The Dubins vehicle of the paper (section 2): px+ = px + v cos(theta), py+ = py + v sin(theta),
theta+ = theta + v/L sin(omega), on [-2, 2]^2 x [-pi, pi) with v in {0.25, 0.5} and
omega in {-1.5, 0, 1.5}. Each component F_x, F_y, F_theta is a sound per-cell box
over-approximation (interval bounds of cos / sin over each theta cell) built with numpy and
disjoined in a balanced tree; successors that leave the square block. The reach game targets
|px|, |py| <= 0.4 with the monolithic predecessor (compose first), partially decomposed ones,
and the fully decomposed one, and checks that they agree.

    python scripts/bench_cpre.py --bits 6 [--repeat 3] [--out results.json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from redax import (
    ControlPre,
    DecompCPre,
    DynamicCover,
    EmbeddedGrid,
    Interface,
    Manager,
    ReachGame,
    compose,
)

L = 1.4
PX, PY = DynamicCover(-2.0, 2.0), DynamicCover(-2.0, 2.0)
TH = DynamicCover(-math.pi, math.pi, periodic=True)
V, OM = EmbeddedGrid(2, 0.25, 0.5), EmbeddedGrid(3, -1.5, 1.5)
STATES = [("px", "px_next"), ("py", "py_next"), ("theta", "theta_next")]
CONTROL = ["v", "omega"]


def cos_range(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sound bounds of cos over [lo, hi] (vectorized): endpoints and the extrema inside."""
    c_lo, c_hi = np.cos(lo), np.cos(hi)
    mn, mx = np.minimum(c_lo, c_hi), np.maximum(c_lo, c_hi)
    has_max = np.floor(hi / (2 * math.pi)) >= np.ceil(lo / (2 * math.pi))
    has_min = np.floor((hi - math.pi) / (2 * math.pi)) >= np.ceil((lo - math.pi) / (2 * math.pi))
    return np.where(has_min, -1.0, mn), np.where(has_max, 1.0, mx)


def sin_range(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return cos_range(lo - math.pi / 2, hi - math.pi / 2)


def disjoin(mgr: Manager, nodes: list) -> object:
    """Balanced-tree disjunction (samples with disjoint input cells: refinement is `|`)."""
    if not nodes:
        return mgr.false
    while len(nodes) > 1:
        nxt = [nodes[k] | nodes[k + 1] for k in range(0, len(nodes) - 1, 2)]
        if len(nodes) % 2:
            nxt.append(nodes[-1])
        nodes = nxt
    return nodes[0]


def position_component(mgr: Manager, p: str, trig, nb: int) -> Interface:
    """F_p: (p, theta, v) -> p_next, p+ in [p_lo + v trig_lo, p_hi + v trig_hi]."""
    space = PX if p == "px" else PY
    pn = f"{p}_next"
    i, j, k = np.meshgrid(np.arange(1 << nb), np.arange(1 << nb), np.arange(V.num),
                          indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    p_lo, p_hi = space.cell_bounds(i, nb)
    t_lo, t_hi = TH.cell_bounds(j, nb)
    g_lo, g_hi = trig(t_lo, t_hi)
    v = V.points[k]
    lo, hi = p_lo + np.minimum(v * g_lo, v * g_hi), p_hi + np.maximum(v * g_lo, v * g_hi)
    keep = (lo >= space.lb) & (hi <= space.ub)
    sig = {p: space, "theta": TH, "v": V}
    nodes = []
    for a, b, c, lo_, hi_ in zip(i[keep], j[keep], k[keep], lo[keep], hi[keep], strict=True):
        cell = Interface.box_pred(mgr, sig, {p: tuple(space.cell_bounds(a, nb)),
                                             "theta": tuple(TH.cell_bounds(b, nb)),
                                             "v": (V.points[c], V.points[c])},
                                  bits={p: nb, "theta": nb}, inner=True)
        nodes.append(cell & space.box2bdd(mgr, pn, (lo_, hi_), nb))
    return Interface(mgr, sig, {pn: space}, disjoin(mgr, nodes), bits={p: nb, "theta": nb,
                                                                        pn: nb})


def heading_component(mgr: Manager, nb: int) -> Interface:
    """F_theta: (theta, v, omega) -> theta_next, a shift by v / L sin(omega) of the cell."""
    sig = {"theta": TH, "v": V, "omega": OM}
    nodes = []
    for j in range(1 << nb):
        t_lo, t_hi = (float(b) for b in TH.cell_bounds(j, nb))
        for v in V.points:
            for om in OM.points:
                d = v / L * math.sin(om)
                cell = Interface.box_pred(mgr, sig, {"theta": (t_lo, t_hi), "v": (v, v),
                                                     "omega": (om, om)},
                                          bits={"theta": nb}, inner=True)
                nodes.append(cell & TH.box2bdd(mgr, "theta_next", (t_lo + d, t_hi + d), nb))
    return Interface(mgr, sig, {"theta_next": TH}, disjoin(mgr, nodes),
                     bits={"theta": nb, "theta_next": nb})


def build(nb: int) -> tuple[Manager, dict[str, Interface], Interface, float]:
    mgr = Manager()
    for x, xn in STATES:
        space = {"px": PX, "py": PY, "theta": TH}[x]
        mgr.register(x, space)
        mgr.register(xn, space)
        mgr.declare(x, xn, bits=nb)
    mgr.register("v", V)
    mgr.register("omega", OM)
    mgr.declare("v", bits=V.num_bits)
    mgr.declare("omega", bits=OM.num_bits)
    t0 = time.perf_counter()
    comps = {"x": position_component(mgr, "px", cos_range, nb),
             "y": position_component(mgr, "py", sin_range, nb),
             "theta": heading_component(mgr, nb)}
    t_abs = time.perf_counter() - t0
    target = Interface.box_sink(mgr, {"px": PX, "py": PY, "theta": TH},
                                {"px": (-0.4, 0.4), "py": (-0.4, 0.4)},
                                bits={"px": nb, "py": nb, "theta": nb}, inner=True)
    return mgr, comps, target, t_abs


def run(nb: int, steps: int | None, repeat: int = 1) -> list[dict]:
    mgr, comps, target, t_abs = build(nb)
    print(f"abstraction ({nb} bits per state): {t_abs:.2f} s; component nodes: "
          + ", ".join(f"F_{k} {c.nodes}" for k, c in comps.items()))
    variants = [
        ("F (monolithic)", [["x", "y", "theta"]]),
        ("F_ytheta, F_x", [["y", "theta"], ["x"]]),
        ("F_xtheta, F_y", [["x", "theta"], ["y"]]),
        ("F_xy, F_theta", [["x", "y"], ["theta"]]),
        ("F_x, F_y, F_theta", [["x"], ["y"], ["theta"]]),
    ]
    rows, reference = [], None
    for name, groups in variants:
        t0 = time.perf_counter()
        parts = [compose(*[comps[g] for g in grp]) if len(grp) > 1 else comps[grp[0]]
                 for grp in groups]
        t_comp = time.perf_counter() - t0 if any(len(g) > 1 for g in groups) else None
        if len(parts) == 1:
            pre = ControlPre(parts[0], STATES, CONTROL)
        else:
            pre = DecompCPre(parts, STATES, CONTROL)
        t_game = math.inf
        for _ in range(repeat):  # the minimum over repeats: least disturbed by other load
            t0 = time.perf_counter()
            res = ReachGame(pre, target).run(steps=steps, progress=False)
            t_game = min(t_game, time.perf_counter() - t0)
        if reference is None:
            reference = res.winning
        rows.append({"variant": name, "compose_s": t_comp, "game_s": t_game,
                     "s_per_step": t_game / max(res.steps, 1), "steps": res.steps,
                     "fixed_point": res.fixed_point,
                     "winning_states": res.winning.count(),
                     "max_nodes": max(r.nodes for r in res.trace),
                     "same_as_monolithic": res.winning == reference})
    mono = rows[0]["game_s"] + (rows[0]["compose_s"] or 0.0)
    for r in rows:
        r["ratio_vs_monolithic"] = mono / (r["game_s"] + (r["compose_s"] or 0.0))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bits", type=int, default=6, help="bits per state dimension")
    ap.add_argument("--steps", type=int, default=None, help="cap on game iterations")
    ap.add_argument("--repeat", type=int, default=1, help="runs per variant (minimum kept)")
    ap.add_argument("--out", default=None, help="write the rows as JSON")
    args = ap.parse_args()
    rows = run(args.bits, args.steps, args.repeat)
    head = (f"{'variant':<20} {'compose s':>10} {'game s':>9} {'s / step':>9} {'steps':>6} "
            f"{'winning':>9} {'max nodes':>10} {'same':>5} {'speed-up':>9}")
    print(head)
    print("-" * len(head))
    for r in rows:
        comp = "n/a" if r["compose_s"] is None else f"{r['compose_s']:.3f}"
        print(f"{r['variant']:<20} {comp:>10} {r['game_s']:>9.3f} {r['s_per_step']:>9.4f} "
              f"{r['steps']:>6} {r['winning_states']:>9} {r['max_nodes']:>10} "
              f"{str(r['same_as_monolithic']):>5} {r['ratio_vs_monolithic']:>8.2f}x")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"bits": args.bits, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
