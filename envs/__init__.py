"""Gymnasium environments and batched black-box simulators for redax.

Importing this package registers ``redax/Dubins-v0`` (TimeLimit 200 steps) and
``redax/LunarLander-v0`` (TimeLimit 1000 frames), so ``gymnasium.make("redax/Dubins-v0")``
works after ``import envs`` and ``gymnasium.make("envs:redax/Dubins-v0")`` works without it.
This package imports gymnasium, pymunk, numpy and Pillow only (never redax or controllers).
"""

from __future__ import annotations

import gymnasium

from envs.dubins import DubinsEnv, DubinsSimulator
from envs.errors import EnvInputError
from envs.lunar_lander import (
    PAD_HALF_WIDTH,
    REGION,
    LanderSimulator,
    LunarLanderEnv,
    action_to_paper,
    paper_to_action,
)
from envs.simulator import Simulator, wrap_angle

__all__ = [
    "DubinsEnv",
    "DubinsSimulator",
    "EnvInputError",
    "LanderSimulator",
    "LunarLanderEnv",
    "PAD_HALF_WIDTH",
    "REGION",
    "Simulator",
    "action_to_paper",
    "paper_to_action",
    "wrap_angle",
]

_ENVIRONMENTS = {
    "redax/Dubins-v0": ("envs.dubins:DubinsEnv", 200),
    "redax/LunarLander-v0": ("envs.lunar_lander:LunarLanderEnv", 1000),
}

for _env_id, (_entry_point, _steps) in _ENVIRONMENTS.items():
    if _env_id not in gymnasium.registry:
        gymnasium.register(id=_env_id, entry_point=_entry_point, max_episode_steps=_steps)
