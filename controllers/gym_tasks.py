"""Closed loops on unmodified Gymnasium environments whose state is set from outside.

- `SetStateOnReset`: `reset(options={"state": x})` resets the environment, then sets its state
  to x (`set_state`, default `env.unwrapped.state`) and observes it (`observe`), so
  `controllers.validate` can start runs in the winning set of any such environment.
- `ScalarAction`: a policy whose one-entry actions become the `int` a `Discrete` space takes.
- `terminated_success`, `stays_inside`: the `success` rules of `validate_from_reset` for a
  task won by its own termination (MountainCar's flag) and for a task won by staying in a box
  from some step until the time limit (Pendulum upright).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium
import numpy as np
import numpy.typing as npt

from controllers.automaton_policy import AutomatonPolicy
from controllers.policy import ControllerPolicy
from controllers.validate import Success
from redax import MemorylessController
from redax.synthesis.memory import AutomatonController


def _observe(env: gymnasium.Env) -> object:
    inner: Any = env.unwrapped  # any environment: its own `_get_obs` or `state`
    if hasattr(inner, "_get_obs"):
        return inner._get_obs()
    return np.asarray(inner.state, dtype=env.observation_space.dtype)


def _set(env: gymnasium.Env, x: np.ndarray) -> None:
    inner: Any = env.unwrapped  # any environment keeping its state in `state`
    inner.state = np.array(x, dtype=float)


class SetStateOnReset(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """`reset(options={"state": x})` starts the episode in state x (see the module docstring);
    `set_state(env, x)` writes it (default: `env.unwrapped.state = x`), `observe(env)` reads
    the observation (default: the environment's `_get_obs()`, else its state), `to_state` maps
    a controller state point to the environment's state (default: itself)."""

    def __init__(self, env: gymnasium.Env,
                 set_state: Callable[[gymnasium.Env, np.ndarray], None] | None = None,
                 observe: Callable[[gymnasium.Env], object] | None = None,
                 to_state: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self, set_state=set_state,
                                                       observe=observe, to_state=to_state)
        gymnasium.Wrapper.__init__(self, env)
        self.set_state = _set if set_state is None else set_state
        self.observe = _observe if observe is None else observe
        self.to_state = to_state

    def reset(self, *, seed: int | None = None, options: dict[str, object] | None = None
              ) -> tuple[object, dict[str, object]]:
        opts = dict(options or {})
        state = opts.pop("state", None)
        obs, info = self.env.reset(seed=seed, options=opts or None)
        if state is None:
            return obs, info
        x = np.asarray(state, dtype=float)
        self.set_state(self.env, x if self.to_state is None else self.to_state(x))
        return self.observe(self.env), info


class ScalarAction:
    """`policy` with each action `[a]` returned as `int(a)` (for a `Discrete` action space);
    `last_info` and `controller` are the policy's."""

    def __init__(self, policy: ControllerPolicy | AutomatonPolicy) -> None:
        self.policy = policy
        self.controller: MemorylessController | AutomatonController | None = policy.controller

    @property
    def last_info(self) -> dict[str, object]:
        return self.policy.last_info

    def __call__(self, obs: npt.ArrayLike) -> int:
        return int(np.asarray(self.policy(obs)).reshape(-1)[0])


def terminated_success(trajectory: np.ndarray, terminated: bool, truncated: bool,
                       info: Mapping[str, object]) -> bool:
    """Success is the environment's own termination (before any truncation)."""
    return bool(terminated)


def stays_inside(inside: Callable[[np.ndarray], np.ndarray]) -> Success:
    """Success is `inside(observations)` holding from some step to the end of the run (the
    time limit): the run ended held in the set."""

    def success(trajectory: np.ndarray, terminated: bool, truncated: bool,
                info: Mapping[str, object]) -> bool:
        ok = np.asarray(inside(trajectory), dtype=bool)
        return bool(truncated and not terminated and ok[-1] and ok.any())

    return success


def entry_step(trajectory: np.ndarray, inside: Callable[[np.ndarray], np.ndarray]) -> int | None:
    """The first step from which `inside` holds to the end of `trajectory` (None: never)."""
    ok = np.asarray(inside(trajectory), dtype=bool)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return 0 if len(bad) == 0 else int(bad[-1]) + 1


class StatesInTurn:
    """An `initial_state` for an environment that takes a callable: the given states, one per
    reset, in turn (to fly chosen starts, such as winning ones, through `reset`)."""

    def __init__(self, states: npt.ArrayLike) -> None:
        self.states = np.array(states, dtype=float)
        self.next = 0

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        state = self.states[self.next % len(self.states)]
        self.next += 1
        return state.copy()
