"""Models of two of Gymnasium's classic-control tasks (pure math: numpy and redax.core.interval).

Pendulum-v1 (state (theta, omega), theta = 0 upright, dt = 0.05, torque u in [-2, 2]):

    omega+ = clip(omega + (3 g / (2 l) sin(theta) + 3 / (m l^2) u) dt, -8, 8),
    theta+ = theta + omega+ dt,                 g = 10, m = l = 1.

MountainCar-v0 (state (position, velocity), action a in {0, 1, 2}):

    velocity+ = clip(velocity + (a - 1) 0.001 - 0.0025 cos(3 position), -0.07, 0.07),
    position+ = clip(position + velocity+, -1.2, 0.6),
    velocity+ = 0 where position+ = -1.2 and velocity+ < 0.

These are the environments' own update rules, in their order of operations; `*_step` runs them on
batches, `*_box` encloses them over boxes with outward-rounded interval arithmetic, so an
abstraction built with `*_box` is sound for the environments themselves (tests compare both
with Gymnasium step by step).
"""

from __future__ import annotations

import numpy as np

from redax.core.interval import Interval, cos, monotone, sin, stack

PENDULUM_DT = 0.05
PENDULUM_MAX_SPEED = 8.0
PENDULUM_MAX_TORQUE = 2.0
_GRAVITY_GAIN = 3 * 10.0 / (2 * 1.0)
_TORQUE_GAIN = 3.0 / (1.0 * 1.0**2)

CAR_FORCE = 0.001
CAR_GRAVITY = 0.0025
CAR_MAX_SPEED = 0.07
CAR_MIN_POSITION = -1.2
CAR_MAX_POSITION = 0.6
CAR_GOAL_POSITION = 0.5


def _clip(x: Interval, lo: float, hi: float) -> Interval:
    return monotone(lambda a: np.clip(a, lo, hi), x)


def pendulum_step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """One Pendulum-v1 step of (N, 2) states under (N, 1) torques (theta left unwrapped)."""
    th, om = x[:, 0], x[:, 1]
    torque = np.clip(u[:, 0], -PENDULUM_MAX_TORQUE, PENDULUM_MAX_TORQUE)
    om = np.clip(om + (_GRAVITY_GAIN * np.sin(th) + _TORQUE_GAIN * torque) * PENDULUM_DT,
                 -PENDULUM_MAX_SPEED, PENDULUM_MAX_SPEED)
    return np.stack([th + om * PENDULUM_DT, om], axis=1)


def pendulum_box(x: Interval, u: np.ndarray) -> Interval:
    """Enclosure of `pendulum_step` over the boxes `x` (N, 2)."""
    th, om = x[:, 0], x[:, 1]
    torque = np.clip(u[:, 0], -PENDULUM_MAX_TORQUE, PENDULUM_MAX_TORQUE)
    accel = (sin(th) * _GRAVITY_GAIN + Interval(_TORQUE_GAIN * torque)) * PENDULUM_DT
    om = _clip(om + accel, -PENDULUM_MAX_SPEED, PENDULUM_MAX_SPEED)
    return stack([th + om * PENDULUM_DT, om], axis=1)


def mountain_car_step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """One MountainCar-v0 step of (N, 2) states under (N, 1) actions in {0, 1, 2}."""
    pos, vel = x[:, 0], x[:, 1]
    vel = np.clip(vel + (u[:, 0] - 1) * CAR_FORCE + np.cos(3 * pos) * (-CAR_GRAVITY),
                  -CAR_MAX_SPEED, CAR_MAX_SPEED)
    pos = np.clip(pos + vel, CAR_MIN_POSITION, CAR_MAX_POSITION)
    vel = np.where((pos == CAR_MIN_POSITION) & (vel < 0), 0.0, vel)
    return np.stack([pos, vel], axis=1)


def mountain_car_box(x: Interval, u: np.ndarray) -> Interval:
    """Enclosure of `mountain_car_step` over the boxes `x` (N, 2): where the position may hit
    the left wall, the velocity's box also holds the 0 the wall sets."""
    pos, vel = x[:, 0], x[:, 1]
    vel = _clip(vel + Interval((u[:, 0] - 1) * CAR_FORCE) + cos(pos * 3.0) * (-CAR_GRAVITY),
                -CAR_MAX_SPEED, CAR_MAX_SPEED)
    pos = _clip(pos + vel, CAR_MIN_POSITION, CAR_MAX_POSITION)
    wall = pos.lo <= CAR_MIN_POSITION
    vel = Interval(np.where(wall, np.minimum(vel.lo, 0.0), vel.lo),
                   np.where(wall, np.maximum(vel.hi, 0.0), vel.hi))
    return stack([pos, vel], axis=1)
