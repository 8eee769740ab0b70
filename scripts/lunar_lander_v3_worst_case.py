"""Can a controller that is sound for LunarLander-v3's measured disturbance land from a reset?

Two measurements, side by side:

1. The identified model's worst case (`redax.models.lunar_lander_v3`). A sound game lets the
   disturbance pick its worst value on every frame. With the main engine at full power and the
   lander level (the most upward push there is), the vertical speed still changes by

       dvy = E + G - (W0 + WP)[vy]     per frame (normalized units),

   which is negative: the engine's random thrust factor reaches 50% of nominal, and half the
   main engine is less than the weight. So from every reset the worst case falls until it
   touches down; this part flies that lower bound from each of the resets of seeds 0..n-1 to
   py = 0 and reports the least touchdown speed (m/s), with the measured bound and with the
   engine's dispersion alone (thrust factor 0.5, no residual).
2. Box2D's tolerance: the lander, level and with its legs at their limits, dropped onto the pad
   at a set vertical speed with the engines off, over several seeds. Reported per speed: how
   many came to rest (+100) and how many crashed (hull contact, -100), and the measured speed
   on the frame before the first leg contact.

If the least worst-case touchdown speed exceeds the fastest level touchdown Box2D survives, no
reset lies in the winning set of any game that is sound for the model with its bound.
Needs Box2D (`pip install -e '.[box2d]'`):

    PYTHONPATH=. python scripts/lunar_lander_v3_worst_case.py --seeds 10000

Measured with that command (Gymnasium 1.4.0, box2d 2.3.10): full main power gives at worst
dvy = -0.00746 per frame, 2.80 m/s^2 downward (-0.00336, 1.26 m/s^2, for the dispersion
alone); the least worst-case touchdown speed over the 10,000 resets is 7.23 m/s (4.86 m/s for
the dispersion alone). Level drops came to rest on all 5 seeds up to 2.00 m/s and crashed on all
5 from 2.25 m/s (wall 6 s, cpu 3 s).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import gymnasium as gym
import numpy as np
from lunar_lander_v3_resets import resets

from redax.models import lunar_lander_v3 as v3

VY_PER_MS = (400 / 30 / 2) / 50
"""Normalized vertical speed per m/s (Gymnasium's VIEWPORT_H / SCALE / 2 / FPS)."""
ENGINES_OFF = np.array([-1.0, 0.0])


def worst_dvy(dispersion_only: bool = False) -> float:
    """The largest worst-case change of vy per frame: full main power, level, no side engine."""
    if dispersion_only:
        return 0.5 * v3.E + v3.G
    return v3.E + v3.G - (v3.W0[3] + v3.WP[3])


def touchdown_speed(py: float, vy: float, dvy: float) -> float:
    """The speed (m/s) at py = 0 of `vy+ = vy + dvy, py+ = py + B vy+` from (py, vy)."""
    if dvy >= 0.0:
        raise ValueError(f"dvy = {dvy} >= 0: the worst case need not come down")
    while py > 0.0:
        vy += dvy
        py += v3.B * vy
    return -vy / VY_PER_MS


def drop(env: gym.Env, speed: float, seed: int) -> tuple[str, float]:
    """The outcome ('rest', 'crash' or 'running') of a level drop onto the pad at `speed` m/s,
    and the lander's measured vertical speed on the frame before the first leg contact."""
    env.reset(seed=seed)
    u = env.unwrapped
    bodies = [u.lander, *u.legs]
    gravity = u.world.gravity
    u.world.gravity = (0.0, 0.0)
    for _ in range(120):  # the legs' motors turn them into their limits; the hull is held level
        for b in bodies:
            b.linearVelocity = (0.0, 0.0)
        u.lander.angularVelocity, u.lander.angle = 0.0, 0.0
        env.step(ENGINES_OFF)
    u.world.gravity = gravity
    foot = min((b.transform * p)[1] for b in u.legs for f in b.fixtures for p in f.shape.vertices)
    dy = foot - (u.helipad_y + 0.002)
    for b in bodies:
        b.position = (b.position[0], b.position[1] - dy)
        b.linearVelocity, b.angularVelocity = (0.0, -speed), 0.0
    before, touched = speed, False
    for _ in range(1000):
        touched = touched or any(leg.ground_contact for leg in u.legs)
        if not touched:
            before = -float(u.lander.linearVelocity[1])
        _, _, terminated, truncated, _ = env.step(ENGINES_OFF)
        if terminated or truncated:
            return ("crash" if u.game_over else "rest"), before
    return "running", before


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10_000, help="resets for part 1")
    ap.add_argument("--drops", type=int, default=5, help="seeds per drop speed in part 2")
    ap.add_argument("--out", default=os.path.join(tempfile.gettempdir(),
                                                  "lunar_lander_v3_worst_case.json"))
    args = ap.parse_args()
    t0, c0 = time.perf_counter(), time.process_time()
    obs = resets(args.seeds).astype(float)
    report: dict[str, object] = {"seeds": args.seeds}
    for label, only in (("measured bound", False), ("dispersion alone", True)):
        dvy = worst_dvy(only)
        speeds = [touchdown_speed(py, vy, dvy) for py, vy in obs[:, 1:4:2]]
        least = float(min(speeds))
        print(f"{label:17s} worst dvy {dvy:+.5f}/frame ({dvy / VY_PER_MS * 50:+.2f} m/s^2), "
              f"least worst-case touchdown over {args.seeds} resets {least:.2f} m/s")
        report[label] = {"dvy_per_frame": dvy, "least_touchdown_m_s": least}
    env = gym.make("LunarLander-v3", continuous=True)
    drops = {}
    print(f"{'drop m/s':>9s} {'rest':>5s} {'crash':>6s} {'measured m/s':>13s}")
    for speed in np.arange(0.5, 3.51, 0.25):
        runs = [drop(env, float(speed), s) for s in range(args.drops)]
        rest = sum(r == "rest" for r, _ in runs)
        crash = sum(r == "crash" for r, _ in runs)
        measured = float(np.mean([v for _, v in runs]))
        print(f"{speed:9.2f} {rest:5d} {crash:6d} {measured:13.2f}")
        drops[f"{speed:.2f}"] = {"rest": rest, "crash": crash, "measured_m_s": measured}
    env.close()
    report["drops"] = drops
    print(f"wall {time.perf_counter() - t0:.0f} s, cpu {time.process_time() - c0:.0f} s")
    with open(args.out, "w") as f:
        json.dump(report, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
