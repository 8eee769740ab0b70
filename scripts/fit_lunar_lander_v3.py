"""Identify one free-flight frame of Gymnasium's LunarLander-v3 (Box2D) in the normalized
observation, and bound the rest by an interval disturbance (redax.models.lunar_lander_v3).

1. Collect `--frames` free-flight frames (episode running, and no touching Box2D contact in the
   step: Gymnasium's leg flags miss a leg on the ground when it leaves one of two terrain edges it
   touches, since EndContact clears the flag while the other contact lasts) from
   resets `seed = base + i` and random flight: actions held 1..8 frames, main off (1/3) or on
   with power uniform in [.5, 1], side off / left / right (1/3 each) with power in (.5, 1], and
   in some episodes an attitude hold on the side engines (more upright states).
2. Check the constants derived from Gymnasium's source by least squares, one component at a
   time, on the frames' observed differences.
3. The derived model's residuals: the disturbance `W0 + WP p + WS |s|` per component (largest
   residual with both engines off; largest excess per unit power with one engine; both scaled
   up until the frames with both engines are covered), times SAFETY.
4. Cross-check on `--frames` more frames from other seeds: `frame_box` of each observed state
   (a point box) must contain the observed successor; prints the count outside and the margin.

    PYTHONPATH=. python scripts/fit_lunar_lander_v3.py --frames 1000000

takes 3.6 min on one core (about 10^4 frames/s) and 1.2 GB; its output is in
redax.models.lunar_lander_v3 (W0, WP, WS, DOMAIN). `--reuse` refits the saved frames.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from typing import Any

import gymnasium as gym
import numpy as np

from redax.core.interval import Interval
from redax.models import lunar_lander_v3 as mdl
from redax.models.lander_model import engine_powers

NAMES = ("px", "py", "vx", "vy", "theta", "omega")
# Episodes end on leaving this region (normalized observation), or after MAX_FRAMES.
REGION = np.array([[-1.0, 1.0], [-0.1, 2.0], [-2.5, 2.5], [-2.5, 2.5], [-np.pi, np.pi],
                   [-2.5, 2.5]])
MAX_FRAMES = 600


def _action(rng: np.random.Generator, obs: np.ndarray, hold: float) -> np.ndarray:
    """A random continuous action; with probability `hold`, the side engine turns the lander
    upright (s > 0 turns it clockwise: K0 < 0)."""
    main = -rng.uniform(0.0, 1.0) if rng.uniform() < 1 / 3 else rng.uniform(0.0, 1.0)
    side = rng.integers(3)
    mag = rng.uniform(np.nextafter(0.5, 1.0), 1.0)
    if rng.uniform() < hold and abs(obs[4] + 0.5 * obs[5]) > 0.05:
        lateral = np.sign(obs[4] + 0.5 * obs[5]) * mag
    elif side == 0:
        lateral = rng.uniform(-0.5, 0.5)
    else:
        lateral = (1.0 if side == 1 else -1.0) * mag
    return np.array([main, lateral])


def collect(frames: int, base: int, log: bool = True) -> dict[str, np.ndarray]:
    """`frames` free-flight frames: states x, actions, successors y (float32 observations as
    float64), the frame's index in its episode, from resets seed = base, base + 1, ..."""
    env: Any = gym.make("LunarLander-v3", continuous=True).unwrapped  # game_over, world
    rng = np.random.default_rng(base)
    xs, acts, ys, ks = [], [], [], []
    n, seed = 0, base
    t0 = time.perf_counter()
    while n < frames:
        obs, _ = env.reset(seed=seed)
        seed += 1
        hold = rng.uniform() if rng.uniform() < 0.5 else 0.0
        act, left = None, 0
        for k in range(MAX_FRAMES):
            if left == 0:
                act, left = _action(rng, obs, hold), int(rng.integers(1, 9))
            left -= 1
            nxt, _, term, _, _ = env.step(act)
            # The contacts Box2D found touching at the step's start (or in its time of impact
            # phase) are the ones its solver applied in this step.
            touch = any(c.touching for c in env.world.contacts)
            free = not (term or env.game_over or touch)
            if free:
                xs.append(obs[:6])
                acts.append(act)
                ys.append(nxt[:6])
                ks.append(k)
                n += 1
            inside = (nxt[:6] >= REGION[:, 0]).all() and (nxt[:6] <= REGION[:, 1]).all()
            if not free or not inside or n >= frames:
                break
            obs = nxt
        if log and seed % 2000 == 0:
            print(f"  {n} frames, {seed - base} episodes, {time.perf_counter() - t0:.0f} s",
                  flush=True)
    env.close()
    return {"x": np.array(xs, dtype=float), "act": np.array(acts, dtype=float),
            "y": np.array(ys, dtype=float), "k": np.array(ks), "episodes": np.array(seed - base)}


def least_squares(d: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """Each component's coefficients fitted freely, next to those derived from the source."""
    x, y = d["x"], d["y"]
    p, s = engine_powers(d["act"])
    px, py, vx, vy, th, om = x.T
    sn, cs = np.sin(th), np.cos(th)
    one = np.ones_like(th)
    fits = {
        "vx": (y[:, 2] - vx, {"C": p * sn, "D": s * cs, "D1": s * sn**2 * cs}),
        "vy": (y[:, 3] - vy, {"E": p * cs, "F": s * sn, "F1": s * sn**3, "G": one}),
        "omega": (y[:, 5] - om, {"K0": s, "K1": s * sn**2}),
        "px": (y[:, 0] - px, {"A": y[:, 2], "LX": np.sin(y[:, 4]) - sn}),
        "py": (y[:, 1] - py, {"B": y[:, 3], "LY": -(np.cos(y[:, 4]) - cs)}),
        "theta": (y[:, 4] - th, {"H": y[:, 5]}),
    }
    out = {}
    for target, feats in fits.values():
        a = np.stack(list(feats.values()), axis=1)
        coef = np.linalg.lstsq(a, target, rcond=None)[0]
        for key, c in zip(feats, coef, strict=True):
            out[key] = {"derived": float(getattr(mdl, key)), "least_squares": float(c)}
    return out


def residuals(d: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Observed successor minus the derived model's, and the powers."""
    p, s = engine_powers(d["act"])
    return d["y"] - mdl.frame(d["x"], p, s), p, s


def bound(r: np.ndarray, p: np.ndarray, s: np.ndarray) -> dict[str, np.ndarray]:
    """W0, WP, WS (before SAFETY) covering |r| on every frame."""
    a = np.abs(r)
    off, main, side, both = (p == 0) & (s == 0), (p > 0) & (s == 0), (p == 0) & (s != 0), (
        p > 0) & (s != 0)
    w0 = a[off].max(axis=0)
    wp = np.maximum((a[main] - w0) / p[main, None], 0.0).max(axis=0)
    ws = np.maximum((a[side] - w0) / np.abs(s[side, None]), 0.0).max(axis=0)
    extra = a[both] - w0
    scale = extra / (np.multiply.outer(p[both], wp) + np.multiply.outer(np.abs(s[both]), ws))
    lam = np.maximum(scale.max(axis=0), 1.0)
    return {"W0": w0, "WP": wp * lam, "WS": ws * lam, "both_scale": lam,
            "counts": np.array([off.sum(), main.sum(), side.sum(), both.sum()])}


def round_up(w: np.ndarray, digits: int = 3) -> np.ndarray:
    """`w` (>= 0) rounded up to `digits` significant decimal digits."""
    w = np.asarray(w, dtype=float)
    e = 10.0 ** (np.floor(np.log10(np.where(w > 0, w, 1.0))) - (digits - 1))
    return np.where(w > 0, np.ceil(w / e * (1 + 1e-12)) * e, 0.0)


def cross_check(d: dict[str, np.ndarray], w0: np.ndarray, wp: np.ndarray,
                ws: np.ndarray) -> dict[str, object]:
    """Successors outside `frame_box` of the point box of each state, with the disturbance
    `w0 + wp p + ws |s|`, and the smallest margins (absolute, and relative to the half-width)."""
    p, s = engine_powers(d["act"])
    w = w0 + np.multiply.outer(p, wp) + np.multiply.outer(np.abs(s), ws)
    box = mdl.frame_box(Interval(d["x"], d["x"]), p, s, w=w)
    y = d["y"]
    margin = np.minimum(y - box.lo, box.hi - y)
    out = ~box.contains(y).all(axis=1)
    return {"frames": len(y), "outside": int(out.sum()),
            "outside_frame_in_episode": d["k"][out][:20].tolist(),
            "outside_per_component": (margin < 0).sum(axis=0).tolist(),
            "smallest_margin": margin.min(axis=0).tolist(),
            "smallest_margin_over_w": (margin / w).min(axis=0).tolist()}


def _literal(name: str, v: np.ndarray) -> str:
    """`v` as a Python literal for the module (4 significant digits: exact for `round_up`'s 3
    and DOMAIN's 1e-3)."""
    return f"{name} = np.array({np.vectorize(lambda c: float(f'{c:.4g}'))(v).tolist()!r})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1_000_000)
    ap.add_argument("--out", default=os.path.join(tempfile.gettempdir(), "lunar_lander_v3_fit"))
    ap.add_argument("--reuse", action="store_true", help="load the frames saved in --out")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    np.set_printoptions(precision=6, linewidth=120)
    sets = {}
    for name, base in (("fit", 0), ("check", 10_000_000)):
        path = os.path.join(args.out, f"{name}.npz")
        t0, c0 = time.perf_counter(), time.process_time()
        if args.reuse and os.path.exists(path):
            sets[name] = dict(np.load(path))
        else:
            sets[name] = collect(args.frames, base)
            np.savez(path, **sets[name])
        d = sets[name]
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(f"{name}: {len(d['x'])} frames from {int(d['episodes'])} episodes (seeds from "
              f"{base}), wall {wall:.0f} s, cpu {cpu:.0f} s")
        print("  sampled   min", d["x"].min(axis=0), "\n  sampled   max", d["x"].max(axis=0))
    fit = sets["fit"]
    ls = least_squares(fit)
    print(f"{'coef':6s} {'derived':>14s} {'least squares':>14s} {'rel diff':>10s}")
    for k, v in ls.items():
        rel = (v["least_squares"] - v["derived"]) / abs(v["derived"])
        print(f"{k:6s} {v['derived']:14.7g} {v['least_squares']:14.7g} {rel:10.2e}")
    r, p, s = residuals(fit)
    b = bound(r, p, s)
    print("frames per class (off, main, side, both):", b["counts"].tolist())
    print("max |residual|           ", np.abs(r).max(axis=0))
    th0, th1 = fit["x"][:, 4], fit["y"][:, 4]
    lever = np.stack([mdl.LX * (np.sin(th1) - np.sin(th0)), -mdl.LY * (np.cos(th1) - np.cos(th0))],
                     axis=1)
    plain = np.abs(r[:, :2] + lever).max(axis=0)
    print("  px, py without LX, LY  ", plain)
    late = fit["k"] >= 30
    print("max |residual|, off, k>=30", np.abs(r[late & (p == 0) & (s == 0)]).max(axis=0))
    w = {key: round_up(mdl.SAFETY * b[key]) for key in ("W0", "WP", "WS")}
    print("both-engine scale", b["both_scale"])
    print(f"disturbance: SAFETY {mdl.SAFETY} x the measured bound, rounded up to 3 digits:")
    for key, wk in w.items():
        print("  " + _literal(key, wk))
    lo, hi = fit["x"].min(axis=0), fit["x"].max(axis=0)
    domain = np.stack([np.floor(lo * 1000) / 1000, np.ceil(hi * 1000) / 1000], axis=1)
    print("DOMAIN (hull of the sampled states, rounded outward to 1e-3):")
    print("  " + _literal("DOMAIN", domain))
    checks = {"measured": cross_check(sets["check"], w["W0"], w["WP"], w["WS"])}
    if np.any(mdl.W0 > 0):
        checks["module"] = cross_check(sets["check"], mdl.W0, mdl.WP, mdl.WS)
    for key, chk in checks.items():
        print(f"cross-check on the second set, {key} W:")
        for item, val in chk.items():
            print(f"  {item:24s}", np.array(val) if isinstance(val, list) else val)
    with open(os.path.join(args.out, "fit.json"), "w") as f:
        json.dump({"least_squares": ls,
                   "measured": {k: np.asarray(v).tolist() for k, v in b.items()},
                   "safety": mdl.SAFETY, "disturbance": {k: v.tolist() for k, v in w.items()},
                   "domain": domain.tolist(), "cross_check": checks}, f, indent=1)


if __name__ == "__main__":
    main()
