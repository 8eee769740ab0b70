"""Over-approximators: from a batch of state boxes and control points to successor boxes.

Each one maps boxes `[lo, hi]` of shape (N, d) (in the simulator's state order; periodic states
unwrapped, so `hi` may exceed the upper bound) and control points `u` of shape (N, m) to boxes
that contain the states reached after `period` simulator steps. Periodic successor components
are returned unwrapped too (any representative; the output space wraps them).

- `SoundBox(fn)`: a user box function `fn(x: Interval, u) -> Interval`, applied `period` times.
  Sound when `fn` is (build it from `redax.core.interval`).
- `GrowthBound(f, L, tau, disturbance=w, measurement=z, radius=rho)`: the SCOTS method for
  `x' = f(x, u) + d`, `|d| <= w`, sampled every `tau`: the centre follows RK4, the radius
  `r' = L(u) r + w`, i.e. `r(tau) = exp(L tau) r(0) + int_0^tau exp(L s) w ds`, or a user's
  `rho(r, u)` instead. Sound when `L(u)` bounds the Jacobian (`L_ii >= df_i/dx_i`,
  `L_ij >= |df_i/dx_j|`) on the reached region, up to the RK4 error of the centre.
- A measurement error `z` (SoundBox, GrowthBound): the controller sees `y` with `|y - x| <= z`,
  so each input box is widened by `z` before its successors are bounded.
- `Empirical(k, margin, relative)`: simulates the corners, the centre and `k` random interior
  points of each box through the black-box simulator in one batch; the bounding box of the
  successors inflated by `margin + relative * spread`. Not sound; labelled "empirical".

Held frames: `bounds_and_hull` gives, besides the end box, the hull of the boxes of the
intermediate frames `1 .. period - 1` of the hold (empty, `lo = +inf > hi = -inf`, for a
period of 1). A sample whose hull or end box leaves its spec's `hold_within` box is blocked
(`redax.abstraction.build.sample`), so a held input is allowed only where every frame of the
hold stays in that box. Frames are the simulator's own steps; what happens between two of them
is not checked.
"""

from __future__ import annotations

import collections
import itertools
from collections.abc import Callable, Iterator, Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt

from redax.core.interval import Interval
from redax.errors import SpaceError


class SystemShape(Protocol):
    """The names, bounds and periodicity of a system: all that `abstract` and the
    over-approximators that never simulate read of it (`redax.abstraction.build.Signature` is
    one; a simulator, `redax.abstraction.build.System`, adds `step`)."""

    @property
    def state_names(self) -> tuple[str, ...]: ...

    @property
    def control_names(self) -> tuple[str, ...]: ...

    @property
    def state_bounds(self) -> np.ndarray: ...

    @property
    def control_bounds(self) -> np.ndarray: ...

    @property
    def periodic(self) -> tuple[bool, ...]: ...


Disturbance = float | Sequence[float] | np.ndarray | Callable[[np.ndarray], np.ndarray]
"""A disturbance bound w: a scalar, a (d,) vector, or a function of the (N, m) controls giving
(N, d)."""


class OverApproximator(Protocol):
    """Maps state boxes and control points to successor boxes (see the module docstring)."""

    label: str
    sound: bool

    def bounds(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int, seed: int) -> tuple[np.ndarray, np.ndarray]: ...


Boxes = tuple[np.ndarray, np.ndarray]
"""A batch of boxes `(lo, hi)`, each (N, d)."""

Hull = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""`(end_lo, end_hi, hull_lo, hull_hi)`: the end boxes and the hulls of the frames before."""


class FrameApproximator(OverApproximator, Protocol):
    """An over-approximator that also bounds the intermediate frames of a hold."""

    def bounds_and_hull(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray,
                        u: np.ndarray, period: int, seed: int) -> Hull: ...


def last_frame(frames: Iterator[Boxes]) -> Boxes:
    """The box of the last of the frames 1..period."""
    return collections.deque(frames, maxlen=1)[0]


def end_and_hull(frames: Iterator[Boxes]) -> Hull:
    """`(end_lo, end_hi, hull_lo, hull_hi)` of the boxes of frames 1..period: the last box, and
    the hull of all before it (empty, +inf above -inf, when there is only one)."""
    lo, hi = next(frames)
    hull_lo, hull_hi = np.full_like(lo, np.inf), np.full_like(hi, -np.inf)
    for nlo, nhi in frames:
        np.minimum(hull_lo, lo, out=hull_lo)
        np.maximum(hull_hi, hi, out=hull_hi)
        lo, hi = nlo, nhi
    return lo, hi, hull_lo, hull_hi


def check_states(value: npt.ArrayLike, n: int, d: int, system: object, what: str) -> np.ndarray:
    """`value` as an (n, d) float array, or `SpaceError` naming the state that is NaN (or the
    shape that is wrong) in the output of `what`."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n, d):
        raise SpaceError(f"{what} returned shape {arr.shape}, not ({n}, {d}) (N boxes, d states)")
    if not np.isnan(np.add.reduce(arr, axis=None)):  # one pass: a NaN makes the sum NaN
        return arr
    bad = np.isnan(arr)  # NaN, or only inf - inf in the sum
    if bad.any():
        names = getattr(system, "state_names", None) or [f"x[{j}]" for j in range(d)]
        row, col = np.argwhere(bad)[0]
        raise SpaceError(f"{what} returned NaN for state {names[col]!r} (row {row})")
    return arr


def _measured(lo: np.ndarray, hi: np.ndarray, z: np.ndarray | float
              ) -> tuple[np.ndarray, np.ndarray]:
    """Input boxes widened by the measurement error `z`."""
    return lo - z, hi + z


def _check_error(name: str, value: float | Sequence[float] | np.ndarray) -> np.ndarray | float:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise SpaceError(f"the {name} must be finite and >= 0, got {value}")
    return arr


class FrameByFrame:
    """`bounds` and `bounds_and_hull` of an over-approximator that gives the boxes of a hold's
    frames one by one (`frames`)."""

    def frames(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int) -> Iterator[Boxes]:
        raise NotImplementedError

    def bounds(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int, seed: int) -> Boxes:
        return last_frame(self.frames(system, lo, hi, u, period))

    def bounds_and_hull(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
                        period: int, seed: int) -> Hull:
        """The end box and the hull of the intermediate frames (module docstring)."""
        return end_and_hull(self.frames(system, lo, hi, u, period))


class SoundBox(FrameByFrame):
    """A user box function `fn(x: Interval (N, d), u: ndarray (N, m)) -> Interval (N, d)` for one
    simulator step, iterated `period` times (a box of a box is still an enclosure); input boxes
    widened by the measurement error `measurement` (scalar or per state) first."""

    label = "sound-box"

    def __init__(self, fn: Callable[[Interval, np.ndarray], Interval], sound: bool = True,
                 measurement: float | np.ndarray = 0.0) -> None:
        self.fn, self.sound = fn, bool(sound)
        self.measurement = _check_error("measurement error", measurement)

    def frames(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int) -> Iterator[Boxes]:
        """The boxes of frames 1..period: the box function applied 1, 2, ... times."""
        x = Interval(*_measured(lo, hi, self.measurement))
        n, d = lo.shape
        for _ in range(period):
            x = self.fn(x, u)
            if not isinstance(x, Interval):
                raise SpaceError(f"the box function {self!r} must return an Interval, "
                                 f"got {type(x).__name__}")
            check_states(x.lo, n, d, system, f"the box function {self!r}")
            check_states(x.hi, n, d, system, f"the box function {self!r}")
            yield x.lo, x.hi

    def chunk_rows(self, d: int, m: int) -> int:
        """Boxes per sampling task when sampling runs in this process (`chunk_rows_for`)."""
        return chunk_rows_for(d, m)

    def __repr__(self) -> str:
        return f"SoundBox({getattr(self.fn, '__qualname__', self.fn)!r})"


def _expm(m: np.ndarray, terms: int = 18) -> np.ndarray:
    """exp of a batch of square matrices (..., d, d): scaling by 2^-s, Taylor series, s
    squarings, with s from each matrix's own largest absolute row sum, so that a matrix's
    exponential does not depend on the batch it comes in (matrices of one s go together)."""
    m = np.asarray(m, dtype=float)
    d = m.shape[-1]
    flat = m.reshape(-1, d, d)
    norm = np.abs(flat).sum(axis=-1).max(axis=-1, initial=0.0)
    with np.errstate(divide="ignore"):
        s = np.where(norm > 0, np.maximum(0, np.ceil(np.log2(norm)) + 1), 0).astype(np.int64)
    if len(s) and np.all(s == s[0]):
        return _expm_scaled(flat, int(s[0]), terms).reshape(m.shape)
    out = np.empty_like(flat)
    for k in np.unique(s).tolist():
        rows = np.flatnonzero(s == k)
        out[rows] = _expm_scaled(flat[rows], k, terms)
    return out.reshape(m.shape)


def _expm_scaled(m: np.ndarray, s: int, terms: int) -> np.ndarray:
    """exp of a batch (N, d, d) through exp(m / 2^s)^(2^s), the first by its Taylor series."""
    a = m / (2.0 ** s)
    eye = np.broadcast_to(np.eye(m.shape[-1]), m.shape)
    out, term = eye.copy(), eye.copy()
    for k in range(1, terms + 1):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


PEEL = 8
"""`distinct_rows` tells up to this many distinct rows apart by comparison, without sorting."""


def distinct_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`(first, inverse)` of the rows of `a` (N, ...), compared bit for bit: `a[first]` are
    the distinct rows, in order of first appearance, and `a[first][inverse]` is `a`.

    Few distinct rows (a control repeats over every state box) are peeled off one value at a
    time, while each value holds at least 1 / `PEEL` of the rows; otherwise the rows are
    grouped by a random linear hash of their bits, checked exactly (a sort of their bytes is
    the fallback)."""
    n = len(a)
    bits = np.ascontiguousarray(a, dtype=float).reshape(n, -1).view(np.int64)
    inverse = np.zeros(n, dtype=np.intp)
    if n == 0:
        return np.zeros(0, dtype=np.intp), inverse
    left = np.ones(n, dtype=bool)
    first: list[int] = []
    nxt = 0
    while len(first) < PEEL:
        same = (bits == bits[nxt]).all(axis=1)
        if PEEL * np.count_nonzero(same) < n:
            break
        inverse[same] = len(first)
        first.append(nxt)
        left &= ~same
        nxt = int(np.argmax(left))
        if not left[nxt]:
            return np.array(first, dtype=np.intp), inverse
    weights = np.random.default_rng(0).integers(1, 2**62, bits.shape[1], dtype=np.int64) | 1
    with np.errstate(over="ignore"):
        keys = (bits * weights).sum(axis=1)
    _, found, inverse = np.unique(keys, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    if not np.array_equal(bits[found][inverse], bits):  # a hash collision: sort the bytes
        rows = bits.view(np.dtype((np.void, 8 * bits.shape[1]))).ravel()
        _, found, inverse = np.unique(rows, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
    order = np.argsort(found, kind="stable")  # numbered by first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return found[order], rank[inverse]


CHUNK_BYTES = 1 << 25
"""About how much working memory one in-process sampling task of a growth bound or a box
function takes (`chunk_rows_for`)."""


def chunk_rows_for(d: int, m: int, floats_per_state: int = 24) -> int:
    """Boxes per sampling task for an in-process over-approximator of d states and m controls:
    `CHUNK_BYTES` over about `floats_per_state` floats per state (the box, its centre and
    radius, the Runge-Kutta stages and their temporaries) and the controls, a power of two in
    4096 .. 2^20. Large enough that the per-task overhead vanishes, small enough that the
    arrays stay in cache."""
    per_row = 8 * (floats_per_state * max(d, 1) + max(m, 1))
    rows = CHUNK_BYTES // per_row
    return int(min(max(4096, 1 << max(0, int(rows).bit_length() - 1)), 1 << 20))


def _expm_distinct(m: np.ndarray) -> np.ndarray:
    """`_expm` of a batch (N, d, d), computed once per distinct matrix (a growth matrix that
    depends on the control only repeats over every state box)."""
    first, inverse = distinct_rows(m)
    return np.take(_expm(m[first]), inverse, axis=0)


def _rk4(f: Callable, x: np.ndarray, u: np.ndarray, h: float, n: int) -> np.ndarray:
    """`n` classic Runge-Kutta steps of size `h`, with the floats of `x + (h / 6) * (k1 +
    2 k2 + 2 k3 + k4)` (sums formed left to right, in place: IEEE addition commutes). Each
    call of `f` gets a fresh array, which its result may alias."""
    half, sixth = 0.5 * h, h / 6.0
    for _ in range(n):
        k1 = f(x, u)
        arg = np.multiply(half, k1)
        arg += x
        k2 = f(arg, u)
        arg = np.multiply(half, k2)
        arg += x
        k3 = f(arg, u)
        arg = np.multiply(h, k3)
        arg += x
        k4 = f(arg, u)
        acc = np.multiply(2, k2)
        acc += k1
        acc += np.multiply(2, k3)
        acc += k4
        acc *= sixth
        acc += x
        x = acc
    return x


def _disturbance_gain(growth: np.ndarray, w: np.ndarray, tau: float) -> np.ndarray:
    """`int_0^tau exp(L s) w ds` for a batch (N, d, d) of L and (N, d) of w: the last column
    of `exp([[L, w], [0, 0]] tau)`."""
    n, d, _ = growth.shape
    aug = np.zeros((n, d + 1, d + 1))
    aug[:, :d, :d], aug[:, :d, d] = growth, w
    return _expm(aug * tau)[:, :d, d]


class GrowthBound(FrameByFrame):
    """SCOTS growth bound for `x' = f(x, u) + d`, `|d| <= w`, with sampling time `tau` (one
    simulator step).

    `f(x, u)` is vectorized over (N, d) states and (N, m) controls; `L(u)` returns the (N, d, d)
    (or one (d, d)) growth matrix. The centre is integrated by RK4 with `substeps` steps per
    `tau`; the radius grows as `r <- exp(L tau) r + int_0^tau exp(L s) w ds`, the solution of
    `r' = L r + w`. `disturbance` w: a scalar, a (d,) vector or a function of the (N, m)
    controls giving (N, d). `radius(r, u)`: the user's own radius after one `tau`, instead of
    `L` and `w`. `measurement` z: input boxes are widened by z (see the module docstring).
    """

    label = "growth-bound"
    sound = True

    def __init__(self, f: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 L: Callable[[np.ndarray], np.ndarray] | np.ndarray | None, tau: float,
                 substeps: int = 4, *,
                 disturbance: Disturbance = 0.0,
                 measurement: float | np.ndarray = 0.0,
                 radius: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> None:
        if not tau > 0 or int(substeps) != substeps or substeps < 1:
            raise SpaceError(f"GrowthBound needs tau > 0 and substeps >= 1, got {tau}, {substeps}")
        if (L is None) == (radius is None):
            raise SpaceError("GrowthBound needs exactly one of a growth matrix L(u) and a "
                             "radius function radius(r, u)")
        self.f, self.L, self.tau, self.substeps = f, L, float(tau), int(substeps)
        self.disturbance = disturbance if callable(disturbance) else \
            _check_error("disturbance bound", disturbance)
        self.measurement = _check_error("measurement error", measurement)
        self.radius = radius

    def _growth(self, u: np.ndarray, n: int, d: int) -> np.ndarray:
        growth = np.asarray(self.L(u) if callable(self.L) else self.L, dtype=float)
        if growth.shape == (d, d):
            growth = np.broadcast_to(growth, (n, d, d))
        if growth.shape != (n, d, d):
            raise SpaceError(f"L(u) must have shape ({n}, {d}, {d}), got {growth.shape}")
        return growth

    def _wind(self, u: np.ndarray, n: int, d: int) -> np.ndarray:
        w = self.disturbance(u) if callable(self.disturbance) else self.disturbance
        w = np.broadcast_to(np.asarray(w, dtype=float), (n, d))
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise SpaceError("the disturbance bound w(u) must be finite and >= 0")
        return w

    def frames(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int) -> Iterator[Boxes]:
        """The boxes of frames 1..period: the centre's RK4 steps widened by the radius."""
        lo, hi = _measured(lo, hi, self.measurement)
        c, r = 0.5 * (lo + hi), 0.5 * (hi - lo)
        n, d = lo.shape
        if self.radius is None:  # L(u) and w(u) depend on the control alone: once per value
            first, inverse = distinct_rows(u)
            growth = self._growth(u[first], len(first), d)
            step = np.take(_expm_distinct(growth * self.tau), inverse, axis=0)
            w = self._wind(u[first], len(first), d)
            gain = np.take(_disturbance_gain(growth, w, self.tau), inverse, axis=0) \
                if np.any(w) else 0.0

        def f(x: np.ndarray, v: np.ndarray) -> np.ndarray:
            return check_states(self.f(x, v), n, d, system, "the dynamics f(x, u)")

        for _ in range(period):
            c = _rk4(f, c, u, self.tau / self.substeps, self.substeps)
            if self.radius is None:
                r = np.einsum("nij,nj->ni", step, r)
                r += gain
            else:
                r = check_states(self.radius(r, u), n, d, system, "the radius function")
            yield np.nextafter(c - r, -np.inf), np.nextafter(c + r, np.inf)

    def chunk_rows(self, d: int, m: int) -> int:
        """Boxes per sampling task when sampling runs in this process (`chunk_rows_for`)."""
        return chunk_rows_for(d, m)

    def __repr__(self) -> str:
        return (f"GrowthBound(tau={self.tau}, substeps={self.substeps}, "
                f"disturbance={self.disturbance!r}, measurement={self.measurement!r}, "
                f"radius={getattr(self.radius, '__qualname__', None)!r})")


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
    simulates = True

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
        pts, flat, uu = self._start(system, lo, hi, u, seed)
        return self._box(system, pts, system.step(flat, uu, period))

    def bounds_and_hull(self, system, lo, hi, u, period, seed) -> Hull:
        """The end box and the hull of the intermediate frames (module docstring): the same
        points, simulated one frame at a time."""
        pts, flat, uu = self._start(system, lo, hi, u, seed)

        def frames() -> Iterator[Boxes]:
            x = flat
            for _ in range(period):
                x = np.asarray(system.step(x, uu, 1), dtype=float)
                yield self._box(system, pts, x)

        return end_and_hull(frames())

    def _start(self, system, lo, hi, u, seed) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The (N, P, d) points of each box, wrapped into the state bounds as (N P, d) rows,
        and the controls repeated for every point."""
        pts = self.points(lo, hi, np.random.default_rng(seed))
        n, p, d = pts.shape
        bounds = np.asarray(system.state_bounds, dtype=float)
        per = np.asarray(system.periodic, dtype=bool)
        flat = pts.reshape(n * p, d)
        wrapped = np.where(per, bounds[:, 0] + np.mod(flat - bounds[:, 0], bounds[:, 1]
                                                      - bounds[:, 0]), flat)
        return pts, wrapped, np.repeat(u, p, axis=0)

    def _box(self, system, pts: np.ndarray, succ: np.ndarray) -> Boxes:
        """The inflated bounding box of each box's simulated successors `succ` (N P, d)."""
        n, p, d = pts.shape
        bounds = np.asarray(system.state_bounds, dtype=float)
        per = np.asarray(system.periodic, dtype=bool)
        width = bounds[:, 1] - bounds[:, 0]
        succ = np.asarray(succ, dtype=float).reshape(n, p, d)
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
