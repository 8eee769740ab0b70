"""Lunar lander physics in pymunk, shared by :class:`LanderSimulator` and :class:`LunarLanderEnv`.

Modelled on Gymnasium's continuous ``LunarLander`` (FPS 50, SCALE 30, engine powers 13 and
0.6, the same engine impulse points) with the paper's changes: a square hull (34 x 34 px,
density 5) whose centre of gravity is the body origin, rigid massless legs, no engine
dispersion unless ``engine_noise > 0``, gravity ``-10``.

State units (the normalized observation of Gymnasium, ``W = 600/30``, ``H = 400/30``)::

    px = (x - W/2) / (W/2)              vx = xdot * (W/2) / FPS
    py = (y - (Y_PAD + LEG_DOWN/SCALE)) / (H/2)
    vy = ydot * (H/2) / FPS             theta = angle       omega = 20 * angular_velocity / FPS

One frame (``dt = 1/FPS``), with ``tip = (sin a, cos a)``, ``side = (-cos a, sin a)``:

* main engine, on iff ``main > 0``, power ``p = (clip(main, 0, 1) + 1) / 2``: offset
  ``o = (tip_x * 4/SCALE, -tip_y * 4/SCALE)`` (+ dispersion), impulse ``-13 p o`` at ``o``;
* side engines, on iff ``|lateral| > 0.5``, power ``s = clip(|lateral|, 0.5, 1)``, direction
  ``sign(lateral)``: ``o = (side_x, -side_y) * direction * 12/SCALE`` (+ dispersion), impulse
  ``-0.6 s o`` at ``o + (-tip_x * 17/SCALE, tip_y * 14/SCALE)``;
* each impulse ``J`` at offset ``r`` from the centre of gravity adds ``J/m`` to the velocity and
  ``(r x J)/I`` to the angular velocity (what pymunk's ``apply_impulse_at_world_point`` does),
  then gravity adds ``g dt`` to ``ydot`` (a world-frame impulse ``m g dt``, as Box2D integrates
  it before moving), then ``space.step(dt)`` moves the body: ``x += dt * xdot`` (semi-implicit
  Euler; the space's own gravity is zero).

The impulses are computed for all bodies at once in numpy and written with ``pymunk.batch``;
pymunk integrates the motion and, in the environment, resolves ground contact.
"""

from __future__ import annotations

import threading

import numpy as np
import pymunk
import pymunk.batch as pb

FPS = 50
DT = 1.0 / FPS
SCALE = 30.0
MAIN_ENGINE_POWER = 13.0
SIDE_ENGINE_POWER = 0.6
MAIN_ENGINE_Y_LOCATION = 4.0
SIDE_ENGINE_AWAY = 12.0
SIDE_ENGINE_HEIGHT = 14.0
SIDE_ENGINE_X_QUIRK = 17.0  # Gymnasium uses 17 px, not SIDE_ENGINE_HEIGHT, for this term
VIEWPORT_W = 600
VIEWPORT_H = 400
W = VIEWPORT_W / SCALE
H = VIEWPORT_H / SCALE
GRAVITY = -10.0

HULL_HALF = 17.0  # px: the square hull spans [-17, 17]^2 px around its centre of gravity
DENSITY = 5.0
MASS = DENSITY * (2 * HULL_HALF / SCALE) ** 2
MOMENT = MASS * 2 * (2 * HULL_HALF / SCALE) ** 2 / 12.0
LEG_AWAY = 20.0  # px: horizontal offset of the feet
LEG_DOWN = 26.0  # px: depth of the foot soles below the centre (Gymnasium's jointed legs: 18)
LEG_RADIUS = 2.0  # px
LEG_TOP = (10.0, -HULL_HALF)  # px: where a leg strut leaves the hull (x mirrored)
Y_PAD = H / 4  # the ground height
PAD_HALF_WIDTH = 0.2  # normalized: the pad spans px in [-0.2, 0.2] (Gymnasium's 8 m .. 12 m)

_X_HALF = W / 2
_Y_HALF = H / 2
_Y_ZERO = Y_PAD + LEG_DOWN / SCALE
_VX_FACTOR = (W / 2) / FPS
_VY_FACTOR = (H / 2) / FPS
_W_FACTOR = 20.0 / FPS

_FIELDS = (pb.BodyFields.ANGLE | pb.BodyFields.POSITION | pb.BodyFields.VELOCITY
           | pb.BodyFields.ANGULAR_VELOCITY)
_LAYOUT = pb.get_body_layout(_FIELDS)
_COLUMNS = np.concatenate([np.arange(off, off + size) for off, size in (
    _LAYOUT[pb.BodyFields.POSITION], _LAYOUT[pb.BodyFields.ANGLE],
    _LAYOUT[pb.BodyFields.VELOCITY], _LAYOUT[pb.BodyFields.ANGULAR_VELOCITY])])
# world record columns, in this module's order: x, y, angle, xdot, ydot, angular velocity


def obs_to_world(states: np.ndarray) -> np.ndarray:
    """Normalized ``(N, 6)`` states -> world ``(N, 6)`` rows ``(x, y, a, xdot, ydot, adot)``."""
    s = states
    return np.stack([s[:, 0] * _X_HALF + _X_HALF, s[:, 1] * _Y_HALF + _Y_ZERO, s[:, 4],
                     s[:, 2] / _VX_FACTOR, s[:, 3] / _VY_FACTOR, s[:, 5] / _W_FACTOR], axis=1)


def world_to_obs(world: np.ndarray) -> np.ndarray:
    """World rows ``(x, y, a, xdot, ydot, adot)`` -> normalized ``(px, py, vx, vy, th, om)``."""
    w = world
    return np.stack([(w[:, 0] - _X_HALF) / _X_HALF, (w[:, 1] - _Y_ZERO) / _Y_HALF,
                     w[:, 3] * _VX_FACTOR, w[:, 4] * _VY_FACTOR, w[:, 2],
                     w[:, 5] * _W_FACTOR], axis=1)


def engine_powers(controls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(main, lateral)`` actions -> (main power in {0} u [.5, 1], signed side power).

    The signed side power is ``sign(lateral) * clip(|lateral|, .5, 1)`` when ``|lateral| > .5``
    and 0 otherwise: the paper's ``u1`` and ``u2``.
    """
    main, lateral = controls[:, 0], controls[:, 1]
    m_power = np.where(main > 0.0, (np.clip(main, 0.0, 1.0) + 1.0) * 0.5, 0.0)
    s_power = np.where(np.abs(lateral) > 0.5, np.clip(np.abs(lateral), 0.5, 1.0), 0.0)
    return m_power, np.sign(lateral) * s_power


def thrust_and_gravity(world: np.ndarray, controls: np.ndarray,
                       dispersion: np.ndarray | None = None) -> np.ndarray:
    """Velocities ``(xdot, ydot, adot)`` after this frame's engine and gravity impulses.

    ``dispersion`` is ``(N, 2)`` in world units (Gymnasium's ``uniform(-1, 1) / SCALE``), or None.
    """
    angle = world[:, 2]
    tip_x, tip_y = np.sin(angle), np.cos(angle)
    side_x, side_y = -tip_y, tip_x
    d0, d1 = (0.0, 0.0) if dispersion is None else (dispersion[:, 0], dispersion[:, 1])
    m_power, signed_s = engine_powers(controls)
    s_power, direction = np.abs(signed_s), np.sign(signed_s)

    main_ox = tip_x * (MAIN_ENGINE_Y_LOCATION / SCALE + 2 * d0) + side_x * d1
    main_oy = -tip_y * (MAIN_ENGINE_Y_LOCATION / SCALE + 2 * d0) - side_y * d1
    main_jx = -main_ox * MAIN_ENGINE_POWER * m_power
    main_jy = -main_oy * MAIN_ENGINE_POWER * m_power

    lever = 3 * d1 + direction * SIDE_ENGINE_AWAY / SCALE
    side_ox = tip_x * d0 + side_x * lever
    side_oy = -tip_y * d0 - side_y * lever
    side_rx = side_ox - tip_x * SIDE_ENGINE_X_QUIRK / SCALE
    side_ry = side_oy + tip_y * SIDE_ENGINE_HEIGHT / SCALE
    side_jx = -side_ox * SIDE_ENGINE_POWER * s_power
    side_jy = -side_oy * SIDE_ENGINE_POWER * s_power

    inv_m, inv_i = 1.0 / MASS, 1.0 / MOMENT
    xdot = world[:, 3] + main_jx * inv_m + side_jx * inv_m
    ydot = world[:, 4] + main_jy * inv_m + side_jy * inv_m + GRAVITY * DT
    adot = (world[:, 5] + inv_i * (main_ox * main_jy - main_oy * main_jx)
            + inv_i * (side_rx * side_jy - side_ry * side_jx))
    return np.stack([xdot, ydot, adot], axis=1)


def lander_outline(world_row: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """World-frame hull corners ``(4, 2)`` and two leg segments ``(2, 2)`` of one lander."""
    x, y, a = world_row[:3]
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    h = HULL_HALF / SCALE
    hull = np.array([[-h, -h], [h, -h], [h, h], [-h, h]]) @ rot.T + (x, y)
    legs = [np.array(seg) @ rot.T + (x, y) for seg in _leg_segments()]
    return hull, legs


def _leg_segments() -> list[list[tuple[float, float]]]:
    """Leg struts in body coordinates (world units), left then right."""
    foot_y = -(LEG_DOWN - LEG_RADIUS) / SCALE
    return [[(sgn * LEG_TOP[0] / SCALE, LEG_TOP[1] / SCALE), (sgn * LEG_AWAY / SCALE, foot_y)]
            for sgn in (-1.0, 1.0)]


_READS = threading.local()


def _read_buffer() -> pb.Buffer:
    """This thread's one output buffer for body reads, emptied. pymunk never frees the C arrays
    of a `pymunk.batch.Buffer`: a new buffer per read leaked 48 bytes per body per frame
    (gigabytes over an abstraction), and one per world leaked its size whenever a cached world
    was replaced. This one only grows, to the largest world read."""
    out = getattr(_READS, "buffer", None)
    if out is None:
        out = _READS.buffer = pb.Buffer()
    out.clear()
    return out


class LanderWorld:
    """``n`` landers in one pymunk space, stepped one frame at a time.

    Without ``ground`` the bodies have no shapes at all, so nothing collides (no broad phase
    either: overlapping filtered shapes would still cost ``O(N^2)`` pairs). With ``ground`` (used
    by the environment, ``n = 1``) the hull and legs get shapes and a flat static ground sits at
    ``y = Y_PAD``; ``self.hull_shape`` and ``self.leg_shapes`` identify them in contacts.
    """

    def __init__(self, n: int, ground: bool = False) -> None:
        self.n = int(n)
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.bodies = [pymunk.Body(MASS, MOMENT) for _ in range(self.n)]
        self.space.add(*self.bodies)
        self.hull_shape: pymunk.Shape | None = None
        self.leg_shapes: list[pymunk.Shape] = []
        self.ground_shape: pymunk.Shape | None = None
        if ground:
            self._add_ground()
        # The batch API walks every body of the space (the static ground body too, once it has
        # shapes) in native order: locate our bodies' records once, by id.
        ids, records = self._read_all()
        row_of = {int(body_id): row for row, body_id in enumerate(ids)}
        self._rows = np.array([row_of[body.id] for body in self.bodies], dtype=np.intp)
        self._records = records
        self._buffer = pb.Buffer()
        self._buffer.set_float_buf(self._records)

    def _read_all(self) -> tuple[np.ndarray, np.ndarray]:
        out = _read_buffer()
        pb.get_space_bodies(self.space, _FIELDS | pb.BodyFields.BODY_ID, out)
        ids = np.frombuffer(out.int_buf(), dtype=np.uintp).copy()
        records = np.frombuffer(out.float_buf(), dtype=np.float64).reshape(ids.shape[0], -1)
        return ids, records.copy()

    def _add_ground(self) -> None:
        self.space.collision_slop = 0.002
        self.space.iterations = 30
        body = self.bodies[0]
        h = HULL_HALF / SCALE
        self.hull_shape = pymunk.Poly.create_box(body, (2 * h, 2 * h))
        self.leg_shapes = [pymunk.Segment(body, a, b, LEG_RADIUS / SCALE)
                           for a, b in _leg_segments()]
        for shape in [self.hull_shape, *self.leg_shapes]:
            shape.friction = 1.0
            shape.elasticity = 0.0
        self.ground_shape = pymunk.Poly(
            self.space.static_body,
            [(-W, Y_PAD - 5.0), (2 * W, Y_PAD - 5.0), (2 * W, Y_PAD), (-W, Y_PAD)])
        self.ground_shape.friction = 1.0
        self.ground_shape.elasticity = 0.0
        self.space.add(self.hull_shape, *self.leg_shapes, self.ground_shape)

    def set_world(self, world: np.ndarray) -> None:
        """Set all bodies from ``(n, 6)`` world rows ``(x, y, a, xdot, ydot, adot)``."""
        self._records[np.ix_(self._rows, _COLUMNS)] = world
        pb.set_space_bodies(self.space, _FIELDS, self._buffer)

    def get_world(self) -> np.ndarray:
        """Read all bodies as ``(n, 6)`` world rows ``(x, y, a, xdot, ydot, adot)``."""
        out = _read_buffer()
        pb.get_space_bodies(self.space, _FIELDS, out)
        rec = np.frombuffer(out.float_buf(), dtype=np.float64).reshape(-1, _LAYOUT.float_stride)
        return rec[np.ix_(self._rows, _COLUMNS)]

    def advance(self, world: np.ndarray, controls: np.ndarray,
                dispersion: np.ndarray | None = None) -> np.ndarray:
        """One frame from world state ``world``: impulses, gravity, ``space.step``; new state."""
        moved = world.copy()
        moved[:, 3:] = thrust_and_gravity(world, controls, dispersion)
        self.set_world(moved)
        self.space.step(DT)
        return self.get_world()
