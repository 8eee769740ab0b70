"""The lunar lander's identified free-flight model, as points and as a sound interval enclosure.

One frame (dt = 1/50 s) of the environment's pymunk physics in free flight, in the normalized
state `(px, py, vx, vy, theta, omega)`, with main power `p` (0 or in [.5, 1]) and signed side
power `s` (0 or `|s|` in [.5, 1]), is semi-implicit Euler (velocities first, then positions):

    vx+ = vx + C p sin(theta) + D s cos(theta)           px+ = px + A vx+
    vy+ = vy + E p cos(theta) + F s sin(theta) + G       py+ = py + B vy+
    omega+ = omega + s (K0 + K1 sin^2(theta))            theta+ = theta + H omega+

The coefficients follow from Gymnasium's lunar-lander constants (SCALE 30, FPS 50, engine powers
13 and 0.6, engine offsets 4, 12, 14 and 17 px, gravity -10) and the paper's square hull of
34 x 34 px and density 5. The main engine's impulse passes through the centre of gravity (no
torque); the side engine's lever arm gives the torque `s (K0 + K1 sin^2 theta)`, since the
engine sits 14 px up but 17 px across (a quirk Gymnasium keeps).

`lander_box` encloses `period` frames of this model over boxes with outward rounding plus
`MODEL_PAD` per frame and state (pymunk evaluates the same arithmetic in world units, in another
order: about 1e-16 apart). It is sound with respect to this identified model, and so for the
environment while it flies (no ground contact); `tests/envs` checks it against pymunk.
"""

from __future__ import annotations

import numpy as np

from redax.core.interval import Interval, cos, sin, square, stack

_SCALE, _FPS = 30.0, 50.0
_MASS = 5.0 * (34.0 / _SCALE) ** 2
_MOMENT = _MASS * 2.0 * (34.0 / _SCALE) ** 2 / 12.0
_VX, _VY, _W = (600 / _SCALE / 2) / _FPS, (400 / _SCALE / 2) / _FPS, 20.0 / _FPS
_MAIN = 13.0 * (4.0 / _SCALE) / _MASS  # velocity change per unit main power (world units)
_SIDE = 0.6 * (12.0 / _SCALE) / _MASS  # per unit side power
_TORQUE = 0.6 * (12.0 / _SCALE) / _MOMENT / _SCALE  # angular velocity change per px of lever

A = (1.0 / _FPS) / _VX / (600 / _SCALE / 2)
B = (1.0 / _FPS) / _VY / (400 / _SCALE / 2)
H = (1.0 / _FPS) / _W
C, D = -_MAIN * _VX, _SIDE * _VX
E, F, G = _MAIN * _VY, _SIDE * _VY, -10.0 / _FPS * _VY
K0, K1 = -_TORQUE * 14.0 * _W, -_TORQUE * 3.0 * _W

MODEL_PAD = 1e-12
"""Absolute widening of every state per frame (covers pymunk's rounding of the same model)."""


def engine_powers(actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Actions `(main, lateral)` (N, 2) -> main power p and signed side power s (Gymnasium's
    continuous-action rule: main on iff main > 0, side on iff |lateral| > 0.5)."""
    main, lateral = actions[:, 0], actions[:, 1]
    p = np.where(main > 0.0, (np.clip(main, 0.0, 1.0) + 1.0) * 0.5, 0.0)
    s = np.where(np.abs(lateral) > 0.5, np.clip(np.abs(lateral), 0.5, 1.0), 0.0)
    return p, np.sign(lateral) * s


def powers_to_action(p: np.ndarray | float, s: np.ndarray | float) -> np.ndarray:
    """Engine powers -> an action `(main, lateral)` giving them (the inverse of
    `engine_powers`): `main = 2p - 1` (-1 for p = 0), `lateral = sign(s) max(|s|, .5+)`, where
    `.5+` is the float just above .5 (the side engine is off at exactly .5)."""
    p, s = np.asarray(p, dtype=float), np.asarray(s, dtype=float)
    main = np.where(p == 0.0, -1.0, 2.0 * p - 1.0)
    lateral = np.sign(s) * np.maximum(np.abs(s), np.nextafter(0.5, 1.0))
    return np.stack(np.broadcast_arrays(main, lateral), axis=-1)


def lander_frame(x: np.ndarray, p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """One frame of the model from (N, 6) states under powers p, s (N,)."""
    px, py, vx, vy, th, om = x.T
    vx = vx + C * p * np.sin(th) + D * s * np.cos(th)
    vy = vy + E * p * np.cos(th) + F * s * np.sin(th) + G
    om = om + s * (K0 + K1 * np.sin(th) ** 2)
    return np.stack([px + A * vx, py + B * vy, vx, vy, th + H * om, om], axis=1)


def lander_frame_box(x: Interval, p: np.ndarray, s: np.ndarray) -> Interval:
    """An enclosure of `lander_frame` over the boxes `x` (N, 6), widened by `MODEL_PAD`."""
    px, py, vx, vy, th, om = (x[:, j] for j in range(6))
    sn, cs = sin(th), cos(th)
    vx = vx + Interval(C * p) * sn + Interval(D * s) * cs
    vy = vy + Interval(E * p) * cs + Interval(F * s) * sn + G
    om = om + Interval(s) * (K0 + K1 * square(sn))
    out = stack([px + A * vx, py + B * vy, vx, vy, th + H * om, om], axis=1)
    return Interval(out.lo - MODEL_PAD, out.hi + MODEL_PAD)


def lander_box(x: Interval, actions: np.ndarray) -> Interval:
    """One frame's enclosure under actions `(main, lateral)` (N, 2): the function a
    `SoundBox` iterates over the period."""
    p, s = engine_powers(np.asarray(actions, dtype=float))
    return lander_frame_box(x, p, s)


class LanderModel:
    """The identified free-flight model behind the simulator protocol (numpy, batched).

    Same state and control names as the environment's `LanderSimulator`; `state_bounds` is the
    region a `SoundBox` takes for states an interface does not read.
    """

    state_names = ("px", "py", "vx", "vy", "theta", "omega")
    control_names = ("main", "lateral")
    periodic = (False,) * 6

    def __init__(self, state_bounds: np.ndarray) -> None:
        self.state_bounds = np.array(state_bounds, dtype=float)
        self.control_bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        """`steps` frames from (N, 6) states under constant (N, 2) actions."""
        x = np.array(states, dtype=float)
        p, s = engine_powers(np.broadcast_to(np.asarray(controls, dtype=float), (len(x), 2)))
        for _ in range(steps):
            x = lander_frame(x, p, s)
        return x
