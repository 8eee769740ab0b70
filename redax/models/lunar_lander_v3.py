"""An identified free-flight model of Gymnasium's own LunarLander-v3 (Box2D), as points and as
an interval enclosure. Needs neither Gymnasium nor Box2D: the dynamics' constants are derived
here from those of `gymnasium/envs/box2d/lunar_lander.py`, the disturbance bound is a measured
literal (`W0`, `WP`, `WS`).

One frame (dt = 1/50 s) in the normalized observation `(px, py, vx, vy, theta, omega)`, with
main power `p` (0 or in [.5, 1]) and signed side power `s` (0 or `|s|` in [.5, 1]; Gymnasium's
continuous-action rule, `redax.models.lander_model.engine_powers`), is semi-implicit Euler:

    vx+ = vx + C p sin(th) + s cos(th) (D + D1 sin^2 th)
    vy+ = vy + E p cos(th) + s sin(th) (F + F1 sin^2 th) + G
    om+ = om + s (K0 + K1 sin^2 th)
    px+ = px + A vx+ + LX (sin th+ - sin th)
    py+ = py + B vy+ - LY (cos th+ - cos th)
    th+ = th + H om+

The lander and its two legs move as one rigid body (each leg rests at its joint limit, held
there by its motor): mass `MASS`, centre of gravity `Y_CG` above the lander's origin on its axis,
moment `MOMENT`. The main engine's impulse `13 p (4/30 + 2 d0, d1)` (body frame) acts on a line
through the lander's origin, which lies on the axis, so its nominal part has no torque. The side
engine's impulse `0.6 |s| (d0, 3 d1 + 0.4 sign s)` acts at a point 17/30 across and 14/30 up
(Gymnasium's quirk), hence the torque `s (K0 + K1 sin^2 th)`; the lander's own centre of gravity
sits `Y_LANDER - Y_CG` above the rigid body's, so its velocity also takes `om x r` (D1, F1 and
the torque part of D, F). Observed positions are the lander's origin, velocities those of its
centre of gravity `Y_LANDER` above it: hence the LX, LY terms.

Random, per frame (`d0, d1` uniform in [-1/30, 1/30], shared by both engines), and so left to
the disturbance: the main engine's thrust `13 p (4/30 + 2 d0)` is 50% to 150% of nominal and it
has a side push `13 p d1` and a torque (`d1` times the centre of gravity's distance from the
origin); the side engine's thrust is 75% to 125% of nominal, with an axial push `0.6 |s| d0`.
Also covered only by the disturbance: the legs' swing into their limits in the first 24 frames
after a reset (the motors turn them at 0.3 rad/s; their stop at the limit is the largest
residual with the engines off, omega 0.008 against 0.001 from frame 30 on), the joints'
compliance, centripetal terms, and Box2D's float32 arithmetic and the observation's float32
rounding.

`frame_box` is sound with respect to the identified model with its measured disturbance bound:
it encloses `frame` over a box with outward rounding, plus `disturbance(p, s)` per component
(`W0 + WP p + WS |s|`, from the largest residuals over 10^6 Box2D frames, times `SAFETY`;
`scripts/fit_lunar_lander_v3.py`). It is not a proof about Box2D: the bound is the largest
residual seen, and the cross-check on another 10^6 frames found none outside it. Assumptions:
free flight (no Box2D contact of the lander or a leg with the ground, episode not ended; note
that Gymnasium's leg flags can read 0 while a leg touches the terrain, so they cannot tell
free flight), no wind, gravity -10, the state within `DOMAIN` (the hull of the sampled
states, which does not mean every state of the hull was sampled), actions in Gymnasium's
continuous action space.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from redax.core.interval import Interval, cos, sin, square, stack
from redax.errors import OutOfDomainError, SpaceError

# Gymnasium's constants (lunar_lander.py).
_FPS, _SCALE, _GRAVITY = 50.0, 30.0, -10.0
_MAIN_POWER, _SIDE_POWER = 13.0, 0.6
_MAIN_Y, _SIDE_AWAY, _SIDE_HEIGHT, _SIDE_ACROSS = 4.0, 12.0, 14.0, 17.0
_LANDER_POLY = [(-14, 17), (-17, 0), (-17, -10), (17, -10), (17, 0), (14, 17)]
_LEG_AWAY, _LEG_DOWN, _LEG_W, _LEG_H = 20.0, 18.0, 2.0, 8.0
_LEG_REST = 0.4  # |joint angle| at the limit the motor holds (upper -0.4, lower +0.4)
_LANDER_DENSITY, _LEG_DENSITY = 5.0, 1.0
_SX, _SY = 600 / _SCALE / 2, 400 / _SCALE / 2  # observation scales of px and py


def _polygon_mass(vertices: Sequence[tuple[float, float]],
                  density: float) -> tuple[float, float, float]:
    """Mass, centroid y and moment about the centroid of a counterclockwise polygon (in m)."""
    area = cy = second = 0.0
    pts = [(x / _SCALE, y / _SCALE) for x, y in vertices]
    for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1], strict=True):
        cross = x0 * y1 - x1 * y0
        area += cross / 2.0
        cy += (y0 + y1) * cross / 6.0
        second += cross * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) / 12.0
    cy /= area
    mass = density * area
    return mass, cy, density * second - mass * cy * cy


_M_LANDER, Y_LANDER, _I_LANDER = _polygon_mass(_LANDER_POLY, _LANDER_DENSITY)
_HW, _HH = _LEG_W / _SCALE, _LEG_H / _SCALE
_M_LEG = _LEG_DENSITY * 4.0 * _HW * _HH
_I_LEG = _M_LEG * (_HW**2 + _HH**2) / 3.0
# A leg's centre in the lander's frame: the joint (the lander's origin) minus the leg's
# anchor (+-20/30, 18/30) turned by the joint angle (-+0.4).
_LEG_X = _LEG_AWAY / _SCALE * math.cos(_LEG_REST) + _LEG_DOWN / _SCALE * math.sin(_LEG_REST)
_LEG_Y = _LEG_AWAY / _SCALE * math.sin(_LEG_REST) - _LEG_DOWN / _SCALE * math.cos(_LEG_REST)
MASS = _M_LANDER + 2.0 * _M_LEG
Y_CG = (_M_LANDER * Y_LANDER + 2.0 * _M_LEG * _LEG_Y) / MASS
MOMENT = (
    _I_LANDER
    + _M_LANDER * (Y_LANDER - Y_CG) ** 2
    + 2.0 * (_I_LEG + _M_LEG * (_LEG_X**2 + (_LEG_Y - Y_CG) ** 2))
)

_VX, _VY, _W = _SX / _FPS, _SY / _FPS, 20.0 / _FPS  # observation per m/s, m/s, rad/s
_MAIN = _MAIN_POWER * _MAIN_Y / _SCALE / MASS  # m/s per unit main power
_SIDE = _SIDE_POWER * _SIDE_AWAY / _SCALE  # N s per unit side power
_K0 = -_SIDE * (_SIDE_HEIGHT / _SCALE - Y_CG) / MOMENT  # rad/s per unit side power
_K1 = -_SIDE * ((_SIDE_ACROSS - _SIDE_HEIGHT) / _SCALE) / MOMENT
_DELTA = Y_LANDER - Y_CG

A, B, H = 1.0 / _SX**2, 1.0 / _SY**2, 1.0 / _FPS / _W
C, E = -_MAIN * _VX, _MAIN * _VY
D, F = (_SIDE / MASS - _DELTA * _K0) * _VX, (_SIDE / MASS - _DELTA * _K0) * _VY
D1, F1 = -_DELTA * _K1 * _VX, -_DELTA * _K1 * _VY
G = _GRAVITY / _FPS * _VY
K0, K1 = _K0 * _W, _K1 * _W
LX, LY = Y_LANDER / _SX, Y_LANDER / _SY

SAFETY = 1.05
"""The factor on the largest measured residual."""
# Measured by `PYTHONPATH=. python scripts/fit_lunar_lander_v3.py --frames 1000000`: 10^6
# free-flight frames from seeds 0..8601 (87,156 with both engines off, 175,422 main only,
# 246,742 side only, 490,680 both), rounded up to 3 digits. The cross-check on another 10^6
# frames (seeds 10^7..10^7 + 8695) found 0 outside `frame_box`; the smallest margin was 3.1% of
# the half-width (py), 3.4% (vy), 4.7% (theta), 4.8% (omega).
W0 = np.array([1.23e-05, 2.48e-05, 0.00115, 0.0011, 0.000427, 0.00853])
WP = np.array([0.000402, 0.000599, 0.0393, 0.0263, 0.000877, 0.0176])
WS = np.array([1.76e-05, 1.87e-05, 0.00248, 0.000955, 0.000541, 0.0109])
"""Disturbance per component `(px, py, vx, vy, theta, omega)`: `SAFETY` times the largest
residual with both engines off (W0), and the largest excess over it per unit main (WP) and side
(WS) power (scaled up where needed to cover the frames with both engines on)."""

DOMAIN = np.array([[-0.999, 0.999], [-0.1, 2.0], [-2.5, 2.5], [-2.499, 0.983], [-3.142, 3.142],
                   [-1.867, 1.928]])
"""`(lo, hi)` per component: the hull of the fit's sampled states, rounded outward to 1e-3 (the
disturbance bound is measured there; same command)."""


def _powers(n: int, p: ArrayLike, s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """p, s as (n,) floats, checked: p and |s| each 0 or in [.5, 1] (Gymnasium's engines)."""
    pa, sa = np.asarray(p, dtype=float), np.asarray(s, dtype=float)
    for name, v, a in (("p", pa, pa), ("|s|", sa, np.abs(sa))):
        if v.shape not in ((), (n,)):
            raise SpaceError(f"engine power {name} must be a scalar or ({n},), got {v.shape}")
        bad = (a != 0.0) & ~((a >= 0.5) & (a <= 1.0))
        if bad.any():
            raise OutOfDomainError(f"engine power {name} must be 0 or in [0.5, 1], got "
                                   f"{a[bad][:3].tolist()}")
    return np.broadcast_to(pa, (n,)), np.broadcast_to(sa, (n,))


def _states(x: np.ndarray) -> np.ndarray:
    """x, checked to be (N, 6) states."""
    if x.ndim != 2 or x.shape[1] != 6:
        raise SpaceError(f"states must be (N, 6) (px, py, vx, vy, theta, omega), got {x.shape}")
    return x


def disturbance(p: ArrayLike, s: ArrayLike) -> np.ndarray:
    """The (N, 6) half-widths `W0 + WP p + WS |s|` of the disturbance under powers p, s (N,)."""
    pa, sa = _powers(np.atleast_1d(np.asarray(p)).shape[0], p, s)
    return W0 + np.multiply.outer(pa, WP) + np.multiply.outer(np.abs(sa), WS)


def frame(x: ArrayLike, p: ArrayLike, s: ArrayLike) -> np.ndarray:
    """One frame of the nominal model from (N, 6) states under powers p, s (N,)."""
    xa = _states(np.asarray(x, dtype=float))
    p, s = _powers(len(xa), p, s)
    px, py, vx, vy, th, om = xa.T
    sn, cs = np.sin(th), np.cos(th)
    sn2 = sn * sn
    vx = vx + C * p * sn + s * cs * (D + D1 * sn2)
    vy = vy + E * p * cs + s * sn * (F + F1 * sn2) + G
    om = om + s * (K0 + K1 * sn2)
    th1 = th + H * om
    px = px + A * vx + LX * (np.sin(th1) - sn)
    py = py + B * vy - LY * (np.cos(th1) - cs)
    return np.stack([px, py, vx, vy, th1, om], axis=1)


def frame_box(x: Interval, p: ArrayLike, s: ArrayLike, w: ArrayLike | None = None) -> Interval:
    """An enclosure of every successor of the boxes `x` (N, 6) under powers p, s (N,): `frame`
    in outward-rounded interval arithmetic, plus `[-w, w]` (default `disturbance(p, s)`)."""
    _states(x.lo)
    p, s = _powers(len(x.lo), p, s)
    px, py, vx, vy, th, om = (x[:, j] for j in range(6))
    sn, cs = sin(th), cos(th)
    sn2 = square(sn)
    vx = vx + C * (Interval(p) * sn) + Interval(s) * cs * (D + D1 * sn2)
    vy = vy + E * (Interval(p) * cs) + Interval(s) * sn * (F + F1 * sn2) + G
    om = om + Interval(s) * (K0 + K1 * sn2)
    th1 = th + H * om
    px = px + A * vx + LX * (sin(th1) - sn)
    py = py + B * vy - LY * (cos(th1) - cs)
    half = disturbance(p, s) if w is None else np.asarray(w, dtype=float)
    return stack([px, py, vx, vy, th1, om], axis=1) + Interval(-half, half)
