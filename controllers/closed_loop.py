"""A saved controller meets its environment: the environment, the action table, the policy.

A controller file names its environment (`env_id`, `env_kwargs`, `period`) and carries its
action map as data, `actions`: one row `{"input": {u: value}, "action": [...], "cost": c}` per
input of the controller, so any program (in Python or not) can replay it without the code
that synthesized it. The policy picks the allowed input of least cost (the first without
costs) and, where the file names idle controls, falls back to them outside the winning set.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium
import numpy as np

from controllers.hold import HoldAction
from controllers.policy import ControllerPolicy
from redax import MemorylessController
from redax.errors import PersistError


def action_table(controller: MemorylessController,
                 action_of: Callable[[Mapping[str, float]], Any],
                 cost: Callable[[Mapping[str, float]], float] | None = None
                 ) -> list[dict[str, Any]]:
    """The rows `{"input", "action", "cost"}` of every input of `controller` (JSON data)."""
    return [{"input": dict(u), "action": np.asarray(action_of(dict(u)), dtype=float)
             .reshape(-1).tolist(), "cost": None if cost is None else float(cost(dict(u)))}
            for u in controller.inputs()]


def table_maps(path: str, controller: MemorylessController, table: list[dict[str, Any]]
               ) -> tuple[Callable[[Mapping[str, float]], np.ndarray],
                          Callable[[Mapping[str, float]], float] | None]:
    """The action map and the cost (None when the table has none) of an action table; refuse
    a table that misses an input of the controller."""
    names = list(controller.controls)
    rows = {tuple(float(r["input"][n]) for n in names): r for r in table}
    missing = [dict(u) for u in controller.inputs()
               if tuple(float(u[n]) for n in names) not in rows]
    if missing:
        raise PersistError(f"{path!r}: its action table has no row for the inputs {missing}")

    def row(u: Mapping[str, float]) -> dict[str, Any]:
        return rows[tuple(float(u[n]) for n in names)]

    def action_of(u: Mapping[str, float]) -> np.ndarray:
        return np.asarray(row(u)["action"], dtype=float)

    costed = all(r.get("cost") is not None for r in table)
    return action_of, (lambda u: float(row(u)["cost"])) if costed else None


def make_env(env_id: str, env_kwargs: Mapping[str, Any], period: int = 1,
             **make_kwargs: Any) -> gymnasium.Env:
    """`gymnasium.make(env_id, **env_kwargs)`, each action held for `period` steps; refuse an
    id that is not registered, naming those that are."""
    if env_id not in gymnasium.registry:
        known = ", ".join(sorted(k for k in gymnasium.registry if k.startswith("redax/")))
        raise PersistError(f"the environment {env_id!r} is not registered (known: {known})")
    env = gymnasium.make(env_id, **make_kwargs, **env_kwargs)
    return HoldAction(env, period) if period > 1 else env


def cheapest(cost: Callable[[Mapping[str, float]], float] | None) -> Any:
    """A policy `choice` picking the allowed input of least `cost` ("first" without one)."""
    if cost is None:
        return "first"

    def choose(obs: np.ndarray, candidates: list[dict[str, Any]]) -> int:
        return min(range(len(candidates)), key=lambda k: cost(candidates[k]))

    return choose


def policy_for(controller: MemorylessController, env: gymnasium.Env,
               action_of: Callable[[Mapping[str, float]], Any],
               idle: Mapping[str, float] | None = None,
               cost: Callable[[Mapping[str, float]], float] | None = None) -> ControllerPolicy:
    """The closed-loop policy: the cheapest allowed input, idle controls outside the winning
    set (raising there without them)."""
    fallback = action_of(dict(idle)) if idle else None
    return ControllerPolicy(controller, action_map=action_of, action_space=env.action_space,
                            choice=cheapest(cost),
                            on_outside="fallback" if fallback is not None else "raise",
                            fallback_action=fallback)


def reached_by(key: str | None) -> Callable[[dict[str, Any]], bool] | None:
    """`validate`'s `reached`: the environment's step info holds `key` true (None: no key)."""
    if key is None:
        return None
    return lambda info: bool(info.get(key))
