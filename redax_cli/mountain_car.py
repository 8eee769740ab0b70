"""Drive Gymnasium's MountainCar-v0 to the flag with a formally synthesized controller.

The state (position, velocity) is gridded; the three actions (push left, none, push right) are
the controls, each held for --period environment steps. The objective is to reach the flag,
position >= 0.5 with velocity >= 0, which is where the environment terminates. Success from
env.reset(seed=i) is that termination, before the time limit (200 steps) truncates the run.

Writes to --out: summary.json, controller.redax, winning_set.png, trajectories.png.
"""

from __future__ import annotations

import argparse

import numpy as np

from controllers.gym_tasks import terminated_success
from controllers.validate import ValidationReport
from redax.models.classic import (
    CAR_GOAL_POSITION,
    CAR_MAX_POSITION,
    CAR_MAX_SPEED,
    CAR_MIN_POSITION,
    mountain_car_box,
)
from redax.pipeline.system import Control, Reach, Solution, State
from redax_cli.gym_task import GymTask, task_main, task_parser
from redax_cli.jsondata import plain
from redax_cli.outdir import OutputFolder


def task(args: argparse.Namespace) -> GymTask:
    flag = {"position": (CAR_GOAL_POSITION, CAR_MAX_POSITION), "velocity": (0.0, CAR_MAX_SPEED)}
    return GymTask(
        env_id="MountainCar-v0",
        states=[State("position", CAR_MIN_POSITION, CAR_MAX_POSITION, bits=args.bits),
                State("velocity", -CAR_MAX_SPEED, CAR_MAX_SPEED, bits=args.bits)],
        controls=[Control("action", (0, 1, 2))],
        objective=Reach(flag), box=mountain_car_box,
        obs_to_state=lambda obs: np.asarray(obs, dtype=float),
        action=lambda c: np.array([round(c["action"])]), idle={"action": 1},
        success=terminated_success, period=args.period, figure=figures,
        extra={"flag": plain(flag)})


def figures(folder: OutputFolder, sol: Solution, report: ValidationReport) -> None:
    """The winning set over (position, velocity), and 20 runs from reset over it."""
    from redax.export.plot import _pyplot, plot_set

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    plot_set(sol.game.winning, "position", "velocity", ax=ax, color="tab:blue", alpha=0.4)
    for t in report.trajectories[:20]:
        ax.plot(t[:, 0], t[:, 1], "-", lw=0.8)
    ax.axvline(CAR_GOAL_POSITION, color="k", lw=0.8)
    ax.set(title="MountainCar-v0: winning set and 20 runs from reset(seed=i)")
    fig.savefig(folder.path("winning_set.png"), dpi=120)
    fig2, ax2 = plt.subplots(figsize=(6, 4))
    for t in report.trajectories[:20]:
        ax2.plot(t[:, 0], lw=0.8)
    ax2.axhline(CAR_GOAL_POSITION, color="k", lw=0.8)
    ax2.set(xlabel="environment step", ylabel="position")
    fig2.savefig(folder.path("trajectories.png"), dpi=120)
    plt.close("all")


def parser() -> argparse.ArgumentParser:
    """The program's flags (`--help`)."""
    return task_parser(__doc__, "out/mountain_car", bits=9, period=1)


def main(argv: list[str] | None = None) -> int:
    return task_main(parser(), task, argv)
