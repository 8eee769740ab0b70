"""Dubins vehicle of the paper (section 2): a vectorized simulator and a Gymnasium environment.

Discrete-time dynamics, state ``(px, py, theta)``, control ``(v, omega)``, ``L = 1.4``::

    px+    = px + v cos(theta)
    py+    = py + v sin(theta)
    theta+ = wrap(theta + (v / L) sin(omega))      wrap into [-pi, pi)

on the domain ``[-2, 2] x [-2, 2] x [-pi, pi)`` (theta periodic) with ``v in [0, 0.5]`` and
``omega in [-1.5, 1.5]``. The dynamics and the observations are float64; the action boxes are
float32, as Gymnasium's own environments' are (every control value of the paper, and its
normalized action, is a float32 number, so nothing is rounded on the way in).

Environment actions are *normalized* (Gymnasium's ``check_env`` advises action boxes inside
``[-1, 1]``): ``action = (v / 0.5, omega / 1.5) in [0, 1] x [-1, 1]``. Pass
``physical_actions=True`` to act directly in ``(v, omega)`` units (then ``check_env`` prints its
normalization advice). :meth:`DubinsEnv.action_to_control` and
:meth:`DubinsEnv.control_to_action` convert; the simulator always takes physical ``(v, omega)``.
Each environment declares its own map, :meth:`DubinsEnv.action_of_controls` (``{v, omega}`` ->
this environment's action), which ``controllers.ControllerPolicy.for_env`` reads.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from envs.errors import EnvInputError
from envs.render import Canvas, FrameRendering
from envs.simulator import as_batch, check_in_box, check_steps, wrap_angle

__all__ = ["DubinsSimulator", "DubinsEnv"]

LENGTH = 1.4
V_MAX = 0.5
OMEGA_MAX = 1.5
DOMAIN = np.array([[-2.0, 2.0], [-2.0, 2.0], [-np.pi, np.pi]])
CONTROL_BOUNDS = np.array([[0.0, V_MAX], [-OMEGA_MAX, OMEGA_MAX]])


class DubinsSimulator:
    """Batched Dubins dynamics in numpy; see the module docstring for the equations.

    ``step`` accepts any finite states (theta is wrapped into ``[-pi, pi)`` on output, positions
    are not clipped) and controls inside ``control_bounds``.
    """

    state_names: tuple[str, ...] = ("px", "py", "theta")
    control_names: tuple[str, ...] = ("v", "omega")
    periodic: tuple[bool, ...] = (False, False, True)

    def __init__(self, length: float = LENGTH) -> None:
        if not np.isfinite(length) or length <= 0:
            raise EnvInputError(f"length must be a positive number, got {length!r}")
        self.length = float(length)
        self.state_bounds = DOMAIN.copy()
        self.control_bounds = CONTROL_BOUNDS.copy()

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        """Advance ``(N, 3)`` states under ``(N, 2)`` (or one ``(2,)``) controls ``steps`` times."""
        x = as_batch("states", states, 3).copy()
        u = as_batch("controls", controls, 2, n=x.shape[0])
        check_in_box("controls", u, self.control_bounds, self.control_names)
        steps = check_steps(steps)
        v, omega = u[:, 0], u[:, 1]
        turn = (v / self.length) * np.sin(omega)
        for _ in range(steps):
            theta = x[:, 2]
            x = np.stack(
                [x[:, 0] + v * np.cos(theta), x[:, 1] + v * np.sin(theta),
                 wrap_angle(theta + turn)],
                axis=1,
            )
        return x


def _box(name: str, value: object, dims: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (dims, 2) or not np.all(np.isfinite(arr)) or np.any(arr[:, 0] > arr[:, 1]):
        raise EnvInputError(
            f"{name} must be a finite ({dims}, 2) array of [low, high] rows, got {value!r}"
        )
    return arr


def _in_boxes(point: np.ndarray, boxes: np.ndarray) -> bool:
    """Whether ``point[:2]`` lies in any of the closed ``(K, 2, 2)`` boxes."""
    if boxes.shape[0] == 0:
        return False
    inside = (boxes[:, :, 0] <= point[:2]) & (point[:2] <= boxes[:, :, 1])
    return bool(np.any(np.all(inside, axis=1)))


class DubinsEnv(FrameRendering, gym.Env[np.ndarray, np.ndarray]):
    """Gymnasium environment ``redax/Dubins-v0``: reach a target box, avoiding obstacles.

    ## Description

    The paper's Dubins vehicle (module docstring) on ``[-2, 2]^2 x [-pi, pi)``, stepping once
    per action.

    ## Action Space

    ``Box([0, -1], [1, 1], (2,), float64)``, normalized; with ``physical_actions=True``
    ``Box([0, -1.5], [0.5, 1.5], (2,), float64)``, in physical units.

    | Num | Action                 | Min | Max | Physical (``physical_actions=True``) |
    |-----|------------------------|-----|-----|--------------------------------------|
    | 0   | speed ``v / 0.5``      | 0   | 1   | ``v`` in ``[0, 0.5]``                |
    | 1   | steering ``omega/1.5`` | -1  | 1   | ``omega`` in ``[-1.5, 1.5]``         |

    ## Observation Space

    ``Box([-2.5, -2.5, -pi], [2.5, 2.5, pi], (3,), float64)``: the state. The box is the domain
    widened by ``V_MAX`` in ``px, py``, so the last observation, one step past the domain
    border, still lies in it.

    | Num | Observation        | Min   | Max  |
    |-----|--------------------|-------|------|
    | 0   | ``px``             | -2.5  | 2.5  |
    | 1   | ``py``             | -2.5  | 2.5  |
    | 2   | heading ``theta``  | -pi   | pi   |

    ## Rewards

    ``-1`` per step, plus ``+100`` on reaching the target and ``-100`` on leaving the domain or
    hitting an obstacle.

    ## Starting State

    Uniform over the domain minus target and obstacles, or as ``initial_state`` says;
    ``reset(options={"state": s})`` starts from ``s`` (theta is wrapped; px, py must lie in the
    domain and outside the obstacles, otherwise :class:`EnvInputError`).

    ## Episode End

    Termination, checked on the new state in this order, with ``info["reason"]``:
    ``"out_of_domain"`` (px or py outside ``[-2, 2]``), ``"obstacle"`` (in an obstacle box),
    ``"target"`` (in the target; ``info["success"] = True``). While running ``reason`` is None.
    Truncation: 200 steps (``max_episode_steps`` of the registration).

    ## Parameters

        target: ``(2, 2)`` box over ``(px, py)`` (any theta) or ``(3, 2)`` box over the state;
            default ``[-0.4, 0.4]^2``; ``None``: no target (a run ends only at the border, an
            obstacle or the time limit, e.g. for a patrol).
        obstacles: sequence of ``(2, 2)`` boxes over ``(px, py)``; default none.
        initial_state: ``None`` (uniform over the domain minus target and obstacles), a
            ``(3, 2)`` box sampled uniformly (again avoiding target and obstacles), or a callable
            ``f(np_random) -> state``.
        physical_actions: act in ``(v, omega)`` instead of the normalized action.
        length: the vehicle length ``L``.

    ## Version History

    - v0: the initial version (the paper's dynamics, normalized actions, target, obstacles).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}
    render_title = "redax/Dubins-v0"
    action_space: spaces.Box
    observation_space: spaces.Box

    def __init__(
        self,
        render_mode: str | None = None,
        target: Sequence[Sequence[float]] | np.ndarray | None = ((-0.4, 0.4), (-0.4, 0.4)),
        obstacles: Sequence[Sequence[Sequence[float]]] = (),
        initial_state: Sequence[Sequence[float]] | Callable[[np.random.Generator], npt.ArrayLike]
        | None = None,
        physical_actions: bool = False,
        length: float = LENGTH,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvInputError(f"render_mode must be one of {self.metadata['render_modes']} "
                                f"or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.simulator = DubinsSimulator(length)
        self.target: np.ndarray | None = None
        if target is not None:
            tgt = np.asarray(target, dtype=np.float64)
            if tgt.shape == (2, 2):
                tgt = np.vstack([tgt, DOMAIN[2:]])
            self.target = _box("target", tgt, 3)
        self.obstacles = np.array(
            [_box(f"obstacles[{i}]", ob, 2) for i, ob in enumerate(obstacles)]
        ).reshape(-1, 2, 2)
        self._initial_box: np.ndarray | None = None
        self._initial_fn: Callable[[np.random.Generator], npt.ArrayLike] | None = None
        if callable(initial_state):
            self._initial_fn = initial_state
        elif initial_state is not None:
            self._initial_box = _box("initial_state", initial_state, 3)
        self.physical_actions = bool(physical_actions)
        if self.physical_actions:
            bounds = CONTROL_BOUNDS.astype(np.float32)
        else:
            bounds = np.array([[0.0, 1.0], [-1.0, 1.0]], dtype=np.float32)
        self.action_space = spaces.Box(bounds[:, 0], bounds[:, 1], dtype=np.float32)
        margin = np.array([V_MAX, V_MAX, 0.0])
        self.observation_space = spaces.Box(DOMAIN[:, 0] - margin, DOMAIN[:, 1] + margin,
                                            dtype=np.float64)
        self._state = np.zeros(3)
        self._trajectory: list[np.ndarray] = []

    # -- action conversion ---------------------------------------------------------------
    @staticmethod
    def action_to_control(action: np.ndarray) -> np.ndarray:
        """Normalized action ``(a_v, a_w)`` -> physical control ``(0.5 a_v, 1.5 a_w)``."""
        return np.asarray(action, dtype=np.float64) * np.array([V_MAX, OMEGA_MAX])

    @staticmethod
    def control_to_action(control: np.ndarray) -> np.ndarray:
        """Physical control ``(v, omega)`` -> normalized action ``(v / 0.5, omega / 1.5)``."""
        return np.asarray(control, dtype=np.float64) / np.array([V_MAX, OMEGA_MAX])

    def action_of_controls(self, controls: Mapping[str, float]) -> np.ndarray:
        """Controls ``{v, omega}`` -> this environment's action: ``(v, omega)`` with physical
        actions, ``control_to_action((v, omega))`` otherwise."""
        missing = [k for k in ("v", "omega") if k not in controls]
        if missing:
            raise EnvInputError(f"controls {dict(controls)!r} miss {missing}")
        control = np.array([controls["v"], controls["omega"]], dtype=np.float64)
        return control if self.physical_actions else self.control_to_action(control)

    # -- Gymnasium API -------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, object] | None = None
    ) -> tuple[np.ndarray, dict[str, object]]:
        """Start an episode from ``options["state"]`` or from the initial-state distribution."""
        super().reset(seed=seed)
        if options is not None and options.get("state") is not None:
            state = self._checked_state(options["state"], "options['state']")
        else:
            state = self._sample_initial_state()
        self._state = state
        self._trajectory = [state.copy()]
        if self.render_mode == "human":
            self.render()
        return state.copy(), self._info(None)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, object]]:
        """Apply one action; see the class docstring for termination and reward."""
        act = self._checked_action(action)
        control = act if self.physical_actions else self.action_to_control(act)
        self._state = self.simulator.step(self._state[None, :], control[None, :])[0]
        self._trajectory.append(self._state.copy())
        reason = self._termination_reason(self._state)
        reward = -1.0
        if reason == "target":
            reward += 100.0
        elif reason is not None:
            reward -= 100.0
        if self.render_mode == "human":
            self.render()
        return self._state.copy(), reward, reason is not None, False, self._info(reason)

    # -- helpers -------------------------------------------------------------------------
    def _info(self, reason: str | None) -> dict[str, object]:
        return {"success": reason == "target", "reason": reason}

    def _termination_reason(self, state: np.ndarray) -> str | None:
        if np.any(state[:2] < DOMAIN[:2, 0]) or np.any(state[:2] > DOMAIN[:2, 1]):
            return "out_of_domain"
        if _in_boxes(state, self.obstacles):
            return "obstacle"
        if self.target is not None and np.all((self.target[:, 0] <= state)
                                              & (state <= self.target[:, 1])):
            return "target"
        return None

    def _checked_action(self, action: object) -> np.ndarray:
        act = np.asarray(action, dtype=np.float64)
        if act.shape != (2,) or not np.all(np.isfinite(act)):
            raise EnvInputError(f"action must be a finite array of shape (2,), got {action!r}")
        low, high = self.action_space.low, self.action_space.high
        if np.any(act < low) or np.any(act > high):
            raise EnvInputError(f"action={act.tolist()} is outside the action space "
                                f"[{low.tolist()}, {high.tolist()}]")
        return act

    def _checked_state(self, value: object, name: str) -> np.ndarray:
        state = as_batch(name, np.reshape(np.asarray(value, dtype=np.float64), (1, -1)), 3)[0]
        state = state.copy()
        state[2] = wrap_angle(state[2])
        check_in_box(name, state[None, :2], DOMAIN[:2], self.simulator.state_names[:2])
        if _in_boxes(state, self.obstacles):
            raise EnvInputError(f"{name}={state.tolist()} lies inside an obstacle")
        return state

    def _sample_initial_state(self) -> np.ndarray:
        if self._initial_fn is not None:
            return self._checked_state(self._initial_fn(self.np_random), "initial_state()")
        box = DOMAIN if self._initial_box is None else self._initial_box
        for _ in range(10_000):
            state = self.np_random.uniform(box[:, 0], box[:, 1])
            state[2] = wrap_angle(state[2])
            if self._termination_reason(state) is None:
                return state
        raise EnvInputError(f"initial_state box {box.tolist()} has (almost) no state outside "
                            "the target and obstacles inside the domain")

    def _draw_frame(self) -> np.ndarray:
        canvas = Canvas(400, 400, (-2.0, 2.0), (-2.0, 2.0), background=(250, 250, 250))
        if self.target is not None:
            canvas.box(self.target[0], self.target[1], fill=(170, 225, 170),
                       outline=(40, 140, 40))
        for ob in self.obstacles:
            canvas.box(ob[0], ob[1], fill=(225, 160, 160), outline=(160, 40, 40))
        path = np.array(self._trajectory)[:, :2]
        canvas.polyline(path, fill=(60, 90, 200), width=2)
        px, py, th = self._state
        heading = np.array([np.cos(th), np.sin(th)])
        normal = np.array([-heading[1], heading[0]])
        centre = np.array([px, py])
        tri = np.array([centre + 0.12 * heading, centre - 0.07 * heading + 0.06 * normal,
                        centre - 0.07 * heading - 0.06 * normal])
        canvas.polygon(tri, fill=(30, 30, 30))
        return canvas.to_array()
