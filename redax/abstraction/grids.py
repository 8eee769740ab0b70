"""Grids given the way SCOTS gives them: lower bound, upper bound and spacing eta.

The grid points are integer multiples of eta, `p_k = (n_l + k) eta` for k = 0 .. n - 1, with

    n_l = s_l * llround(|lb| / eta + s_l / 2),    n_u = s_u * llround(|ub| / eta - s_u / 2),
    n = n_u - n_l + 1,   s = sign(bound),   llround rounding halves away from zero,

which is SCOTS's own rounding (the points are the multiples of eta inside [lb, ub], a bound
that is a multiple of eta kept or dropped as SCOTS keeps or drops it). Each point is the centre
of a cell `[p - eta / 2, p + eta / 2]`, so the cover spans `[p_0 - eta / 2, p_{n-1} + eta / 2]`.
A periodic variable is a circle: its range must hold a whole number of cells, the first cell
centred on `lb + eta / 2`.
"""

from __future__ import annotations

import math

from redax.core.spaces import FixedCover
from redax.errors import SpaceError


def _llround(x: float) -> int:
    """C's llround: to the nearest integer, halves away from zero."""
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


def scots_points(lb: float, ub: float, eta: float, name: str = "x") -> tuple[int, int]:
    """`(n_l, n)`: the first grid point is `n_l * eta` and there are `n` of them (see the
    module docstring); `SpaceError` naming `name` for bad bounds or spacing."""
    if not (math.isfinite(lb) and math.isfinite(ub)) or not lb < ub:
        raise SpaceError(f"state {name!r} needs finite bounds lb < ub, got [{lb}, {ub}]")
    if not (math.isfinite(eta) and eta > 0):
        raise SpaceError(f"state {name!r} needs a spacing eta > 0, got {eta}")
    sl, su = _sign(lb), _sign(ub)
    n_l = sl * _llround(abs(lb) / eta + sl * 0.5)
    n_u = su * _llround(abs(ub) / eta - su * 0.5)
    if n_u < n_l:
        raise SpaceError(f"state {name!r}: no multiple of eta = {eta} lies in [{lb}, {ub}]")
    return n_l, n_u - n_l + 1


def grid_cover(lb: float, ub: float, eta: float, periodic: bool = False, name: str = "x",
               strict: bool = True) -> FixedCover:
    """The `FixedCover` whose cells are centred on the SCOTS grid points of `[lb, ub]` with
    spacing `eta` (periodic: `round((ub - lb) / eta)` cells of the circle `[lb, ub)`).

    `strict`: refuse a spacing that does not divide the range (`(ub - lb) / eta` not whole to
    1e-9), saying how it would be rounded; with `strict=False` the rounded grid is taken.
    """
    if periodic:
        if not (math.isfinite(lb) and math.isfinite(ub)) or not lb < ub:
            raise SpaceError(f"state {name!r} needs finite bounds lb < ub, got [{lb}, {ub}]")
        if not (math.isfinite(eta) and eta > 0):
            raise SpaceError(f"state {name!r} needs a spacing eta > 0, got {eta}")
        ratio = (ub - lb) / eta
        bins = max(1, round(ratio))
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            if strict:
                raise SpaceError(
                    f"periodic state {name!r}: eta = {eta} does not divide the period "
                    f"{ub - lb} ({ratio:.6g} cells); rounded, it would be {bins} cells of width "
                    f"{(ub - lb) / bins:.6g} (pass strict=False to accept that)")
        if bins % 2 and bins > 1:
            raise SpaceError(f"periodic state {name!r}: {bins} cells is odd; a periodic cover "
                             "needs an even number for its cyclic Gray code (change eta)")
        return FixedCover(lb, ub, bins, periodic=True)
    n_l, n = scots_points(lb, ub, eta, name)
    first, last = n_l * eta, (n_l + n - 1) * eta
    ratio = (ub - lb) / eta
    if strict and abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
        raise SpaceError(
            f"state {name!r}: eta = {eta} does not divide [{lb}, {ub}] ({ratio:.6g} spacings); "
            f"SCOTS rounds it to the {n} grid points {first:.6g} .. {last:.6g}, cells covering "
            f"[{first - eta / 2:.6g}, {last + eta / 2:.6g}] (pass strict=False to accept that)")
    return FixedCover(first - eta / 2, last + eta / 2, n)
