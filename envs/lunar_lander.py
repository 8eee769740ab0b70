"""Lunar lander (paper, appendix "Lunar Lander"): a batched pymunk simulator and an environment.

State (= observation), all in Gymnasium's normalized units (see :mod:`envs.lander_physics`):
``(px, py, vx, vy, theta, omega)``. ``py = 0`` is the centre height at which the feet touch the
flat ground; the pad spans ``px in [-0.2, 0.2]``. One step is one frame of ``1/50`` s.

Controls (= action): ``(main, lateral)`` in ``[-1, 1]^2`` exactly as Gymnasium's continuous
lander. The paper's inputs are the engine powers::

    u1 = (clip(main, 0, 1) + 1) / 2  if main > 0 else 0          (u1 in {0} u [.5, 1])
    u2 = sign(lateral) * clip(|lateral|, .5, 1)  if |lateral| > .5 else 0

so ``u1 = .66, .83, 1`` is ``main = .32, .66, 1``, ``u1 = 0`` is any ``main <= 0``, and
``u2 = +-.5`` is the limit ``lateral -> +-.5`` from outside (the engine is off at exactly .5;
:func:`paper_to_action` returns ``+-nextafter(.5, 1)``). Positive ``u2`` pushes ``+vx`` and
spins ``omega`` negative, the signs of the paper's identified model.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import pymunk
from gymnasium import spaces

from envs import lander_physics as lp
from envs.errors import EnvInputError
from envs.render import Canvas, FrameRendering
from envs.simulator import as_batch, check_in_box, check_steps

__all__ = ["LanderSimulator", "LunarLanderEnv", "paper_to_action", "action_to_paper",
           "REGION", "PAD_HALF_WIDTH"]

STATE_NAMES = ("px", "py", "vx", "vy", "theta", "omega")
CONTROL_NAMES = ("main", "lateral")
REGION = np.array([[-1.0, 1.0], [0.0, 1.3], [-1.0, 1.0], [-1.0, 1.0],
                   [-np.pi / 5, np.pi / 5], [-0.6, 0.6]])
CONTROL_BOUNDS = np.array([[-1.0, 1.0], [-1.0, 1.0]])
PAD_HALF_WIDTH = lp.PAD_HALF_WIDTH
DEFAULT_INITIAL = np.array([[-0.3, 0.3], [0.9, 1.2], [-0.1, 0.1], [-0.1, 0.1],
                            [-0.1, 0.1], [-0.1, 0.1]])
_CACHED_SPACES = 4  # batch sizes whose pymunk space a LanderSimulator keeps
_OBS_BOUNDS = np.array([[-2.5, 2.5], [-2.5, 2.5], [-10.0, 10.0], [-10.0, 10.0],
                        [-2 * np.pi, 2 * np.pi], [-10.0, 10.0]])


def paper_to_action(u1: np.ndarray | float, u2: np.ndarray | float) -> np.ndarray:
    """The paper's engine powers ``(u1, u2)`` -> an action ``(main, lateral)`` producing them.

    ``u1`` must be 0 or in ``[.5, 1]``; ``u2`` must be 0 or have ``|u2|`` in ``[.5, 1]``.
    """
    u1 = np.asarray(u1, dtype=np.float64)
    u2 = np.asarray(u2, dtype=np.float64)
    if np.any((u1 != 0) & ((u1 < 0.5) | (u1 > 1))) or np.any(~np.isfinite(u1)):
        raise EnvInputError(f"u1 must be 0 or in [0.5, 1], got {u1.tolist()!r}")
    mag = np.abs(u2)
    if np.any((u2 != 0) & ((mag < 0.5) | (mag > 1))) or np.any(~np.isfinite(u2)):
        raise EnvInputError(f"u2 must be 0 or have |u2| in [0.5, 1], got {u2.tolist()!r}")
    main = np.where(u1 == 0, -1.0, 2.0 * u1 - 1.0)
    lateral = np.sign(u2) * np.maximum(mag, np.nextafter(0.5, 1.0))
    return np.stack(np.broadcast_arrays(main, lateral), axis=-1)


def action_to_paper(action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Actions ``(..., 2)`` -> the paper's engine powers ``(u1, u2)``."""
    act = np.asarray(action, dtype=np.float64).reshape(-1, 2)
    u1, u2 = lp.engine_powers(act)
    shape = np.shape(action)[:-1]
    return u1.reshape(shape), u2.reshape(shape)


class LanderSimulator:
    """Batched free-flight lander: ``N`` shapeless bodies in one pymunk space.

    ``step(states, controls, steps)`` takes ``(N, 6)`` normalized states and ``(N, 2)`` (or one
    ``(2,)``) actions ``(main, lateral)``, held for ``steps`` frames, and returns the ``(N, 6)``
    states. The ground is omitted (the simulator abstracts flight); bodies have no shapes, so
    they collide with nothing. States need only be finite (``state_bounds`` is the paper's
    region of interest, for samplers); controls must lie in ``[-1, 1]^2``.

    ``engine_noise > 0`` adds Gymnasium's engine dispersion (scaled by it), drawn from a
    generator seeded with ``seed``; the default is the deterministic paper model.
    """

    state_names: tuple[str, ...] = STATE_NAMES
    control_names: tuple[str, ...] = CONTROL_NAMES
    periodic: tuple[bool, ...] = (False,) * 6

    def __init__(self, engine_noise: float = 0.0, seed: int | None = None) -> None:
        if not np.isfinite(engine_noise) or engine_noise < 0:
            raise EnvInputError(f"engine_noise must be >= 0, got {engine_noise!r}")
        self.engine_noise = float(engine_noise)
        self.state_bounds = REGION.copy()
        self.control_bounds = CONTROL_BOUNDS.copy()
        self._rng = np.random.default_rng(seed)
        self._local = threading.local()

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        del state["_local"]  # pymunk spaces are a cache, rebuilt on demand
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._local = threading.local()

    @property
    def _worlds(self) -> dict[int, lp.LanderWorld]:
        """This thread's cached spaces: threads sharing a simulator never step one space."""
        worlds = getattr(self._local, "worlds", None)
        if worlds is None:
            worlds = self._local.worlds = {}
        return worlds

    def _world_for(self, n: int) -> lp.LanderWorld:
        """A space of at least ``n`` bodies, reused across calls (bodies are reset from the
        states). Sizes are rounded up to one of four per octave (at most 25% spare bodies), so a
        few cached spaces serve every batch size: building a space costs far more than
        stepping it."""
        size = _world_size(n)
        world = self._worlds.get(size)
        if world is None:
            if len(self._worlds) >= _CACHED_SPACES:
                self._worlds.pop(next(iter(self._worlds)))
            world = self._worlds[size] = lp.LanderWorld(size)
        return world

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        """Advance ``(N, 6)`` states ``steps`` frames under constant ``(N, 2)`` actions."""
        x = as_batch("states", states, 6)
        u = as_batch("controls", controls, 2, n=x.shape[0])
        check_in_box("controls", u, self.control_bounds, self.control_names)
        steps = check_steps(steps)
        n = x.shape[0]
        if n == 0:
            return x.copy()
        space = self._world_for(n)
        spare = space.n - n  # the spare bodies fly copies of the first state, unread
        world = lp.obs_to_world(np.concatenate([x, np.repeat(x[:1], spare, axis=0)]))
        u = np.concatenate([u, np.repeat(u[:1], spare, axis=0)])
        for _ in range(steps):
            disp = self._dispersion(n)
            if disp is not None:
                disp = np.concatenate([disp, np.zeros((spare, 2))])
            world = space.advance(world, u, disp)
        return lp.world_to_obs(world[:n])

    def _dispersion(self, n: int) -> np.ndarray | None:
        if self.engine_noise == 0.0:
            return None
        return self.engine_noise * self._rng.uniform(-1.0, 1.0, size=(n, 2)) / lp.SCALE


def _world_size(n: int) -> int:
    """`n` rounded up to a multiple of 2^(floor(log2 n) - 2): four sizes per octave."""
    if n <= 8:
        return n
    step = 1 << (n.bit_length() - 3)
    return -(-n // step) * step


def _box(name: str, value: object) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (6, 2) or not np.all(np.isfinite(arr)) or np.any(arr[:, 0] > arr[:, 1]):
        raise EnvInputError(f"{name} must be a finite (6, 2) array of [low, high] rows, "
                            f"got {value!r}")
    return arr


class LunarLanderEnv(FrameRendering, gym.Env[np.ndarray, np.ndarray]):
    """Gymnasium environment ``redax/LunarLander-v0`` (pymunk physics, flat ground, pad at 0).

    ## Description

    Gymnasium's continuous lunar lander in its normalized units (module docstring), on flat
    ground with the pad at ``px in [-0.2, 0.2]``; one step is one frame of ``1/50`` s.

    ## Action Space

    ``Box(-1, 1, (2,), float64)``, as Gymnasium's continuous lander:

    | Num | Action                                  | Min | Max |
    |-----|-----------------------------------------|-----|-----|
    | 0   | main engine (off at ``<= 0``)           | -1  | 1   |
    | 1   | lateral engines (off in ``[-.5, .5]``)  | -1  | 1   |

    ## Observation Space

    The 6-D state, float64 (no leg-contact flags: see ``info``). The box is the wider of the
    bounds below and ``region`` widened by 1.

    | Num | Observation         | Min    | Max   |
    |-----|---------------------|--------|-------|
    | 0   | ``px``              | -2.5   | 2.5   |
    | 1   | ``py`` (0: feet on the ground) | -2.5 | 2.5 |
    | 2   | ``vx``              | -10    | 10    |
    | 3   | ``vy``              | -10    | 10    |
    | 4   | ``theta``           | -2 pi  | 2 pi  |
    | 5   | ``omega``           | -10    | 10    |

    ## Rewards

    Gymnasium's shaping: the change of ``-100 |(px, py)| - 100 |(vx, vy)| - 100 |theta|
    + 10 * legs in contact``, minus ``0.3 u1 + 0.03 |u2|``; the final step's reward is instead
    ``+100`` on success and ``-100`` on a crash or leaving the region.

    ## Starting State

    Uniform over ``px [-.3, .3], py [.9, 1.2]``, the rest in ``[-.1, .1]``, or as
    ``initial_state`` says; ``reset(options={"state": s})`` starts from ``s``, which must lie
    in ``region``.

    ## Episode End

    Termination (after each frame, first match), ``info["reason"]``:
        ``"hull_contact"`` the hull touches the ground (crash);
        ``"outside_pad"`` a leg touches the ground outside ``px in [-0.2, 0.2]`` (crash);
        ``"hard_landing"`` first ground contact while the speed before the frame exceeded
        ``max_landing_speed`` (crash);
        ``"landed"`` both legs, and nothing else, on the pad with ``|vx|, |vy|, |omega| <=
        rest_tolerance`` (success);
        ``"target"`` the state is in ``target`` (success);
        ``"out_of_bounds"`` the state left ``region`` while not touching the ground.
    While in contact but not settled the episode continues; while running ``reason`` is None.
    ``info`` also holds ``success``, ``leg_contact`` (left, right), ``hull_contact``, ``touched``
    (the lander has touched the ground at some frame of this episode),
    ``main_power`` (u1) and ``side_power`` (u2). Truncation: 1000 frames
    (``max_episode_steps`` of the registration).

    ## Parameters

        region: ``(6, 2)`` region of interest, default the paper's ``px [-1, 1], py [0, 1.3],
            vx, vy [-1, 1], theta [-pi/5, pi/5], omega [-.6, .6]``.
        target: optional ``(6, 2)`` box; reaching it (in flight or not) is success ``"target"``.
            Default None: the task is landing on the pad.
        initial_state: ``(6, 2)`` box sampled uniformly (default: the starting state above) or
            a callable ``f(np_random) -> state``.
        engine_noise: Gymnasium's engine dispersion times this factor (default 0, seeded by
            ``reset(seed=...)``).
        max_landing_speed: normalized ``hypot(vx, vy)`` above which a touchdown is a crash.
        rest_tolerance: ``|vx|, |vy|, |omega|`` at or below it (normalized) count as at rest.

    In flight the environment and :class:`LanderSimulator` run the same arithmetic
    (:class:`envs.lander_physics.LanderWorld`), so their states agree to rounding.

    ## Version History

    - v0: the initial version (pymunk physics of Gymnasium's lander on flat ground, the
      paper's region, landing on the pad as the task).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": lp.FPS}
    render_title = "redax/LunarLander-v0"
    action_space: spaces.Box
    observation_space: spaces.Box

    def __init__(
        self,
        render_mode: str | None = None,
        region: Sequence[Sequence[float]] | np.ndarray = REGION,
        target: Sequence[Sequence[float]] | np.ndarray | None = None,
        initial_state: Sequence[Sequence[float]] | Callable[[np.random.Generator], npt.ArrayLike]
        | None = None,
        engine_noise: float = 0.0,
        max_landing_speed: float = 0.5,
        rest_tolerance: float = 0.01,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvInputError(f"render_mode must be one of {self.metadata['render_modes']} "
                                f"or None, got {render_mode!r}")
        for name, value in (("engine_noise", engine_noise),
                            ("max_landing_speed", max_landing_speed),
                            ("rest_tolerance", rest_tolerance)):
            if not np.isfinite(value) or value < 0:
                raise EnvInputError(f"{name} must be a finite number >= 0, got {value!r}")
        self.render_mode = render_mode
        self.region = _box("region", region)
        self.target = None if target is None else _box("target", target)
        self._initial_fn: Callable[[np.random.Generator], npt.ArrayLike] | None = None
        self._initial_box = DEFAULT_INITIAL
        if callable(initial_state):
            self._initial_fn = initial_state
        elif initial_state is not None:
            self._initial_box = _box("initial_state", initial_state)
        self.engine_noise = float(engine_noise)
        self.max_landing_speed = float(max_landing_speed)
        self.rest_tolerance = float(rest_tolerance)
        # float64, unlike Gymnasium's float32: `paper_to_action`'s lateral action for the power
        # 0.5 is the float64 just above 0.5, which float32 rounds to 0.5 (side engine off)
        self.action_space = spaces.Box(CONTROL_BOUNDS[:, 0], CONTROL_BOUNDS[:, 1],
                                       dtype=np.float64)
        low = np.minimum(_OBS_BOUNDS[:, 0], self.region[:, 0] - 1.0)
        high = np.maximum(_OBS_BOUNDS[:, 1], self.region[:, 1] + 1.0)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._world_sim = lp.LanderWorld(1, ground=True)
        self._world = np.zeros((1, 6))
        self._state = np.zeros(6)
        self._touching = False
        self._prev_shaping: float | None = None
        self._trajectory: list[np.ndarray] = []

    # -- Gymnasium API -------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, object] | None = None
    ) -> tuple[np.ndarray, dict[str, object]]:
        """Start from ``options["state"]`` or a draw from the initial-state distribution."""
        super().reset(seed=seed)
        if options is not None and options.get("state") is not None:
            state = self._checked_state(options["state"], "options['state']")
        elif self._initial_fn is not None:
            state = self._checked_state(self._initial_fn(self.np_random), "initial_state()")
        else:
            state = self._checked_state(
                self.np_random.uniform(self._initial_box[:, 0], self._initial_box[:, 1]),
                "initial_state sample")
        # A fresh space per episode: no contact caches or solver state leak between episodes.
        self._world_sim = lp.LanderWorld(1, ground=True)
        self._world = lp.obs_to_world(state[None, :])
        self._world_sim.set_world(self._world)
        self._state = state
        self._touching = False
        self._prev_shaping = None
        self._trajectory = [state.copy()]
        legs, hull, _ = self._contacts()
        info = self._info(None, legs, hull, 0.0, 0.0)
        if self.render_mode == "human":
            self.render()
        return state.copy(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, object]]:
        """Advance one frame under ``action = (main, lateral)``."""
        act = self._checked_action(action)
        before = self._state
        dispersion = None
        if self.engine_noise > 0:
            dispersion = (self.engine_noise * self.np_random.uniform(-1.0, 1.0, size=(1, 2))
                          / lp.SCALE)
        self._world = self._world_sim.advance(self._world, act[None, :], dispersion)
        state = lp.world_to_obs(self._world)[0]
        self._state = state
        self._trajectory.append(state.copy())
        legs, hull, contact_px = self._contacts()
        reason = self._reason(before, state, legs, hull, contact_px)
        self._touching = self._touching or bool(contact_px.size)

        m_power, s_power = (float(p[0]) for p in lp.engine_powers(act[None, :]))
        shaping = (-100 * np.hypot(state[0], state[1]) - 100 * np.hypot(state[2], state[3])
                   - 100 * abs(state[4]) + 10 * sum(legs))
        reward = 0.0 if self._prev_shaping is None else shaping - self._prev_shaping
        self._prev_shaping = shaping
        reward -= 0.3 * m_power + 0.03 * abs(s_power)
        if reason in ("landed", "target"):
            reward = 100.0
        elif reason is not None:
            reward = -100.0
        if self.render_mode == "human":
            self.render()
        info = self._info(reason, legs, hull, m_power, s_power)
        return state.copy(), float(reward), reason is not None, False, info

    # -- helpers -------------------------------------------------------------------------
    def _contacts(self) -> tuple[tuple[bool, bool], bool, np.ndarray]:
        """Leg contacts (left, right), hull contact, and normalized px of all contact points."""
        world = self._world_sim
        touching: set[int] = set()
        points: list[float] = []

        def visit(arbiter: pymunk.Arbiter) -> None:
            pts = arbiter.contact_point_set.points
            if not pts:
                return
            for shape in arbiter.shapes:
                touching.add(id(shape))
            points.extend(p.point_a.x for p in pts)
            points.extend(p.point_b.x for p in pts)

        world.bodies[0].each_arbiter(visit)
        legs = (id(world.leg_shapes[0]) in touching, id(world.leg_shapes[1]) in touching)
        hull = id(world.hull_shape) in touching
        px = (np.array(points) - lp.W / 2) / (lp.W / 2)
        return legs, hull, px

    def _reason(self, before: np.ndarray, state: np.ndarray, legs: tuple[bool, bool],
                hull: bool, contact_px: np.ndarray) -> str | None:
        if hull:
            return "hull_contact"
        if contact_px.size:
            if np.any(np.abs(contact_px) > PAD_HALF_WIDTH):
                return "outside_pad"
            if not self._touching and np.hypot(before[2], before[3]) > self.max_landing_speed:
                return "hard_landing"
            tol = self.rest_tolerance
            if all(legs) and np.all(np.abs(state[[2, 3, 5]]) <= tol):
                return "landed"
        if self.target is not None and np.all(
                (self.target[:, 0] <= state) & (state <= self.target[:, 1])):
            return "target"
        if not contact_px.size and np.any(
                (state < self.region[:, 0]) | (state > self.region[:, 1])):
            return "out_of_bounds"
        return None

    def _info(self, reason: str | None, legs: tuple[bool, bool], hull: bool,
              m_power: float, s_power: float) -> dict[str, object]:
        return {"success": reason in ("landed", "target"), "reason": reason,
                "leg_contact": legs, "hull_contact": hull, "touched": self._touching,
                "main_power": m_power, "side_power": s_power}

    def _checked_action(self, action: object) -> np.ndarray:
        act = np.asarray(action, dtype=np.float64)
        if act.shape != (2,) or not np.all(np.isfinite(act)):
            raise EnvInputError(f"action must be a finite array of shape (2,), got {action!r}")
        if np.any(act < -1.0) or np.any(act > 1.0):
            raise EnvInputError(f"action={act.tolist()} is outside the action space [-1, 1]^2")
        return act

    def _checked_state(self, value: object, name: str) -> np.ndarray:
        state = as_batch(name, np.reshape(np.asarray(value, dtype=np.float64), (1, -1)), 6)
        check_in_box(name, state, self.region, STATE_NAMES)
        return state[0].copy()

    def _draw_frame(self) -> np.ndarray:
        canvas = Canvas(lp.VIEWPORT_W, lp.VIEWPORT_H, (0.0, lp.W), (0.0, lp.H),
                        background=(10, 10, 30))
        canvas.box((0.0, lp.W), (0.0, lp.Y_PAD), fill=(200, 200, 200))
        pad = (lp.W / 2 * (1 - PAD_HALF_WIDTH), lp.W / 2 * (1 + PAD_HALF_WIDTH))
        canvas.box(pad, (lp.Y_PAD - 0.08, lp.Y_PAD), fill=(240, 200, 20))
        for xf in pad:
            canvas.polyline(np.array([[xf, lp.Y_PAD], [xf, lp.Y_PAD + 1.5]]), (255, 255, 255))
            canvas.polygon(np.array([[xf, lp.Y_PAD + 1.5], [xf, lp.Y_PAD + 1.1],
                                     [xf + 0.7, lp.Y_PAD + 1.3]]), fill=(230, 200, 0))
        if self.target is not None:
            corners = lp.obs_to_world(np.array([[self.target[0, 0], self.target[1, 0], 0, 0, 0,
                                                 0], [self.target[0, 1], self.target[1, 1], 0,
                                                      0, 0, 0]]))
            canvas.box(corners[:, 0], corners[:, 1], fill=None, outline=(80, 200, 80))
        path = lp.obs_to_world(np.array(self._trajectory))[:, :2]
        canvas.polyline(path, fill=(120, 160, 255), width=2)
        hull, legs = lp.lander_outline(self._world[0])
        canvas.polygon(hull, fill=(128, 102, 230), outline=(77, 77, 128))
        for leg in legs:
            canvas.polyline(leg, fill=(128, 102, 230), width=4)
        return canvas.to_array()
