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
import numpy.typing as npt

from controllers.hold import HoldAction
from controllers.policy import Choice, ControllerPolicy
from redax import MemorylessController
from redax.core.types import JSON, JSONObject
from redax.errors import PersistError


def action_table(controller: MemorylessController,
                 action_of: Callable[[Mapping[str, float]], npt.ArrayLike],
                 cost: Callable[[Mapping[str, float]], float] | None = None
                 ) -> list[JSONObject]:
    """The rows `{"input", "action", "cost"}` of every input of `controller` (JSON data)."""
    return [{"input": dict(u), "action": np.asarray(action_of(dict(u)), dtype=float)
             .reshape(-1).tolist(), "cost": None if cost is None else float(cost(dict(u)))}
            for u in controller.inputs()]


def _malformed(path: str, value: JSON, what: str) -> PersistError:
    return PersistError(f"{path!r}: its action table holds {value!r} where {what} belongs")


def _number(path: str, value: JSON) -> float:
    if value is None or isinstance(value, dict | list):
        raise _malformed(path, value, "a number")
    return float(value)


def table_maps(path: str, controller: MemorylessController, table: JSON
               ) -> tuple[Callable[[Mapping[str, float]], np.ndarray],
                          Callable[[Mapping[str, float]], float] | None]:
    """The action map and the cost (None when the table has none) of an action table; refuse
    a table that misses an input of the controller."""
    names = list(controller.controls)
    if not isinstance(table, list):
        raise _malformed(path, table, "a list of rows")
    entries: list[JSONObject] = []
    rows: dict[tuple[float, ...], JSONObject] = {}
    for r in table:
        inputs = r.get("input") if isinstance(r, dict) else None
        if not isinstance(r, dict) or not isinstance(inputs, dict):
            raise _malformed(path, r, "a row {'input': {u: value}, 'action', 'cost'}")
        entries.append(r)
        rows[tuple(_number(path, inputs[n]) for n in names)] = r
    missing = [dict(u) for u in controller.inputs()
               if tuple(float(u[n]) for n in names) not in rows]
    if missing:
        raise PersistError(f"{path!r}: its action table has no row for the inputs {missing}")

    def row(u: Mapping[str, float]) -> JSONObject:
        return rows[tuple(float(u[n]) for n in names)]

    def action_of(u: Mapping[str, float]) -> np.ndarray:
        return np.asarray(row(u)["action"], dtype=float)

    costed = all(r.get("cost") is not None for r in entries)
    return action_of, (lambda u: _number(path, row(u)["cost"])) if costed else None


def idle_controls(path: str, value: JSON) -> dict[str, float] | None:
    """The idle controls `{u: value}` a controller file names (None: it names none)."""
    if not value:
        return None
    if not isinstance(value, dict):
        raise PersistError(f"{path!r}: its idle controls are {value!r}, not {{u: value}}")
    return {u: _number(path, v) for u, v in value.items()}


def make_env(env_id: str, env_kwargs: Mapping[str, object], period: int = 1,
             **make_kwargs: object) -> gymnasium.Env:
    """`gymnasium.make(env_id, **env_kwargs)`, each action held for `period` steps; refuse an
    id that is not registered, naming those that are."""
    if env_id not in gymnasium.registry:
        known = ", ".join(sorted(k for k in gymnasium.registry if k.startswith("redax/")))
        raise PersistError(f"the environment {env_id!r} is not registered (known: {known})")
    # the options of whatever environment `env_id` names: gymnasium.make takes them as Any
    options: dict[str, Any] = dict(make_kwargs)
    kwargs: dict[str, Any] = dict(env_kwargs)
    env = gymnasium.make(env_id, **options, **kwargs)
    return HoldAction(env, period) if period > 1 else env


def cheapest(cost: Callable[[Mapping[str, float]], float] | None) -> Choice:
    """A policy `choice` picking the allowed input of least `cost` ("first" without one)."""
    if cost is None:
        return "first"

    def choose(obs: np.ndarray, candidates: list[dict[str, float]]) -> int:
        return min(range(len(candidates)), key=lambda k: cost(candidates[k]))

    return choose


def policy_for(controller: MemorylessController, env: gymnasium.Env,
               action_of: Callable[[Mapping[str, float]], npt.ArrayLike],
               idle: Mapping[str, float] | None = None,
               cost: Callable[[Mapping[str, float]], float] | None = None) -> ControllerPolicy:
    """The closed-loop policy: the cheapest allowed input, idle controls outside the winning
    set (raising there without them)."""
    fallback = action_of(dict(idle)) if idle else None
    return ControllerPolicy(controller, action_map=action_of, action_space=env.action_space,
                            choice=cheapest(cost),
                            on_outside="fallback" if fallback is not None else "raise",
                            fallback_action=fallback)


def reached_by(key: str | None) -> Callable[[Mapping[str, object]], bool] | None:
    """`validate`'s `reached`: the environment's step info holds `key` true (None: no key)."""
    if key is None:
        return None
    return lambda info: bool(info.get(key))
