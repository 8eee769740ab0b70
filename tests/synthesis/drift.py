"""A decomposed 2-D drift system for game-level tests, on [0, 1]^2 at `nbits` bits per axis:
px+ = px + ux (4 cells ± 1 cell), py+ likewise, ux, uy in {-1, 0, 1}; input 0 stays in its cell.
Leaving the square blocks. Built from per-cell io boxes and shared refinement."""

from __future__ import annotations

from redax import DynamicCover, EmbeddedGrid, Interface, Manager, refine_all

P = DynamicCover(0.0, 1.0)
U = EmbeddedGrid(3, -1.0, 1.0)
STATES = [("px", "px_next"), ("py", "py_next")]
CONTROL = ["ux", "uy"]


def axis(mgr: Manager, x: str, u: str, nbits: int, cells: int = 4) -> Interface:
    m = 1 << nbits
    w = 1.0 / m
    speed = cells * w
    xn = f"{x}_next"
    samples = []
    for i in range(m):
        for v in (-1.0, 0.0, 1.0):
            pad = w / 2 if v else -w / 4
            lo, hi = i * w + v * speed - pad, (i + 1) * w + v * speed + pad
            if lo < 0.0 or hi > 1.0:
                continue
            samples.append(Interface.io_box(mgr, {x: P, u: U}, {xn: P},
                                            {x: (i * w, (i + 1) * w), u: (v, v)},
                                            {xn: (lo, hi)}, bits={x: nbits, xn: nbits}))
    return refine_all(samples)


def drift(nbits: int = 5, mgr: Manager | None = None) -> tuple[Manager, list[Interface]]:
    mgr = mgr or Manager()
    for n in ("px", "px_next", "py", "py_next"):
        mgr.register(n, P)
    for n in CONTROL:
        mgr.register(n, U)
    mgr.declare("px", "px_next", bits=nbits)
    mgr.declare("py", "py_next", bits=nbits)
    return mgr, [axis(mgr, "px", "ux", nbits), axis(mgr, "py", "uy", nbits)]


def box(mgr: Manager, lo: float, hi: float, nbits: int, inner: bool = True) -> Interface:
    return Interface.box_sink(mgr, {"px": P, "py": P}, {"px": (lo, hi), "py": (lo, hi)},
                              bits={"px": nbits, "py": nbits}, inner=inner)
