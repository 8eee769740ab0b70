"""Figures of closed-loop runs: trajectories over the winning set (matplotlib, via
redax.export.plot).

The winning set is drawn projected on two state variables (a cell of the plane is shaded when
some winning cell projects onto it, `E others. W`), or as the slice through `fixed` values;
successful runs are black, failed ones red, starts orange.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

from controllers.validate import ValidationReport
from redax import ControllerError, MemorylessController
from redax.export.plot import plot_set, plot_trajectories

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def plot_validation(report: ValidationReport, controller: MemorylessController,
                    xvar: str | None = None, yvar: str | None = None,
                    fixed: dict[str, float] | None = None, path: str | None = None,
                    ax: Axes | None = None, title: str | None = None) -> Axes:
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
        fig = cast("Figure", ax.figure)  # the axes of a figure (a subfigure's do not save)
        fig.savefig(path, dpi=120)
        import matplotlib.pyplot as plt

        plt.close(fig)
    return ax


def plot_landings(report: ValidationReport, pad: tuple[float, float] = (-0.2, 0.2),
                  ground: float = 0.0, path: str | None = None, ax: Axes | None = None,
                  title: str | None = None) -> Axes:
    """Lunar-lander flights `(px, py)` (the first two state columns) with the ground at
    `py = ground` and the pad drawn; landed runs black, the others red, starts orange; the
    legend counts each termination reason. Save a PNG to `path` when given."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5))
    failed = {f.episode for f in report.failures}
    ok = [t for i, t in enumerate(report.trajectories) if i not in failed]
    plot_trajectories(ok, 0, 1, ax=ax, failures=[f.trajectory for f in report.failures])
    lo = min([ground - 0.1] + [float(t[:, 1].min()) for t in report.trajectories])
    ax.axhspan(lo, ground, color="0.6", alpha=0.5, label="ground")
    ax.plot(pad, (ground, ground), color="gold", lw=5, label="pad")
    counts: dict[str, int] = {}
    for r in report.reasons:
        counts[str(r)] = counts.get(str(r), 0) + 1
    ax.plot([], [], color="black", label="landed / succeeded")
    ax.plot([], [], color="tab:red", label="failed")
    ax.set_xlabel("px (normalized)")
    ax.set_ylabel("py (normalized; 0 = feet on the ground)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or "flights from env.reset()", fontsize=10)
    ax.text(0.01, 0.01, f"{report.successes}/{report.episodes} succeeded: {counts}",
            transform=ax.transAxes, fontsize=8, va="bottom")
    if path:
        fig = cast("Figure", ax.figure)  # the axes of a figure (a subfigure's do not save)
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return ax
