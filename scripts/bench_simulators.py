"""Throughput of the batched simulators: simulated steps per second, ``N * steps / seconds``.

Usage: ``python scripts/bench_simulators.py [--out results.json] [--sizes 1 1000 100000]``.
Each measurement runs one ``step(states, controls, steps)`` call from random states in the
simulator's ``state_bounds`` with random admissible controls, after one warm-up call (which
also builds the lander's pymunk space for that ``N``; the build time is reported separately).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from envs import DubinsSimulator, LanderSimulator, Simulator

# frames per call for each batch size: keep every measurement around a second or less
STEPS = {
    "dubins": {1: 20_000, 1000: 2_000, 100_000: 50},
    "lander": {1: 5_000, 1000: 500, 100_000: 10},
}


def measure(sim: Simulator, n: int, steps: int, seed: int = 0) -> dict[str, float]:
    """Time ``sim.step`` on ``n`` random states for ``steps`` steps."""
    rng = np.random.default_rng(seed)
    lo, hi = sim.state_bounds[:, 0], sim.state_bounds[:, 1]
    states = rng.uniform(lo, hi, size=(n, lo.size))
    controls = rng.uniform(sim.control_bounds[:, 0], sim.control_bounds[:, 1],
                           size=(n, sim.control_bounds.shape[0]))
    start = time.perf_counter()
    sim.step(states, controls, 1)  # warm-up (and pymunk space construction)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    sim.step(states, controls, steps)
    seconds = time.perf_counter() - start
    return {"n": n, "steps": steps, "seconds": seconds, "first_call_seconds": setup,
            "steps_per_second": n * steps / seconds}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the results as JSON here")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 1000, 100_000])
    args = parser.parse_args(argv)
    sims = {"dubins": DubinsSimulator(), "lander": LanderSimulator()}
    rows = []
    for name, sim in sims.items():
        for n in args.sizes:
            steps = STEPS[name].get(n, max(10, 1_000_000 // max(n, 1) // 10))
            rows.append({"simulator": name, **measure(sim, n, steps)})
    print(f"{'simulator':<10}{'N':>9}{'steps':>8}{'seconds':>10}{'steps/s':>14}"
          f"{'first call s':>14}")
    for r in rows:
        print(f"{r['simulator']:<10}{r['n']:>9}{r['steps']:>8}{r['seconds']:>10.3f}"
              f"{r['steps_per_second']:>14.3e}{r['first_call_seconds']:>14.3f}")
    if args.out is not None:
        payload = {"machine": platform.platform(), "python": platform.python_version(),
                   "results": rows}
        args.out.write_text(json.dumps(payload, indent=2) + "\n")


if __name__ == "__main__":
    main()
