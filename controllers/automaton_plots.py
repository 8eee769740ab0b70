"""Figures of closed-loop runs of automaton objectives: trajectories over the labelled regions.

Left: the states that win from the start (projected on two state variables), the regions
(labelled boxes), the obstacles (hatched red boxes) and the trajectories. Right: one run, its
segments coloured by the automaton state they were in.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from controllers.automaton_loop import AutomatonReport
from redax.export.plot import _extent, _pyplot, plot_set
from redax.synthesis.memory import AutomatonController

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

Box2 = Sequence[Sequence[float]]


def _boxes(ax: Axes, regions: Mapping[str, Box2], obstacles: Sequence[Box2], legend: bool
           ) -> None:
    from matplotlib.patches import Rectangle

    colors = ["tab:green", "tab:purple", "tab:olive", "tab:cyan", "tab:brown"]
    for k, (name, ((x0, x1), (y0, y1))) in enumerate(regions.items()):
        c = colors[k % len(colors)]
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=True, alpha=0.25, color=c))
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.5, color=c))
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, name, ha="center", va="center", fontsize=14,
                fontweight="bold", color=c)
    for k, ((x0, x1), (y0, y1)) in enumerate(obstacles):
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="tab:red", alpha=0.6,
                               hatch="//", edgecolor="darkred",
                               label="obstacle" if k == 0 and legend else None))


def plot_automaton_runs(report: AutomatonReport, controller: AutomatonController,
                        regions: Mapping[str, Box2], obstacles: Sequence[Box2] = (),
                        xvar: str = "px", yvar: str = "py", path: str | None = None,
                        title: str = "", shown: int = 12) -> Figure:
    """Draw `shown` runs over the regions (left) and the first run coloured by automaton state
    (right); save a PNG to `path` when given. Returns the figure."""
    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(13.5, 6))
    names = list(controller.states)
    ix, iy = names.index(xvar), names.index(yvar)
    plot_set(controller.winning_set, xvar, yvar, ax=left, color="tab:blue", alpha=0.15,
             label="winning starts")
    _boxes(left, regions, obstacles, legend=True)
    labelled, _ = left.get_legend_handles_labels()
    left.legend(handles=[*getattr(left, "_redax_handles", []), *labelled], loc="upper right",
                fontsize="small")
    for t in report.trajectories[:shown]:
        left.plot(t[:, ix], t[:, iy], lw=0.6, color="black", alpha=0.5)
        left.plot(t[0, ix], t[0, iy], "o", ms=3, color="tab:orange")
    left.set_title(title or f"{report.episodes} runs ({min(shown, report.episodes)} shown)")
    _boxes(right, regions, obstacles, legend=False)
    if report.trajectories:
        t, q = report.trajectories[0], report.runs[0]
        cmap = plt.get_cmap("tab10")
        for k, name in enumerate(controller.automaton.states):
            seg = np.flatnonzero(q[1:] == k)
            for s in seg:
                right.plot(t[s:s + 2, ix], t[s:s + 2, iy], lw=1.4, color=cmap(k % 10),
                           label=name if s == seg[0] else None)
        right.plot(t[0, ix], t[0, iy], "o", ms=5, color="tab:orange", label="start")
        right.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small",
                     title="automaton state")
        right.set_title(f"run 0: {report.visits[0]} accepting visits in {report.steps[0]} steps")
    for ax in (left, right):
        ax.set_xlim(*_extent(controller.winning_set, xvar))
        ax.set_ylim(*_extent(controller.winning_set, yvar))
        ax.set_xlabel(xvar)
        ax.set_ylabel(yvar)
        ax.set_aspect("equal")
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
