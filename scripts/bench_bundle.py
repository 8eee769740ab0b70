"""Size and load time of saved controllers in the JSON format (version 1) and the binary one (2).

Usage: ``python scripts/bench_bundle.py FILE... [--repeat 3] [--out results.json]``, e.g. the
controllers of ``python scripts/dubins.py --bits 7 --out /tmp/d7`` and ``--bits 9 --out /tmp/d9``.
Each controller is written in both formats side by side (beside it, as ``NAME.v1.redax`` and
``NAME.v2.redax``); each file is then loaded `repeat` times into a fresh manager (the best wall
time is reported, with its CPU time), and both loads are checked to give the same functions,
compared in one manager (two managers may list the same nodes in another order).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from redax.files.persist import read_bundle, write_bundle
from redax.synthesis.controller_files import load_controller


def timed_load(path: Path, repeat: int) -> tuple[float, float, object]:
    """(best wall seconds, its CPU seconds, the controller) of `load_controller(path)`."""
    best = (float("inf"), 0.0, None)
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        ctrl = load_controller(path)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        if wall < best[0]:
            best = (wall, cpu, ctrl)
    return best


def bench(path: Path, repeat: int) -> dict:
    """Write `path`'s bundle in both formats, and time their writing and loading."""
    mgr, bundle = read_bundle(path)
    row: dict = {"file": str(path), "nodes_allowed": mgr.dag_size(bundle.roots["allowed"]),
                 "nodes_all_roots": len(mgr.node_table(bundle.roots).var)}
    loaded = []
    for version in (1, 2):
        out = path.with_suffix(f".v{version}.redax")
        wall, cpu = time.perf_counter(), time.process_time()
        write_bundle(out, mgr, bundle, version=version)
        write_wall, write_cpu = time.perf_counter() - wall, time.process_time() - cpu
        load_wall, load_cpu, ctrl = timed_load(out, repeat)
        loaded.append((ctrl.mgr, {"allowed": ctrl.allowed,
                                  **{f"l{k}": z for k, z in enumerate(ctrl.levels)}}))
        row[f"v{version}"] = {"bytes": os.path.getsize(out), "write_s": round(write_wall, 3),
                              "write_cpu_s": round(write_cpu, 3), "load_s": round(load_wall, 3),
                              "load_cpu_s": round(load_cpu, 3)}
    (mgr1, roots1), (mgr2, roots2) = loaded
    if mgr1.from_node_table(mgr2.node_table(roots2)) != roots1:  # in one manager: as functions
        raise SystemExit(f"{path}: the two formats loaded different BDDs")
    row["size_ratio"] = round(row["v1"]["bytes"] / row["v2"]["bytes"], 1)
    row["load_speedup"] = round(row["v1"]["load_s"] / row["v2"]["load_s"], 1)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", type=Path, nargs="+", help="saved controllers (either format)")
    ap.add_argument("--repeat", type=int, default=3, help="loads per file; the best is kept")
    ap.add_argument("--out", type=Path, default=None, help="also write the rows as JSON here")
    args = ap.parse_args()
    rows = [bench(f, args.repeat) for f in args.files]
    print(f"{'file':40} {'nodes':>8} {'v1 bytes':>11} {'v2 bytes':>10} {'ratio':>6} "
          f"{'v1 load s (cpu)':>16} {'v2 load s (cpu)':>16}")
    for r in rows:
        v1, v2 = r["v1"], r["v2"]
        print(f"{r['file']:40} {r['nodes_all_roots']:>8,} {v1['bytes']:>11,} {v2['bytes']:>10,} "
              f"{r['size_ratio']:>6} {v1['load_s']:>8} ({v1['load_cpu_s']:>5}) "
              f"{v2['load_s']:>8} ({v2['load_cpu_s']:>5})")
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
