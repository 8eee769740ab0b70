"""A policy with memory, refined from an `AutomatonController`.

The memory `m` is the automaton state before the current observation (`q_init` at the start of
an episode). At an observation `o` with state point `x = obs_map(o)` the policy moves to
`q = δ(m, v(x))`, plays what a `ControllerPolicy` on the product plays at `(x, q)` and keeps
`m := q`. So `decide` / `__call__` must see every observation of an episode exactly once, after
`reset()`.

Stable-Baselines3: `predict(obs, state, episode_start)` carries the memory of each environment of
a batch in `state` (an `(N,)` int array; None at the start) and resets it to `q_init` where
`episode_start` is set; the policy's own memory is then left alone.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import gymnasium
import numpy as np
import numpy.typing as npt

from controllers.policy import ActionMap, Choice, ControllerPolicy, FallbackAction, ObsMap
from redax.synthesis.memory import AutomatonController


def _with_memory(obs_map: ObsMap, var: str) -> ObsMap:
    """The product's obs_map for rows `[observation..., m]`: the state map, then the memory."""
    if obs_map is None:
        return None
    if callable(obs_map):
        def rows(obs: np.ndarray) -> np.ndarray:
            x = np.asarray(obs_map(obs[:, :-1]), dtype=float).reshape(len(obs), -1)
            return np.column_stack([x, obs[:, -1]])
        return rows
    if isinstance(obs_map, Mapping):
        return {**obs_map, var: -1}
    return [*obs_map, -1]


class AutomatonPolicy:
    """Observation -> action with the automaton state as memory (see the module).

    The parameters are those of `ControllerPolicy`, for the system's states (`obs_map`) and
    controls; `controller` is an `AutomatonController`.
    """

    def __init__(self, controller: AutomatonController, obs_map: ObsMap = None,
                 action_map: ActionMap = None, *, choice: Choice = "progress",
                 seed: int | None = None, on_outside: str = "raise",
                 fallback_action: FallbackAction = None,
                 action_space: gymnasium.spaces.Space | None = None,
                 max_cells: int = 4_000_000) -> None:
        self.controller = controller
        self.policy = ControllerPolicy(controller.product, _with_memory(obs_map, controller.var),
                                       action_map,
                                       choice=choice, seed=seed, on_outside=on_outside,
                                       fallback_action=fallback_action,
                                       action_space=action_space, max_cells=max_cells)
        self.inputs, self.actions = self.policy.inputs, self.policy.actions
        self.memory = controller.initial_memory
        self.last_info: dict[str, object] = {}

    def __deepcopy__(self, memo: dict[int, object]) -> AutomatonPolicy:
        """A copy with its own memory and product policy, sharing the controller."""
        new = copy.copy(self)
        new.policy = copy.deepcopy(self.policy, memo)
        new.last_info = {}
        return new

    # ------------------------------------------------------------------ memory
    def reset(self) -> None:
        """Start an episode: the memory becomes `q_init`."""
        self.memory = self.controller.initial_memory

    def _rows(self, obs: npt.ArrayLike, memory: np.ndarray) -> np.ndarray:
        obs = np.atleast_2d(np.asarray(obs, dtype=float))
        return np.column_stack([obs, np.broadcast_to(memory, (len(obs),)).astype(float)])

    def state_points(self, observation: npt.ArrayLike) -> np.ndarray:
        """The system state points `(N, n_states)` of an observation or a batch."""
        obs = np.atleast_2d(np.asarray(observation, dtype=float))
        return self.policy.states_of(self._rows(obs, np.zeros(len(obs))))[:, :-1]

    def _advance(self, obs: npt.ArrayLike, memory: np.ndarray) -> np.ndarray:
        return self.controller.advance(memory, self.state_points(obs))

    def observe(self, observation: npt.ArrayLike) -> int:
        """Read one observation: `m := δ(m, v(x))`; returns the new automaton state index."""
        self.memory = int(self._advance(observation, np.array([self.memory]))[0])
        return self.memory

    @property
    def automaton_state(self) -> str:
        """The name of the automaton state the memory holds."""
        return self.controller.automaton.states[self.memory]

    # ------------------------------------------------------------------ decisions
    def decide(self, observation: npt.ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """Observe, then decide on the product: (action, info), info as `ControllerPolicy`'s
        plus `memory` (the automaton state index) and `automaton_state` (its name)."""
        q = self.observe(observation)
        action, info = self.policy.decide(self._rows(observation, np.array([q]))[0])
        info = {**info, "memory": q, "automaton_state": self.automaton_state}
        self.last_info = info
        return action, info

    def __call__(self, observation: npt.ArrayLike) -> np.ndarray:
        """The action for one observation (advancing the memory)."""
        return self.decide(observation)[0]

    def predict(self, observation: npt.ArrayLike, state: npt.ArrayLike | None = None,
                episode_start: npt.ArrayLike | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, np.ndarray]:
        """Stable-Baselines3's `predict`: `(actions, memories)` for an observation `(d,)` or a
        batch `(N, d)`; `state` holds the memories (None: `q_init`), reset where
        `episode_start` is set."""
        obs = np.asarray(observation, dtype=float)
        batch = np.atleast_2d(obs)
        init = self.controller.initial_memory
        mem = np.full(len(batch), init, dtype=np.int64) if state is None else \
            np.array(state, dtype=np.int64).reshape(len(batch))
        if episode_start is not None:
            mem = np.where(np.asarray(episode_start, dtype=bool).reshape(len(batch)), init, mem)
        mem = self._advance(batch, mem)
        actions, info = self.policy.decide_batch(self._rows(batch, mem))
        self.last_info = {**info, "memory": mem}
        return (actions if obs.ndim >= 2 else actions[0]), mem

    # ------------------------------------------------------------------ queries
    def allowed_indices(self, observation: npt.ArrayLike) -> np.ndarray:
        """Indices into `inputs` of the inputs allowed at an observation, at the current memory
        (call `observe` on it first)."""
        return self.policy.allowed_indices(self._rows(observation, np.array([self.memory]))[0])

    def __repr__(self) -> str:
        return f"AutomatonPolicy({self.controller.automaton!r}, memory={self.automaton_state!r})"
