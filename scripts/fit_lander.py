"""Fit the paper's near-linear one-frame lander model to the pymunk simulator by least squares.

Model (paper, appendix "Lunar Lander"; u1 = main power, u2 = signed side power)::

    px+ = px + a vx                       vx+ = vx + c u1 sin(th) + d u2 cos(th)
    py+ = py + b vy                       vy+ = vy + e u1 cos(th) + f u2 sin(th) + g
    th+ = th + h om                       om+ = om + k u2

States are drawn uniformly from the paper's region of interest and actions uniformly from
``[-1, 1]^2`` (so u1 is 0 half of the time, u2 is 0 half of the time); each equation is fitted
separately on one simulated frame. Usage: ``python scripts/fit_lander.py [--samples 200000]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from envs import REGION, LanderSimulator, action_to_paper

PAPER = {"a": 0.01031, "b": 0.0225, "c": -0.0539, "d": 0.0106, "e": 0.0359, "f": 0.00707,
         "g": -0.0267, "h": 0.05, "k": -0.05598}


def fit(samples: int, seed: int = 0) -> tuple[dict[str, float], dict[str, float]]:
    """Return the fitted coefficients and the RMS residual of each equation."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(REGION[:, 0], REGION[:, 1], size=(samples, 6))
    act = rng.uniform(-1.0, 1.0, size=(samples, 2))
    nxt = LanderSimulator().step(x, act, steps=1)
    u1, u2 = action_to_paper(act)
    px, py, vx, vy, th, om = x.T
    delta = nxt - x
    ones = np.ones(samples)
    equations = {
        "px": (["a"], np.stack([vx], axis=1), delta[:, 0]),
        "py": (["b"], np.stack([vy], axis=1), delta[:, 1]),
        "vx": (["c", "d"], np.stack([u1 * np.sin(th), u2 * np.cos(th)], axis=1), delta[:, 2]),
        "vy": (["e", "f", "g"], np.stack([u1 * np.cos(th), u2 * np.sin(th), ones], axis=1),
               delta[:, 3]),
        "theta": (["h"], np.stack([om], axis=1), delta[:, 4]),
        "omega": (["k"], np.stack([u2], axis=1), delta[:, 5]),
    }
    coef: dict[str, float] = {}
    rms: dict[str, float] = {}
    for eq, (names, design, target) in equations.items():
        sol, *_ = np.linalg.lstsq(design, target, rcond=None)
        coef.update(zip(names, sol.tolist(), strict=True))
        rms[eq] = float(np.sqrt(np.mean((design @ sol - target) ** 2)))
    return coef, rms


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    coef, rms = fit(args.samples, args.seed)
    print(f"{'coef':<6}{'fitted':>12}{'paper':>12}{'ratio':>8}")
    for name, paper in PAPER.items():
        print(f"{name:<6}{coef[name]:>12.5f}{paper:>12.5f}{coef[name] / paper:>8.3f}")
    print("RMS residual per equation: "
          + ", ".join(f"{eq} {value:.2e}" for eq, value in rms.items()))


if __name__ == "__main__":
    main()
