"""Swing Gymnasium's Pendulum-v1 up and hold it upright, with a formally synthesized controller.

The state (theta, omega) is gridded, theta periodic; the torque box [-2, 2] is quantized to a
few values, each held for --period environment steps. The objective is reach-and-stay in the
upright box: the safety game in the box gives its invariant set Z, the reach game the states
that reach Z. Success from env.reset(seed=i), as the task has no termination: from some step
until the time limit (200 steps) the pendulum stays inside the upright box.

Writes to --out: summary.json, controller.redax, winning_set.png, trajectories.png.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from controllers.gym_tasks import stays_inside
from controllers.validate import ValidationReport
from redax.models.classic import pendulum_box
from redax.pipeline.system import Control, ReachAndStay, Solution, State
from redax_cli.flags import real, whole
from redax_cli.gym_task import GymTask, task_main, task_parser
from redax_cli.jsondata import plain
from redax_cli.outdir import OutputFolder


def angle(obs: np.ndarray) -> np.ndarray:
    """Observations (cos theta, sin theta, omega) -> states (theta, omega)."""
    obs = np.asarray(obs, dtype=float)
    return np.column_stack([np.arctan2(obs[:, 1], obs[:, 0]), obs[:, 2]])


def task(args: argparse.Namespace) -> GymTask:
    box = {"theta": (-args.theta, args.theta), "omega": (-args.omega, args.omega)}

    def upright(obs: np.ndarray) -> np.ndarray:
        x = angle(obs)
        return (np.abs(x[:, 0]) <= args.theta) & (np.abs(x[:, 1]) <= args.omega)

    return GymTask(
        env_id="Pendulum-v1",
        states=[State("theta", -math.pi, math.pi, bits=args.bits, periodic=True),
                State("omega", -8.0, 8.0, bits=args.bits)],
        controls=[Control.grid("torque", -2.0, 2.0, args.torques)],
        objective=ReachAndStay(box), box=pendulum_box, obs_to_state=angle,
        action=lambda c: np.array([c["torque"]], dtype=np.float32),
        idle={"torque": 0.0}, success=stays_inside(upright), period=args.period,
        figure=figures, extra={"upright_box": plain(box)})


def figures(folder: OutputFolder, sol: Solution, report: ValidationReport) -> None:
    """The winning set and the invariant set, and 20 runs from reset over them."""
    from redax.export.plot import _pyplot, plot_set

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    plot_set(sol.game.winning, "theta", "omega", ax=ax, color="tab:blue", alpha=0.3,
             label="reaches the upright invariant set")
    if sol.stay is not None:  # a reach-and-stay solution has one
        plot_set(sol.stay.winning, "theta", "omega", ax=ax, color="tab:green",
                 label="invariant")
    ax.legend(loc="upper right", fontsize=8)
    fig.savefig(folder.path("winning_set.png"), dpi=120)
    fig2, ax2 = plt.subplots(figsize=(6, 5))
    for t in report.trajectories[:20]:
        x = angle(t)
        ax2.plot(x[:, 0], x[:, 1], ".", ms=1.5)
    ax2.set(xlabel="theta", ylabel="omega", title="Pendulum-v1 from reset(seed=i), 20 runs")
    fig2.savefig(folder.path("trajectories.png"), dpi=120)
    plt.close("all")


def parser() -> argparse.ArgumentParser:
    """The program's flags (`--help`)."""
    p = task_parser(__doc__, "out/pendulum", bits=8, period=2)
    p.add_argument("--torques", type=whole(2, 64), default=5,
                   help="torque values, evenly spaced in [-2, 2] (default: 5)")
    p.add_argument("--theta", type=real(0.0, math.pi, open_low=True), default=0.3,
                   help="upright box |theta| <= THETA (default: 0.3)")
    p.add_argument("--omega", type=real(0.0, 8.0, open_low=True), default=1.0,
                   help="upright box |omega| <= OMEGA (default: 1.0)")
    return p


def main(argv: list[str] | None = None) -> int:
    return task_main(parser(), task, argv)
