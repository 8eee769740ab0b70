"""Figures with matplotlib (imported lazily): sets as 2-D slices, trajectories, game traces."""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from redax.core.dense import grid_table
from redax.core.interface import Interface

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def _pyplot() -> ModuleType:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") and not _has_display():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def slice_table(z: Interface, xvar: str, yvar: str, fixed: dict[str, float] | None = None
                ) -> np.ndarray:
    """Boolean table over the cells of (xvar, yvar) of a sink, with the other variables fixed to
    the cells containing `fixed` values, or projected out (existentially) when not given."""
    mgr = z.mgr
    fixed = fixed or {}
    pred = z.pred
    for name in z.inputs:
        if name in (xvar, yvar):
            continue
        if name in fixed:
            pred &= z.inputs[name].point_bdd(mgr, name, fixed[name], z.prec[name])
        pred = mgr.exist(mgr.bits(name), pred)
    return grid_table(mgr, pred, [(xvar, z.inputs[xvar], z.prec[xvar]),
                                  (yvar, z.inputs[yvar], z.prec[yvar])])


def _extent(z: Interface, var: str) -> tuple[float, float]:
    space = z.inputs[var]
    lo, _ = space.cell_bounds(0, z.prec[var])
    _, hi = space.cell_bounds(space.ncells(z.prec[var]) - 1, z.prec[var])
    return float(lo), float(hi)


def plot_set(z: Interface, xvar: str, yvar: str, fixed: dict[str, float] | None = None,
             ax: Axes | None = None, color: str = "tab:blue", alpha: float = 0.6,
             label: str | None = None) -> Axes:
    """Draw the cells of a sink over (xvar, yvar); returns the axes."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    table = slice_table(z, xvar, yvar, fixed)
    (x0, x1), (y0, y1) = _extent(z, xvar), _extent(z, yvar)
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap([(1, 1, 1, 0), color])
    ax.imshow(table.T.astype(int), origin="lower", extent=(x0, x1, y0, y1), cmap=cmap,
              vmin=0, vmax=1, alpha=alpha, interpolation="nearest", aspect="auto")
    if label:
        from matplotlib.patches import Patch

        handles = [h for h in getattr(ax, "_redax_handles", []) if h.get_label() != label]
        handles.append(Patch(color=color, alpha=alpha, label=label))
        setattr(ax, "_redax_handles", handles)  # noqa: B010 - not an attribute of Axes
        ax.legend(handles=handles, loc="upper right", fontsize="small")
    ax.set_xlabel(xvar)
    ax.set_ylabel(yvar)
    return ax


def plot_slices(z: Interface, xvar: str, yvar: str, slice_var: str, values: Sequence[float],
                target: Interface | None = None, path: str | None = None,
                fixed: dict[str, float] | None = None) -> Figure:
    """One panel per value of `slice_var`: the set (and the target) over (xvar, yvar), sliced
    at `fixed` values of further states (the others are projected); titles state the slice."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(values), figsize=(4 * len(values), 4), squeeze=False)
    for ax, v in zip(axes[0], values, strict=True):
        at = {**(fixed or {}), slice_var: v}
        plot_set(z, xvar, yvar, at, ax=ax, label="winning")
        if target is not None:
            plot_set(target, xvar, yvar, {k: x for k, x in at.items() if k in target.inputs},
                     ax=ax, color="tab:green", alpha=0.8, label="target")
        ax.set_title(", ".join(f"{k} = {x:.3g}" for k, x in at.items()), fontsize=9)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_trajectories(trajectories: Sequence[np.ndarray], xdim: int = 0, ydim: int = 1,
                      ax: Axes | None = None, failures: Sequence[np.ndarray] = (), **kw: object
                      ) -> Axes:
    """Draw state trajectories (arrays of shape (T, d)) projected on two dimensions."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    for t in trajectories:
        t = np.asarray(t)
        ax.plot(t[:, xdim], t[:, ydim], lw=0.8, color=kw.get("color", "black"), alpha=0.7)
        ax.plot(t[0, xdim], t[0, ydim], "o", ms=2, color="tab:orange")
    for t in failures:
        t = np.asarray(t)
        ax.plot(t[:, xdim], t[:, ydim], lw=1.2, color="tab:red")
    return ax


def plot_trace(states: Sequence[int], nodes: Sequence[int], path: str | None = None,
               title: str = "") -> Figure:
    """Winning-set size (states) and BDD nodes per game iteration, on two axes."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    it = np.arange(1, len(states) + 1)
    ax.plot(it, states, color="tab:blue", marker=".", label="states in basin")
    ax.set_xlabel("iteration")
    ax.set_ylabel("states", color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(it, nodes, color="tab:red", marker=".", label="BDD nodes")
    ax2.set_ylabel("BDD nodes", color="tab:red")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
