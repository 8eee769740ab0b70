"""Balance Gymnasium's CartPole-v1, unmodified, from its own resets with a synthesized controller.

The controller holds each action (push left, push right) for --period environment steps. Its
state is (v, theta, omega), with v = x_dot + C omega and C = 4 l / 3 = 2/3: the velocity of the
cart's point p = x + C theta, which the pole's angle drives (p'' ~ g theta) while the push
nearly cancels from it. The abstraction encloses CartPole's own Euler step with interval
arithmetic (`redax.models.cartpole`), sound for the environment; the game is the safety game of
the box |v| <= --v-max, |theta| <= 12 degrees, |omega| <= --omega-max, checked on every held
frame, to its fixed point.

What this guarantees: from a state whose cell is winning, every frame of the episode keeps
|theta| <= 12 degrees, |v| <= V and |omega| <= W, forever. The position is not a state of the
game: p moves by tau v per frame, so within the 500-frame time limit |p| <= |p_0| + 500 tau V,
and |x| = |p - C theta| <= |p_0| + 500 tau V + C 12 degrees. From the environment's resets
(|x_0|, |theta_0| <= 0.05, so |p_0| <= 0.05 (1 + C)) and V = 0.2 that is at most 2.22 < 2.4:
a winning reset start reaches the time limit. Success from env.reset(seed=i) is that
truncation at 500 steps with no termination.

Writes to --out: summary.json, controller.redax, winning_set.png, trajectories.png.
"""

from __future__ import annotations

import argparse

import numpy as np

from controllers import ValidationReport, survived
from redax.models.cartpole import (
    TAU,
    THETA_THRESHOLD,
    X_THRESHOLD,
    C,
    cartpole_vto_box,
)
from redax.pipeline.system import Component, Control, Safety, Solution, State
from redax_cli.flags import real, whole
from redax_cli.gym_task import GymTask, run_task, task_parser
from redax_cli.jsondata import section
from redax_cli.outdir import OutputFolder

EPISODE_FRAMES = 500
"""CartPole-v1's time limit."""
RESET_HALF_WIDTH = 0.05
"""CartPole-v1 resets every state uniformly in [-0.05, 0.05]."""


def observe(obs: np.ndarray) -> np.ndarray:
    """Observations (N, 4) (x, x_dot, theta, theta_dot) -> states (v, theta, omega)."""
    obs = np.asarray(obs, dtype=float).reshape(-1, 4)
    return np.column_stack([obs[:, 1] + C * obs[:, 3], obs[:, 2], obs[:, 3]])


def env_state(z: np.ndarray) -> np.ndarray:
    """A state (v, theta, omega) as the environment's state with p = 0 (x = -C theta)."""
    v, theta, omega = np.asarray(z, dtype=float).reshape(3)
    return np.array([-C * theta, v - C * omega, theta, omega])


def position_bound(v_max: float) -> float:
    """The bound on |x| over the episode from a reset start with (v, theta, omega) winning."""
    p0 = RESET_HALF_WIDTH * (1.0 + C)
    return p0 + EPISODE_FRAMES * TAU * v_max + C * THETA_THRESHOLD


def task(args: argparse.Namespace) -> GymTask:
    T, V, W = THETA_THRESHOLD, args.v_max, args.omega_max
    safe = {"v": (-V, V), "theta": (-T, T), "omega": (-W, W)}
    bound = position_bound(V)
    return GymTask(
        env_id="CartPole-v1",
        states=[State("v", -V, V, bits=args.v_bits), State("theta", -T, T, bits=args.bits),
                State("omega", -W, W, bits=args.bits)],
        controls=[Control("action", (0, 1))],
        components=[Component(("theta", "omega"), ("theta", "omega", "action")),
                    Component(("v",), ("v", "theta", "omega", "action"))],
        objective=Safety(safe), box=cartpole_vto_box, obs_to_state=observe,
        action=lambda c: np.array([round(c["action"])]), idle={"action": 0},
        success=survived, period=args.period, to_env_state=env_state, figure=figures,
        controller_meta={"actions": [{"input": {"action": float(a)}, "action": [a]}
                                     for a in (0, 1)],
                         "observation_to_state": "v = x_dot + (2/3) theta_dot, theta, "
                                                 "theta_dot (redax_cli.cartpole.observe)"},
        extra={"safe_box": {k: [float(lo), float(hi)] for k, (lo, hi) in safe.items()},
               "guarantee": {
            "game": "safety of (v, theta, omega) on every frame, forever (fixed point)",
            "position": f"|x| <= |p0| + {EPISODE_FRAMES} tau V + C theta_max over the episode",
            "x_bound_from_reset": round(bound, 4), "x_threshold": X_THRESHOLD,
            "assumptions": [
                "the interval enclosure of CartPole-v1's Euler step (redax.models.cartpole), "
                "widened by 1e-12 per frame for float64 rounding",
                "observations within 1e-6 of the state (float32)",
                "starts from env.reset(): |x|, |x_dot|, |theta|, |theta_dot| <= 0.05",
                f"the {EPISODE_FRAMES}-step time limit (x is bounded until then, not after)"]}})


def figures(folder: OutputFolder, sol: Solution, report: ValidationReport) -> None:
    """The winning set at v = 0 over (theta, omega), and 20 runs from reset."""
    from redax.export.plot import _pyplot, plot_set

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    plot_set(sol.game.winning, "theta", "omega", fixed={"v": 0.0}, ax=ax, color="tab:blue",
             alpha=0.4)
    for t in report.trajectories[:20]:
        ax.plot(t[:, 2], t[:, 3], "-", lw=0.5)
    ax.set(title="CartPole-v1: winning set at v = 0, 20 runs from reset(seed=i)")
    fig.savefig(folder.path("winning_set.png"), dpi=120)
    fig2, ax2 = plt.subplots(figsize=(6, 4))
    for t in report.trajectories[:20]:
        ax2.plot(t[:, 0], lw=0.8)
    ax2.axhline(X_THRESHOLD, color="k", lw=0.8)
    ax2.axhline(-X_THRESHOLD, color="k", lw=0.8)
    ax2.set(xlabel="environment step", ylabel="cart position x")
    fig2.savefig(folder.path("trajectories.png"), dpi=120)
    plt.close("all")


def parser() -> argparse.ArgumentParser:
    """The program's flags (`--help`)."""
    p = task_parser(__doc__, "out/cartpole", bits=7, period=3)
    p.set_defaults(overapprox="sound")
    p.add_argument("--v-bits", type=whole(2, 14), default=6,
                   help="bits of v = x_dot + C omega (default: 6; --bits is for theta, omega)")
    p.add_argument("--v-max", type=real(0.0, open_low=True), default=0.2,
                   help="the safe |v| (default: 0.2; the position bound over 500 frames needs "
                        "0.05 (1 + C) + 10 V + C 12 degrees < 2.4, V < 0.2177)")
    p.add_argument("--omega-max", type=real(0.0, open_low=True), default=2.5,
                   help="the safe |theta_dot| (default: 2.5)")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.overapprox != "sound":
        p.error("--overapprox empirical cannot sample CartPole: the game's state (v, theta, "
                "omega) is not the environment's")
    if position_bound(args.v_max) >= X_THRESHOLD:
        p.error(f"--v-max {args.v_max} gives |x| <= {position_bound(args.v_max):.3f} over "
                f"{EPISODE_FRAMES} frames, not below {X_THRESHOLD}")
    summary = run_task(task(args), args)
    return 0 if section(summary["from_reset"])["successes"] else 3
