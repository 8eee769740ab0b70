"""A shield: any agent acts, the controller vetoes.

The controller's inputs are a few control values with actions `action_map(u)`. An agent's action
`a` stands for its nearest control value, in the action space scaled by its bounds:

    near(a) = argmin_u sum_i ((action_map(u)_i - a_i) / (high_i - low_i))^2.

In the current cell `c` the action is allowed when `near(a)` is in `allowed(c)`; the shield then
does not intervene. Otherwise it intervenes and applies the allowed action nearest to `a` (same
distance). With `snap=True` (the default) an allowed action is applied as the exact action of
its control value, the input the abstraction was built for; with `snap=False` it passes
unchanged (the guarantee then holds only as far as the abstraction covers actions near the
control values). An intervention is counted only when the control value changes.

For a safety controller the applied action keeps the state in the invariant set Z (every allowed
input robustly leads into Z), so a run started in Z never leaves it, whatever the agent does.
Each step's `info["shield"]` says `intervened`, `proposed`, `applied`, `snapped` (the applied
action differs from the proposed one without an intervention) and `outside` (the state was
outside the winning set or the domain: nothing is allowed there, the action passes through
unless `on_outside="raise"`). `interventions` counts them in the episode, `total_interventions`
over the wrapper's life.

With an `AutomatonController` (or `AutomatonPolicy`) the shield carries the automaton state: it
resets the memory with the environment and reads every observation, so `A(c)` is the set allowed
at the current cell and automaton state.

`discrete=True` exposes `Discrete(len(policy.inputs))` instead: the agent picks an input by
index (an RL-friendly action space), replaced by the nearest allowed one when not allowed.

The shield is a `gymnasium.Wrapper` with `RecordConstructorArgs` (its recorded `controller` is
the ready policy), so `check_env` and `env.spec` take it, and it pickles with its policy.
"""

from __future__ import annotations

from typing import SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from controllers.automaton_policy import AutomatonPolicy
from controllers.policy import ActionMap, ControllerPolicy, ObsMap
from redax import ControllerError, MemorylessController
from redax.synthesis.memory import AutomatonController


class ControllerShield(gym.Wrapper[np.ndarray, np.ndarray | np.int64, np.ndarray, np.ndarray],
                       gym.utils.RecordConstructorArgs):
    """Wrap `env` so that only actions the controller allows reach it (see the module).

    `controller` is a `MemorylessController` (with `obs_map` / `action_map` as for
    `ControllerPolicy`) or a ready `ControllerPolicy`. `snap`: apply an allowed action as its
    control value's exact action (True) or unchanged (False).
    """

    def __init__(self, env: gym.Env,
                 controller: MemorylessController | ControllerPolicy
                 | AutomatonController | AutomatonPolicy,
                 obs_map: ObsMap = None, action_map: ActionMap = None, *,
                 discrete: bool = False, on_outside: str = "pass", snap: bool = True) -> None:
        gym.Wrapper.__init__(self, env)
        if on_outside not in ("pass", "raise"):
            raise ControllerError(f"on_outside must be 'pass' or 'raise', got {on_outside!r}")
        self.policy: ControllerPolicy | AutomatonPolicy
        if isinstance(controller, ControllerPolicy | AutomatonPolicy):
            self.policy = controller
        elif isinstance(controller, AutomatonController):
            self.policy = AutomatonPolicy(controller, obs_map, action_map, choice="first",
                                          action_space=env.action_space)
        else:
            self.policy = ControllerPolicy(controller, obs_map, action_map, choice="first",
                                           action_space=env.action_space)
        gym.utils.RecordConstructorArgs.__init__(self, controller=self.policy, discrete=discrete,
                                                 on_outside=on_outside, snap=snap)
        self.on_outside = on_outside
        self.snap = bool(snap)
        self.discrete = bool(discrete)
        box = env.action_space
        if not isinstance(box, gym.spaces.Box):
            raise ControllerError(f"the shield needs a Box action space, got {box}")
        span = np.asarray(box.high, dtype=float) - np.asarray(box.low, dtype=float)
        self._scale = np.where(np.isfinite(span) & (span > 0), span, 1.0).reshape(-1)
        if self.discrete:
            self.action_space = gym.spaces.Discrete(len(self.policy.inputs))
        self._dtype = box.dtype
        self._obs: np.ndarray | None = None
        self.interventions = 0
        self.total_interventions = 0

    def reset(self, *, seed: int | None = None, options: dict[str, object] | None = None
              ) -> tuple[np.ndarray, dict[str, object]]:
        """Reset the environment and the episode's intervention count."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = np.array(obs, dtype=float, copy=True)
        if isinstance(self.policy, AutomatonPolicy):
            self.policy.reset()
            self.policy.observe(self._obs)
        self.interventions = 0
        info = dict(info)
        info["shield"] = {"winning": bool(len(self.policy.allowed_indices(self._obs)))}
        return obs, info

    def shielded(self, action: npt.ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """The action the shield applies for a proposed one, and the record of the decision."""
        if self._obs is None:
            raise ControllerError("call reset() before step()")
        acts = self.policy.actions
        if self.discrete:
            j = int(np.asarray(action))
            if not 0 <= j < len(acts):
                raise ControllerError(f"action {action!r} is not an input index 0..{len(acts) - 1}")
            proposed: int | np.ndarray = j
            target = acts[j]
        else:
            target = np.asarray(action, dtype=float).reshape(-1)
            proposed = target.copy()
        allowed = self.policy.allowed_indices(self._obs)
        if not len(allowed):
            if self.on_outside == "raise":
                raise ControllerError(f"the state {self._obs.tolist()} is outside the winning "
                                      "set: the shield allows no action there")
            applied = target.copy()
            return applied, {"intervened": False, "proposed": proposed, "applied": applied.copy()
                             if not self.discrete else proposed, "snapped": False,
                             "outside": True}
        near = j if self.discrete else self._nearest(acts, target)
        intervened = near not in allowed
        if intervened:
            near = int(allowed[self._nearest(acts[allowed], target)])
        passes = not (intervened or self.snap or self.discrete)
        applied = target.copy() if passes else acts[near].copy()
        return applied, {"intervened": bool(intervened), "proposed": proposed,
                         "applied": near if self.discrete else applied.copy(),
                         "snapped": bool(not intervened and not self.discrete
                                         and not np.array_equal(applied, target)),
                         "outside": False}

    def _nearest(self, candidates: np.ndarray, action: np.ndarray) -> int:
        """The index of the candidate action nearest to `action` (scaled by the bounds)."""
        return int(np.argmin(np.sum(((candidates - action) / self._scale) ** 2, axis=1)))

    def step(self, action: npt.ArrayLike
             ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, object]]:
        """Apply the shielded action; `info["shield"]` records the decision."""
        applied, record = self.shielded(action)
        obs, reward, terminated, truncated, info = self.env.step(applied.astype(self._dtype))
        self._obs = np.array(obs, dtype=float, copy=True)
        if isinstance(self.policy, AutomatonPolicy):
            self.policy.observe(self._obs)
        if record["intervened"]:
            self.interventions += 1
            self.total_interventions += 1
        record["interventions"] = self.interventions
        info = dict(info)
        info["shield"] = record
        return obs, reward, terminated, truncated, info
