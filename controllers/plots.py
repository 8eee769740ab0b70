"""Figures of closed-loop runs: trajectories over the winning set (matplotlib, via redax.plot).

The winning set is drawn projected on two state variables (a cell of the plane is shaded when
some winning cell projects onto it, `E others. W`), or as the slice through `fixed` values;
successful runs are black, failed ones red, starts orange.
"""

from __future__ import annotations

from typing import Any

from controllers.validate import ValidationReport
from redax import ControllerError, MemorylessController
from redax.plot import plot_set, plot_trajectories


def plot_validation(report: ValidationReport, controller: MemorylessController,
                    xvar: str | None = None, yvar: str | None = None,
                    fixed: dict[str, float] | None = None, path: str | None = None,
                    ax: Any = None, title: str | None = None) -> Any:
    """Draw the report's trajectories over the controller's winning set on (xvar, yvar)
    (default: the first two states); save a PNG to `path` when given. Returns the axes."""
    names = list(controller.states)
    xvar = names[0] if xvar is None else xvar
    yvar = names[1] if yvar is None else yvar
    for v in (xvar, yvar):
        if v not in names:
            raise ControllerError(f"{v!r} is not a state of the controller {names}")
    ax = plot_set(controller.winning_set, xvar, yvar, fixed, ax=ax, color="tab:blue",
                  alpha=0.35, label="winning set")
    failed = {f.episode for f in report.failures}
    ok = [t for i, t in enumerate(report.trajectories) if i not in failed]
    plot_trajectories(ok, names.index(xvar), names.index(yvar), ax=ax,
                      failures=[f.trajectory for f in report.failures])
    ax.set_title(title or f"{report.successes}/{report.episodes} runs reached the target")
    if path:
        ax.figure.savefig(path, dpi=120)
        import matplotlib.pyplot as plt

        plt.close(ax.figure)
    return ax
