"""Over-approximators: from a batch of state boxes and control points to successor boxes.

Each one maps boxes `[lo, hi]` of shape (N, d) (in the simulator's state order; periodic states
unwrapped, so `hi` may exceed the upper bound) and control points `u` of shape (N, m) to boxes
that contain the states reached after `period` simulator steps. Periodic successor components
are returned unwrapped too (any representative; the output space wraps them).

- `SoundBox(fn)`: a user box function `fn(x: Interval, u) -> Interval`, applied `period` times.
  Sound when `fn` is (build it from `redax.interval`).
- `GrowthBound(f, L, tau)`: the SCOTS method for `x' = f(x, u)` sampled every `tau`: the centre
  follows RK4, the radius `r' = L(u) r`, i.e. `r(tau) = exp(L tau) r(0)`. Sound when `L(u)`
  bounds the Jacobian (`L_ii >= df_i/dx_i`, `L_ij >= |df_i/dx_j|`) on the reached region, up
  to the RK4 error of the centre.
- `Empirical(k, margin, relative)`: simulates the corners, the centre and `k` random interior
  points of each box through the black-box simulator in one batch; the bounding box of the
  successors inflated by `margin + relative * spread`. Not sound; labelled "empirical".
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from redax.errors import SpaceError
from redax.interval import Interval


class OverApproximator(Protocol):
    """Maps state boxes and control points to successor boxes (see the module docstring)."""

    label: str
    sound: bool

    def bounds(self, system: Any, lo: np.ndarray, hi: np.ndarray, u: np.ndarray, period: int,
               seed: int) -> tuple[np.ndarray, np.ndarray]: ...


class SoundBox:
    """A user box function `fn(x: Interval (N, d), u: ndarray (N, m)) -> Interval (N, d)` for one
    simulator step, iterated `period` times (a box of a box is still an enclosure)."""

    label = "sound-box"

    def __init__(self, fn: Callable[[Interval, np.ndarray], Interval], sound: bool = True
                 ) -> None:
        self.fn, self.sound = fn, bool(sound)

    def bounds(self, system, lo, hi, u, period, seed):
        x = Interval(lo, hi)
        for _ in range(period):
            x = self.fn(x, u)
        return x.lo, x.hi

    def __repr__(self) -> str:
        return f"SoundBox({getattr(self.fn, '__qualname__', self.fn)!r})"


def _expm(m: np.ndarray, terms: int = 18) -> np.ndarray:
    """exp of a batch of square matrices (..., d, d): scaling, Taylor series, squaring."""
    norm = np.abs(m).sum(axis=-1).max(initial=0.0)
    s = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0 else 0
    a = m / (2.0 ** s)
    eye = np.broadcast_to(np.eye(m.shape[-1]), m.shape)
    out, term = eye.copy(), eye.copy()
    for k in range(1, terms + 1):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def _expm_distinct(m: np.ndarray) -> np.ndarray:
    """`_expm` of a batch (N, d, d), computed once per distinct matrix (a growth matrix that
    depends on the control only repeats over every state box). Matrices are grouped by a
    random linear hash of their bits, checked exactly (the void-key sort is the fallback)."""
    flat = np.ascontiguousarray(m, dtype=float).reshape(len(m), -1)
    weights = np.random.default_rng(0).integers(1, 2**62, flat.shape[1], dtype=np.int64) | 1
    with np.errstate(over="ignore"):
        keys = (flat.view(np.int64) * weights).sum(axis=1)
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    if not np.array_equal(flat[first][inverse], flat):  # a hash collision: sort the bytes
        rows = flat.view(np.dtype((np.void, flat.itemsize * flat.shape[1]))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
    return _expm(m[first])[inverse]


def _rk4(f: Callable, x: np.ndarray, u: np.ndarray, h: float, n: int) -> np.ndarray:
    for _ in range(n):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


class GrowthBound:
    """SCOTS growth bound for `x' = f(x, u)` with sampling time `tau` (one simulator step).

    `f(x, u)` is vectorized over (N, d) states and (N, m) controls; `L(u)` returns the (N, d, d)
    (or one (d, d)) growth matrix. The centre is integrated by RK4 with `substeps` steps per
    `tau`; the radius grows as `r <- exp(L tau) r`.
    """

    label = "growth-bound"
    sound = True

    def __init__(self, f: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 L: Callable[[np.ndarray], np.ndarray], tau: float, substeps: int = 4) -> None:
        if not tau > 0 or int(substeps) != substeps or substeps < 1:
            raise SpaceError(f"GrowthBound needs tau > 0 and substeps >= 1, got {tau}, {substeps}")
        self.f, self.L, self.tau, self.substeps = f, L, float(tau), int(substeps)

    def bounds(self, system, lo, hi, u, period, seed):
        c, r = 0.5 * (lo + hi), 0.5 * (hi - lo)
        growth = np.asarray(self.L(u), dtype=float)
        d = lo.shape[1]
        if growth.shape == (d, d):
            growth = np.broadcast_to(growth, (len(lo), d, d))
        if growth.shape != (len(lo), d, d):
            raise SpaceError(f"L(u) must have shape ({len(lo)}, {d}, {d}), got {growth.shape}")
        step = _expm_distinct(growth * self.tau)
        for _ in range(period):
            c = _rk4(self.f, c, u, self.tau / self.substeps, self.substeps)
            r = np.einsum("nij,nj->ni", step, r)
        return np.nextafter(c - r, -np.inf), np.nextafter(c + r, np.inf)

    def __repr__(self) -> str:
        return f"GrowthBound(tau={self.tau}, substeps={self.substeps})"


def _wrapdiff(d: np.ndarray, period: np.ndarray) -> np.ndarray:
    """Representative of `d` modulo `period` in [-period/2, period/2]."""
    return d - period * np.round(d / period)


class Empirical:
    """Bounding box of simulated successors of corners, centre and `k` interior points per box,
    inflated by `margin` (absolute, scalar or per state) plus `relative` times its own width.

    With `corners=False` the 2^d corners are skipped (for high dimensions, where they cost too
    much). With `axes=2` the 2d points `c +- r_j e_j` (centre c, half-widths r) are simulated
    too and the box also contains the linearized image `f(c) +- sum_j max(|f(c + r_j e_j) -
    f(c)|, |f(c - r_j e_j) - f(c)|)`, the exact image box of an affine map (and smooth from box
    to box, so the BDDs stay small); `axes=1` uses the d points `c + r_j e_j` only. Periodic
    successors are unwrapped next to the box centre's successor before taking the bounding box.
    """

    label = "empirical"
    sound = False

    def __init__(self, k: int = 8, margin: float | np.ndarray = 0.0, relative: float = 0.0,
                 corners: bool = True, axes: int = 0) -> None:
        if (int(k) != k or k < 0 or relative < 0 or np.any(np.asarray(margin) < 0)
                or axes not in (0, 1, 2)):
            raise SpaceError(f"Empirical needs k >= 0, non-negative margins and axes in 0, 1, 2; "
                             f"got {k}, {margin}, {relative}, {axes}")
        self.k, self.margin, self.relative = int(k), margin, float(relative)
        self.corners, self.axes = bool(corners), int(axes)

    def points_per_box(self, d: int) -> int:
        """How many points are simulated per box of d states."""
        return 1 + (1 << d if self.corners else 0) + self.axes * d + self.k

    def points(self, lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The (N, P, d) points simulated for each box: centre first, then the axis points
        (c + r_j e_j for all j, then c - r_j e_j), the corners and k random points."""
        n, d = lo.shape
        parts = [0.5 * (lo + hi)[:, None, :]]
        if self.axes:
            step = np.eye(d)[None] * (0.5 * (hi - lo))[:, None, :]
            parts += [parts[0] + step, parts[0] - step][: self.axes]
        if self.corners:
            pattern = np.array(list(itertools.product((0.0, 1.0), repeat=d)))
            parts.append(lo[:, None, :] + pattern[None] * (hi - lo)[:, None, :])
        if self.k:
            t = rng.uniform(0.0, 1.0, (n, self.k, d))
            parts.append(lo[:, None, :] + t * (hi - lo)[:, None, :])
        return np.concatenate(parts, axis=1)

    def bounds(self, system, lo, hi, u, period, seed):
        rng = np.random.default_rng(seed)
        pts = self.points(lo, hi, rng)
        n, p, d = pts.shape
        bounds = np.asarray(system.state_bounds, dtype=float)
        per = np.asarray(system.periodic, dtype=bool)
        width = bounds[:, 1] - bounds[:, 0]
        flat = pts.reshape(n * p, d)
        wrapped = np.where(per, bounds[:, 0] + np.mod(flat - bounds[:, 0], width), flat)
        succ = np.asarray(system.step(wrapped, np.repeat(u, p, axis=0), period), dtype=float)
        succ = succ.reshape(n, p, d)
        if per.any():  # unwrap next to the centre's successor, itself placed next to the centre
            centre = pts[:, 0, :]
            ref = centre + _wrapdiff(succ[:, 0, :] - centre, width)
            unwrapped = ref[:, None, :] + _wrapdiff(succ - ref[:, None, :], width)
            succ = np.where(per, unwrapped, succ)
        slo, shi = succ.min(axis=1), succ.max(axis=1)
        if self.axes:
            dev = np.abs(succ[:, 1:1 + self.axes * d, :] - succ[:, :1, :])  # (N, axes d, d)
            half = (dev[:, :d] if self.axes == 1 else np.maximum(dev[:, :d], dev[:, d:]))
            half = half.sum(axis=1)
            slo = np.minimum(slo, succ[:, 0, :] - half)
            shi = np.maximum(shi, succ[:, 0, :] + half)
        pad = np.asarray(self.margin, dtype=float) + self.relative * (shi - slo)
        return slo - pad, shi + pad

    def __repr__(self) -> str:
        return (f"Empirical(k={self.k}, margin={self.margin}, relative={self.relative}, "
                f"corners={self.corners}, axes={self.axes})")
