"""Zero-order hold: one controller step is `period` environment steps under the same action.

A controller synthesized with `InterfaceSpec.period = p` guarantees where the state is after p
simulator steps; `HoldAction(env, p)` makes one step of the wrapped environment exactly that:

    (o_{t+p}, sum of rewards, terminated, truncated, info) = step(a) applied p times,

stopping early when an intermediate step terminates or truncates. `info` is that of the last
step taken, plus `frames` (the number of steps taken) and `frame_observations` (their
observations, `(frames, d)`), so a trajectory can be drawn frame by frame.
"""

from __future__ import annotations

from typing import SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.core import ActType, ObsType

from redax import ControllerError


class HoldAction(gym.Wrapper[ObsType, ActType, ObsType, ActType],
                 gym.utils.RecordConstructorArgs):
    """Repeat every action for `period` steps of the wrapped environment (see the module)."""

    def __init__(self, env: gym.Env[ObsType, ActType], period: int) -> None:
        if isinstance(period, bool) or not isinstance(period, int | np.integer) or period < 1:
            raise ControllerError(f"period must be a positive integer, got {period!r}")
        gym.utils.RecordConstructorArgs.__init__(self, period=int(period))
        gym.Wrapper.__init__(self, env)
        self.period = int(period)

    def step(self, action: ActType
             ) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, object]]:
        """`period` steps of the wrapped environment under `action` (fewer if it ends)."""
        total = 0.0
        frames = []
        for _ in range(self.period):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            frames.append(np.array(obs, copy=True))
            if terminated or truncated:
                break
        info = dict(info)
        info["frames"] = len(frames)
        info["frame_observations"] = np.stack(frames)
        return obs, total, terminated, truncated, info
