"""A model of Gymnasium's CartPole-v1 (pure math: numpy and redax.core.interval, no gymnasium).

The environment's state is (x, x_dot, theta, theta_dot); an action a in {0, 1} pushes the cart
with F = -10 N or +10 N for one step of tau = 0.02 s, by explicit Euler from the old state:

    temp      = (F + m_p l theta_dot^2 sin theta) / M
    theta_acc = (g sin theta - cos theta temp) / (l (4/3 - m_p cos^2 theta / M))
    x_acc     = temp - m_p l theta_acc cos theta / M
    x += tau x_dot,  x_dot += tau x_acc,  theta += tau theta_dot,  theta_dot += tau theta_acc

with g = 9.8, m_p = 0.1, M = 1.1, l = 0.5. `cartpole_step` runs exactly these operations (it
equals `env.step` bit for bit).

The abstraction uses the coordinates (p, v, theta, omega) with p = x + C theta, v = x_dot + C
omega and C = 4 l / 3 (`to_pv`, `from_pv`). In them the Euler step is

    p += tau v,   v += tau G(theta, omega, F),   theta += tau omega,   omega += tau theta_acc,
    G = (4/3)(1 - cos theta) temp / D + g sin theta (4/3 - m_p cos theta / M) / D,
    D = 4/3 - m_p cos^2 theta / M,

the same map (x_acc + C theta_acc = G is an identity), in which the force nearly cancels from
v: the cart's point p is a double integrator driven by the pole's angle (G ~ g theta), so v
stays small and smooth while x_dot swings by 10 N at every push. `cartpole_pv_box` encloses
the step over boxes of (p, v, theta, omega) with outward-rounded interval arithmetic, widened by
`ROUNDING` for the environment's own float64 rounding (its terms are below 100 in the domains
used, so its rounding errors are far below 1e-12).
"""

from __future__ import annotations

import numpy as np

from redax.core.interval import Interval, cos, monotone, sin, square, stack

GRAVITY = 9.8
MASS_CART = 1.0
MASS_POLE = 0.1
TOTAL_MASS = MASS_POLE + MASS_CART
LENGTH = 0.5
POLEMASS_LENGTH = MASS_POLE * LENGTH
FORCE_MAG = 10.0
TAU = 0.02
X_THRESHOLD = 2.4
THETA_THRESHOLD = 12 * 2 * np.pi / 360
C = 4.0 * LENGTH / 3.0
"""p = x + C theta, v = x_dot + C omega."""
ROUNDING = 1e-12
"""Absolute widening per step and state for the environment's float64 rounding."""


def force(u: np.ndarray) -> np.ndarray:
    """The force of actions (0: -10 N, 1: +10 N), as the environment picks it."""
    return np.where(np.asarray(u) == 1, FORCE_MAG, -FORCE_MAG)


def cartpole_step(s: np.ndarray, u: np.ndarray) -> np.ndarray:
    """One CartPole-v1 step of (N, 4) states (x, x_dot, theta, theta_dot) under (N, 1) actions,
    in the environment's order of operations."""
    x, x_dot, theta, theta_dot = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
    f = force(u[:, 0])
    costheta, sintheta = np.cos(theta), np.sin(theta)
    temp = (f + POLEMASS_LENGTH * np.square(theta_dot) * sintheta) / TOTAL_MASS
    thetaacc = (GRAVITY * sintheta - costheta * temp) / (
        LENGTH * (4.0 / 3.0 - MASS_POLE * np.square(costheta) / TOTAL_MASS))
    xacc = temp - POLEMASS_LENGTH * thetaacc * costheta / TOTAL_MASS
    return np.stack([x + TAU * x_dot, x_dot + TAU * xacc, theta + TAU * theta_dot,
                     theta_dot + TAU * thetaacc], axis=1)


def to_pv(s: np.ndarray) -> np.ndarray:
    """Environment states (N, 4) (x, x_dot, theta, theta_dot) -> (p, v, theta, omega)."""
    s = np.asarray(s, dtype=float)
    return np.column_stack([s[:, 0] + C * s[:, 2], s[:, 1] + C * s[:, 3], s[:, 2], s[:, 3]])


def from_pv(z: np.ndarray) -> np.ndarray:
    """(p, v, theta, omega) (N, 4) -> environment states (x, x_dot, theta, theta_dot)."""
    z = np.asarray(z, dtype=float)
    return np.column_stack([z[:, 0] - C * z[:, 2], z[:, 1] - C * z[:, 3], z[:, 2], z[:, 3]])


def cartpole_pv_step(z: np.ndarray, u: np.ndarray) -> np.ndarray:
    """One step in (p, v, theta, omega) (through the environment's own step)."""
    return to_pv(cartpole_step(from_pv(z), u))


def _pad(x: Interval) -> Interval:
    return Interval(x.lo - ROUNDING, x.hi + ROUNDING)


def _reciprocal(x: Interval) -> Interval:
    """1 / x for intervals of positive numbers."""
    return monotone(lambda a: 1.0 / a, x, increasing=False)


def pole_box(theta: Interval, omega: Interval, f: np.ndarray) -> tuple[Interval, Interval]:
    """Enclosures of (temp, theta_acc) over boxes of (theta, omega), forces `f` (points)."""
    st, ct = sin(theta), cos(theta)
    temp = (Interval(f) + square(omega) * st * POLEMASS_LENGTH) * (1.0 / TOTAL_MASS)
    d = (square(ct) * (-MASS_POLE / TOTAL_MASS)) + 4.0 / 3.0
    inv_ld = _reciprocal(d * LENGTH)
    return temp, (st * GRAVITY - ct * temp) * inv_ld


def cartpole_pv_box(z: Interval, u: np.ndarray) -> Interval:
    """Enclosure of `cartpole_pv_step` over the boxes `z` (N, 4) of (p, v, theta, omega)."""
    p, v, theta, omega = z[:, 0], z[:, 1], z[:, 2], z[:, 3]
    f = force(u[:, 0])
    st, ct = sin(theta), cos(theta)
    temp, thetaacc = pole_box(theta, omega, f)
    d = (square(ct) * (-MASS_POLE / TOTAL_MASS)) + 4.0 / 3.0
    inv_d = _reciprocal(d)
    g = (_one_minus_cos(theta) * temp * (4.0 / 3.0) + st * GRAVITY * (
        ct * (-MASS_POLE / TOTAL_MASS) + 4.0 / 3.0)) * inv_d
    return stack([_pad(p + v * TAU), _pad(v + g * TAU), _pad(theta + omega * TAU),
                  _pad(omega + thetaacc * TAU)], axis=1)


def _one_minus_cos(theta: Interval) -> Interval:
    """1 - cos theta = 2 sin^2(theta / 2), enclosed without the cancellation of 1 - cos."""
    return square(sin(theta * 0.5)) * 2.0


def cartpole_box(s: Interval, u: np.ndarray) -> Interval:
    """Enclosure of `cartpole_step` over boxes of (x, x_dot, theta, theta_dot)."""
    x, x_dot, theta, theta_dot = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
    f = force(u[:, 0])
    temp, thetaacc = pole_box(theta, theta_dot, f)
    xacc = temp - thetaacc * cos(theta) * (POLEMASS_LENGTH / TOTAL_MASS)
    return stack([_pad(x + x_dot * TAU), _pad(x_dot + xacc * TAU),
                  _pad(theta + theta_dot * TAU), _pad(theta_dot + thetaacc * TAU)], axis=1)


def cartpole_vto_box(z: Interval, u: np.ndarray) -> Interval:
    """Enclosure of one step of (v, theta, omega) over boxes `z` (N, 3) (p is left out: it
    only integrates v, p+ = p + tau v)."""
    v, theta, omega = z[:, 0], z[:, 1], z[:, 2]
    f = force(u[:, 0])
    st, ct = sin(theta), cos(theta)
    temp, thetaacc = pole_box(theta, omega, f)
    inv_d = _reciprocal((square(ct) * (-MASS_POLE / TOTAL_MASS)) + 4.0 / 3.0)
    g = (_one_minus_cos(theta) * temp * (4.0 / 3.0) + st * GRAVITY * (
        ct * (-MASS_POLE / TOTAL_MASS) + 4.0 / 3.0)) * inv_d
    return stack([_pad(v + g * TAU), _pad(theta + omega * TAU),
                  _pad(omega + thetaacc * TAU)], axis=1)
