"""SCOTS v0.2's vehicle benchmark in redax, side by side with SCOTS's published figures.

The kinematic car of SCOTS's examples/vehicle (redax.models.scots_vehicle): 51 x 51 x 35 cells, 7 x
7 inputs, tau = 0.3, SCOTS's growth bound, 15 obstacles, reach-avoid. Pipeline: every cell and
input into the decomposed interfaces F_x1, F_x2 (each reading x_i, x3, u1, u2) and F_x3
(x3, u1, u2), then the reach-avoid game Z <- Z | (cpre(Z) & S) | T with the decomposed
predecessor. SCOTS counts the winning cells outside the target (48,018); so does this program.

Writes to --out: summary.json (engine, variable order, cells, steps, wall and CPU seconds),
controller.redax, winning_set.png (the winning set projected on x1, x2). Exit code 3 when the
winning cells differ from SCOTS's 48,018.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from typing import Protocol, cast

from redax.core.bdd import ENGINES, Manager, default_engine
from redax.core.types import JSONObject
from redax.errors import SynthesisError
from redax.models.scots_vehicle import (
    GROUPS,
    SCOTS_VEHICLE,
    VEHICLE_OBSTACLES,
    VEHICLE_TARGET,
    VehicleRun,
    solve_vehicle,
)
from redax.synthesis.controller_files import save_controller
from redax_cli.flags import out_folder, whole
from redax_cli.jsondata import section
from redax_cli.outdir import OutputFolder
from redax_cli.summary import write_summary

EXIT_MISMATCH = 3
"""Exit code of a run whose winning cells differ from SCOTS's."""


def group_order(text: str) -> list[str]:
    """A comma-separated variable order: some of `GROUPS`, each at most once."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in GROUPS]
    if not names or bad or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"must name some of {','.join(GROUPS)}, each at most once, separated by commas; "
            f"got {text!r}")
    return names


group_order.__name__ = "variable order"


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--engine", choices=ENGINES, default=None,
                   help=f"BDD engine (default: $REDAX_BDD_ENGINE, else oxidd; now "
                        f"{default_engine()})")
    p.add_argument("--order", type=group_order, default=None, metavar="GROUPS",
                   help="variable groups on top of the BDD order, e.g. x1,x2,x3,u1,u2 (a state "
                        "with its next copy interleaved); the rest follow by sharing (default: "
                        "the game chooses between x3,u1,u2,x1,x2 and x1,x2,x3,u1,u2 after its "
                        "first steps, see redax.core.order_probe)")
    p.add_argument("--steps", type=whole(1), default=None,
                   help="cap on game iterations (default: run to the fixed point)")
    p.add_argument("--out", default="out/scots_vehicle", type=out_folder,
                   help="output folder for summary.json, controller.redax and winning_set.png "
                        "(default: out/scots_vehicle)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    return p.parse_args(argv)


class _Interval(Protocol):
    lb: float
    ub: float


def summary_of(run: VehicleRun, args: argparse.Namespace) -> JSONObject:
    """summary.json: the engine, the order, the cells, the game and the seconds (wall, CPU)."""
    s = run.seconds
    return {
        "system": run.problem.name,
        "engine": run.engine,
        "order": run.order,
        "order_asked": args.order,
        "variable_order": run.problem.mgr.order_record(),
        "states_total": run.problem.states_total,
        "target_cells": run.target_cells,
        "avoid_cells": run.avoid_cells,
        "winning_cells": run.winning_cells,
        "winning_with_target": run.winning_with_target,
        "game_steps": run.steps,
        "fixed_point": run.game.fixed_point,
        "sound": bool(run.game.sound),
        "bdd_nodes": run.game.winning.nodes,
        "dynamics_nodes": int(sum(c.nodes for c in run.interfaces.values())),
        "abstraction_seconds": s["abstraction"],
        "abstraction_cpu_seconds": s["abstraction_cpu"],
        "synthesis_seconds": s["synthesis"],
        "synthesis_cpu_seconds": s["synthesis_cpu"],
        "whole_seconds": s["abstraction"] + s["synthesis"],
        "whole_cpu_seconds": s["abstraction_cpu"] + s["synthesis_cpu"],
        "scots": dict(SCOTS_VEHICLE),
        "matches_scots": run.winning_cells == SCOTS_VEHICLE["winning_cells"],
    }


def table(summary: Mapping[str, object]) -> str:
    """The side-by-side table of SCOTS's figures and this run's."""
    sc = section(summary["scots"])
    rows = [("", "SCOTS v0.2", f"redax ({summary['engine']})"),
            ("winning cells (outside the target)", f"{sc['winning_cells']:,}",
             f"{summary['winning_cells']:,}"),
            ("winning cells (with the target)", "-", f"{summary['winning_with_target']:,}"),
            ("game steps", "-", f"{summary['game_steps']}"
             + ("" if summary["fixed_point"] else " (capped)"))]
    for stage in ("abstraction", "synthesis", "whole"):
        rows.append((f"{stage} s (wall / CPU)", f"{sc[stage + '_seconds']:.2f}",
                     f"{summary[stage + '_seconds']:.2f} / "
                     f"{summary[stage + '_cpu_seconds']:.2f}"))
    width = max(len(r[0]) for r in rows)
    lines = [f"{a:<{width}}  {b:>10}  {c:>16}" for a, b, c in rows]
    order = summary["order"]
    if not isinstance(order, list):
        raise TypeError(f"the summary's order {order!r} is no list")
    lines.append(f"variable order: {', '.join(order)} (top first)")
    return "\n".join(lines)


def figure(path: str, run: VehicleRun) -> None:
    """The winning set projected on (x1, x2): each cell shaded by the share of its headings x3
    that win (blank: none), the target and the obstacles."""
    import numpy as np
    from matplotlib.patches import Patch, Rectangle

    from redax.core.dense import grid_table
    from redax.export.plot import _pyplot

    plt = _pyplot()
    problem, win = run.problem, run.game.winning
    table = grid_table(problem.mgr, win.pred,
                       [(x, problem.states[x], problem.bits[x]) for x in ("x1", "x2", "x3")])
    share = np.where(table.any(axis=2), table.mean(axis=2), np.nan)
    # the position spaces are intervals [lb, ub]
    cover = cast(_Interval, problem.states["x1"]), cast(_Interval, problem.states["x2"])
    fig, ax = plt.subplots(figsize=(6.4, 6))
    image = ax.imshow(share.T, origin="lower", cmap="Blues", vmin=0.0, vmax=1.0,
                      extent=(cover[0].lb, cover[0].ub, cover[1].lb, cover[1].ub),
                      interpolation="nearest")
    fig.colorbar(image, ax=ax, shrink=0.8, label="share of headings x3 that win")
    for a, b, c, d in VEHICLE_OBSTACLES:
        ax.add_patch(Rectangle((a, c), b - a, d - c, color="0.25"))
    (a, b), (c, d) = VEHICLE_TARGET
    ax.add_patch(Rectangle((a, c), b - a, d - c, fill=False, edgecolor="tab:red", lw=1.5))
    ax.legend(handles=[Patch(color="0.25", label="obstacles"),
                       Patch(fill=False, edgecolor="tab:red", label="target")],
              loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize="small")
    ax.set(xlabel="x1 (position)", ylabel="x2 (position)",
           title=f"SCOTS vehicle, winning set on (x1, x2): {run.winning_cells:,} cells "
                 f"outside the target, {run.steps} steps")
    ax.title.set_fontsize(9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    with OutputFolder(args.out) as folder:
        run = solve_vehicle(Manager(backend=args.engine), args.order, steps=args.steps,
                            progress=not args.no_progress)
        summary = summary_of(run, args)
        if run.game.controller is None:
            raise SynthesisError(f"the game gave no controller ({run.game.reason})")
        save_controller(folder.path("controller.redax"), run.game.controller,
                        system=run.problem.name, engine=run.engine, order=run.order,
                        game_steps=run.steps, period=run.problem.period,
                        sound=summary["sound"], winning_cells=run.winning_cells,
                        abstraction=next(iter(run.interfaces.values())).meta)
        write_summary(folder, summary)
        if not args.no_figures:
            figure(folder.path("winning_set.png"), run)
        files = folder.publish()
    print(table(summary))
    print("files", ", ".join(files))
    expected = SCOTS_VEHICLE["winning_cells"]
    if run.winning_cells != expected:
        why = "" if run.game.fixed_point else f" (the game stopped at --steps {args.steps})"
        print(f"FAILED: redax won {run.winning_cells:,} cells outside the target, SCOTS v0.2 "
              f"{expected:,}{why}", file=sys.stderr)
        return EXIT_MISMATCH
    return 0
