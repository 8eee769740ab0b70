"""The reset distribution of Gymnasium's LunarLander-v3 (continuous), over seeds 0..n-1.

Per observation component: min, max, mean and the 0.1/1/50/99/99.9 percentiles of
`env.reset(seed=i)`. Writes JSON to `--out` and prints a table. Needs Box2D
(`pip install -e '.[box2d]'`).

    PYTHONPATH=. python scripts/lunar_lander_v3_resets.py --seeds 10000

Measured with that command (Gymnasium 1.4.0, box2d 2.3.10; wall 4.3 s, cpu 4.2 s), over seeds
0..9999 (the observation after reset's own first step; no seed starts with a leg down):

                  min       max      mean
    px       -0.00798   0.00798  -0.00002
    py        1.39822   1.42242   1.41019
    vx       -0.80845   0.80835  -0.00209
    vy       -0.56435   0.51104  -0.03230
    theta    -0.00924   0.00926   0.00003
    omega    -0.18310   0.18313   0.00047
    leg_left  0         0         0
    leg_right 0         0         0

All lie inside redax.models.lunar_lander_v3.DOMAIN.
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
    """Min, max, mean and percentiles per component."""
    out = {}
    for j, name in enumerate(NAMES):
        col = obs[:, j].astype(float)
        row = {"min": float(col.min()), "max": float(col.max()), "mean": float(col.mean())}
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
    cols = ["min", *(f"p{q:g}" for q in PERCENTILES), "max", "mean"]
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
