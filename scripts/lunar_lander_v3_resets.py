"""The reset distribution of Gymnasium's LunarLander-v3 (continuous), over seeds 0..n-1.

Per observation component: min, max and the 0.1/1/50/99/99.9 percentiles of
`env.reset(seed=i)`. Writes JSON to `--out` and prints a table. Needs Box2D
(`pip install -e '.[box2d]'`).

    PYTHONPATH=. python scripts/lunar_lander_v3_resets.py --seeds 10000
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import gymnasium as gym
import numpy as np

NAMES = ("px", "py", "vx", "vy", "theta", "omega", "leg_left", "leg_right")
PERCENTILES = (0.1, 1.0, 50.0, 99.0, 99.9)


def resets(n: int) -> np.ndarray:
    """The (n, 8) first observations of seeds 0..n-1."""
    env = gym.make("LunarLander-v3", continuous=True)
    obs = np.empty((n, 8), dtype=np.float32)
    for i in range(n):
        obs[i] = env.reset(seed=i)[0]
    env.close()
    return obs


def summary(obs: np.ndarray) -> dict[str, dict[str, float]]:
    """Min, max and percentiles per component."""
    out = {}
    for j, name in enumerate(NAMES):
        col = obs[:, j].astype(float)
        row = {"min": float(col.min()), "max": float(col.max())}
        row.update({f"p{q:g}": float(np.percentile(col, q)) for q in PERCENTILES})
        out[name] = row
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10_000)
    ap.add_argument(
        "--out", default=os.path.join(tempfile.gettempdir(), "lunar_lander_v3_resets.json")
    )
    args = ap.parse_args()
    t0, c0 = time.perf_counter(), time.process_time()
    obs = resets(args.seeds)
    table = summary(obs)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    cols = ["min", *(f"p{q:g}" for q in PERCENTILES), "max"]
    print(f"{'':10s}" + "".join(f"{c:>11s}" for c in cols))
    for name, row in table.items():
        print(f"{name:10s}" + "".join(f"{row[c]:11.5f}" for c in cols))
    print(f"seed 0: {np.round(obs[0, :6], 4).tolist()}")
    print(f"{args.seeds} resets: wall {wall:.1f} s, cpu {cpu:.1f} s")
    with open(args.out, "w") as f:
        json.dump({"seeds": args.seeds, "summary": table, "seed0": obs[0].tolist()}, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
