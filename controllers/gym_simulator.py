"""A Gymnasium environment whose state can be set, as a batched black-box simulator for redax.

    x_{t+1} = env.step(x_t, u)   (set the state, step, read the state back)

The state is set and read by `set_state(env, x)` / `get_state(env)`; by default the attribute
`env.unwrapped.state`, where Gymnasium's classic-control environments keep theirs. Steps go to
`env.unwrapped`, so no time limit or termination ends a sample. Rows are batched through one
environment copy per process (a `redax.abstraction.parallel` executor pickles the simulator, and
each worker makes its own copy), or through a vector environment of `vector` copies stepped together
(`gymnasium.vector.AsyncVectorEnv`, reset where a copy terminates, with the attribute
`state_attr` set and read in each copy).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium.vector import AsyncVectorEnv

from redax.errors import SpaceError

StateGet = Callable[[gymnasium.Env], npt.ArrayLike]
StateSet = Callable[[gymnasium.Env, np.ndarray], None]


def _get(env: gymnasium.Env) -> np.ndarray:
    inner: Any = env.unwrapped  # any environment keeping its state in `state`
    return np.asarray(inner.state, dtype=float)


def _set(env: gymnasium.Env, x: np.ndarray) -> None:
    inner: Any = env.unwrapped  # any environment keeping its state in `state`
    inner.state = np.array(x, dtype=float)


class GymSimulator:
    """A batched simulator (`redax.abstraction.build.System`) of the environment `env_id`.

    `state_names`, `state_bounds` (d, 2), `periodic`: the state the controller sees;
    `control_names`, `control_bounds` (m, 2): the controls; `to_action(u)`: a control row ->
    the environment's action (default: an int for a `Discrete` action space, an array of the
    action space's dtype otherwise); `get_state` / `set_state`: see the module docstring;
    `vector`: step a vector environment of that many copies (0: one environment).
    """

    def __init__(self, env_id: str, state_names: Sequence[str], state_bounds: npt.ArrayLike,
                 control_names: Sequence[str], control_bounds: npt.ArrayLike,
                 periodic: Sequence[bool] | None = None, *,
                 env_kwargs: Mapping[str, object] | None = None,
                 get_state: StateGet | None = None, set_state: StateSet | None = None,
                 to_action: Callable[[np.ndarray], object] | None = None, vector: int = 0,
                 state_attr: str = "state") -> None:
        self.env_id = env_id
        # the options of whatever environment `env_id` names: gymnasium.make takes them as Any
        self.env_kwargs: dict[str, Any] = dict(env_kwargs or {})
        self.state_names, self.control_names = tuple(state_names), tuple(control_names)
        self.state_bounds = np.asarray(state_bounds, dtype=float).reshape(-1, 2)
        self.control_bounds = np.asarray(control_bounds, dtype=float).reshape(-1, 2)
        self.periodic = tuple(periodic) if periodic is not None else \
            (False,) * len(self.state_names)
        if len(self.state_bounds) != len(self.state_names):
            raise SpaceError(f"state_bounds has {len(self.state_bounds)} rows for the states "
                             f"{list(self.state_names)}")
        self.get_state, self.set_state = get_state or _get, set_state or _set
        self.to_action, self.vector, self.state_attr = to_action, int(vector), state_attr
        if self.vector and (get_state or set_state):
            raise SpaceError("a vector environment sets its copies' state through state_attr; "
                             "user get_state / set_state need vector=0")
        self._env: gymnasium.Env | None = None
        self._vec: AsyncVectorEnv | None = None
        self._check_settable()

    def __getstate__(self) -> dict[str, object]:
        return {**self.__dict__, "_env": None, "_vec": None}

    def close(self) -> None:
        """Close the environments this simulator made."""
        for e in (self._env, self._vec):
            if e is not None:
                e.close()
        self._env = self._vec = None

    @property
    def env(self) -> gymnasium.Env:
        """This process's environment copy (made on first use)."""
        if self._env is None:
            self._env = gymnasium.make(self.env_id, **self.env_kwargs)
            self._env.reset(seed=0)
        return self._env

    def _check_settable(self) -> None:
        x = self.state_bounds.mean(axis=1)
        attr = self.state_attr if self.vector or self.set_state is _set else None
        if attr is not None and not hasattr(self.env.unwrapped, attr):
            raise SpaceError(f"the state of {self.env_id} cannot be set: its unwrapped "
                             f"environment has no attribute {attr!r}; give set_state(env, x) "
                             "and get_state(env)")
        try:
            self.set_state(self.env, x)
            back = np.asarray(self.get_state(self.env), dtype=float).reshape(-1)
        except (AttributeError, TypeError, ValueError) as exc:
            raise SpaceError(f"the state of {self.env_id} cannot be set: {exc!r}; give "
                             "set_state(env, x) and get_state(env)") from None
        if back.shape != x.shape or not np.allclose(back, x):
            raise SpaceError(f"the state of {self.env_id} cannot be set: set to {x.tolist()}, "
                             f"it reads back {back.tolist()}; give set_state / get_state")

    def _action(self, u: np.ndarray) -> object:
        if self.to_action is not None:
            return self.to_action(u)
        space = self.env.action_space
        if isinstance(space, gymnasium.spaces.Discrete):
            return int(round(float(u[0])))
        return np.asarray(u, dtype=space.dtype).reshape(space.shape)

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        """The (N, d) states `steps` environment steps after `states` under held `controls`."""
        x = np.asarray(states, dtype=float)
        u = np.asarray(controls, dtype=float)
        if x.ndim != 2 or x.shape[1] != len(self.state_names) or u.shape[0] != len(x):
            raise SpaceError(f"states must be (N, {len(self.state_names)}) and controls "
                             f"(N, {len(self.control_names)}), got {x.shape} and {u.shape}")
        if self.vector:
            return self._step_vector(x, u, steps)
        env, out = self.env.unwrapped, np.empty_like(x)
        for i in range(len(x)):
            self.set_state(env, x[i])
            action = self._action(u[i])
            for _ in range(steps):
                env.step(action)
            out[i] = self.get_state(env)
        return out

    def _step_vector(self, x: np.ndarray, u: np.ndarray, steps: int) -> np.ndarray:
        if self._vec is None:
            make = [lambda: gymnasium.make(self.env_id, **self.env_kwargs).unwrapped] * self.vector
            self._vec = AsyncVectorEnv(make, autoreset_mode=gymnasium.vector.AutoresetMode.DISABLED)
            self._vec.reset(seed=0)
        vec, n, out = self._vec, self.vector, np.empty_like(x)
        for s in range(0, len(x), n):
            rows = slice(s, min(s + n, len(x)))
            k = rows.stop - rows.start
            cur = [*x[rows], *[x[rows][0]] * (n - k)]
            given = [self._action(r) for r in u[rows]]
            acts = np.array(given + [given[0]] * (n - k))
            vec.set_attr(self.state_attr, [np.array(c) for c in cur])
            for _ in range(steps):
                _, _, term, trunc, _ = vec.step(acts)
                done = np.asarray(term) | np.asarray(trunc)
                if done.any():
                    cur = [np.asarray(c, dtype=float) for c in vec.get_attr(self.state_attr)]
                    vec.reset(options={"reset_mask": done})
                    vec.set_attr(self.state_attr, cur)
            got = vec.get_attr(self.state_attr)
            out[rows] = np.array([np.asarray(g, dtype=float) for g in got[:k]])
        return out

    def __repr__(self) -> str:
        return f"GymSimulator({self.env_id!r}, states={list(self.state_names)})"
