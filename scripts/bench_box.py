"""Time to build the BDD of a box on a DynamicCover: it grows with the bits, not with the cells.

Usage: ``python scripts/bench_box.py [--bits 10 20 30 40] [--runs 2000] [--out results.json]``.
For each precision n (2^n cells) and each kind of box, `box2bdd` is timed on `runs` random boxes
(a fresh box each run, so CUDD's computed table cannot replay an earlier answer) and the median
is reported, with the median BDD size and the number of cells the box covers. Kinds:

- ``over``: cells meeting a box of [0, 1] (the over-approximation);
- ``inner``: cells inside it (the under-approximation);
- ``wrap``: a periodic cover of [-pi, pi), box crossing the wrap point (two index intervals).

The cost is O(n) BDD operations, however many cells the box covers: at 20 bits a box covers
~10^5-10^6 of 2^20 cells, and a cell-by-cell construction would take as many operations.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from redax import DynamicCover, Manager

KINDS = ("over", "inner", "wrap")


def measure(nbits: int, kind: str, runs: int, seed: int = 0) -> dict[str, float]:
    """Median seconds, nodes and covered cells of `box2bdd` over `runs` random boxes."""
    rng = np.random.default_rng(seed + nbits)
    if kind == "wrap":
        space = DynamicCover(-math.pi, math.pi, periodic=True)
        lo = rng.uniform(1.0, math.pi, runs)  # lo > 1 and length > pi - 0.9: ends past pi
        hi = lo + rng.uniform(math.pi - 0.9, 5.0, runs)
    else:
        space = DynamicCover(0.0, 1.0)
        lo = rng.uniform(0.0, 0.5, runs)
        hi = lo + rng.uniform(0.05, 0.5, runs)
    mgr = Manager()
    mgr.register("x", space)
    mgr.declare("x", bits=nbits)
    inner = kind == "inner"
    times, nodes, cells = [], [], []
    for a, b in zip(lo.tolist(), hi.tolist(), strict=True):
        start = time.perf_counter()
        node = space.box2bdd(mgr, "x", (a, b), nbits, inner=inner)
        times.append(time.perf_counter() - start)
        nodes.append(mgr.dag_size(node))
        cells.append(mgr.count(node, nbits))
    return {
        "bits": nbits,
        "cells": 2**nbits,
        "kind": kind,
        "runs": runs,
        "median_us": statistics.median(times) * 1e6,
        "p90_us": float(np.percentile(times, 90)) * 1e6,
        "median_nodes": statistics.median(nodes),
        "median_covered": statistics.median(cells),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bits", type=int, nargs="+", default=[10, 20, 30, 40])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--out", type=Path, help="write the results as JSON here")
    args = parser.parse_args(argv)
    rows = [measure(n, kind, args.runs) for n in args.bits for kind in KINDS]
    print(f"{'bits':>5}{'cells':>19}{'box':>7}{'median us':>11}{'p90 us':>9}{'nodes':>7}"
          f"{'covered cells':>18}")
    for r in rows:
        print(f"{r['bits']:>5}{r['cells']:>19,}{r['kind']:>7}{r['median_us']:>11.1f}"
              f"{r['p90_us']:>9.1f}{r['median_nodes']:>7.0f}{r['median_covered']:>18,.0f}")
    if args.out:
        meta = {"python": platform.python_version(), "machine": platform.machine(),
                "runs": args.runs}
        args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
