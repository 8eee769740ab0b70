"""One call from a saved file to a policy: `load_policy(path)`.

A cascade file (`redax.pipeline.cascade_file`) becomes a `CascadePolicy` flying the model it names
in its metadata (`extra["model"]`, see CASCADE_MODELS), which pickles as the file's bytes
(`SavedCascadePolicy`); a controller file becomes a
`ControllerPolicy` with the action table, costs and idle controls its metadata holds
(`controllers.closed_loop`), as `redax rollout` replays it.
"""

from __future__ import annotations

import copy
import os
import tempfile
from typing import TypedDict, Unpack

import numpy as np

from controllers.cascade_policy import ActionOf, CascadePolicy, FreeFlight, InputCost
from controllers.closed_loop import cheapest, idle_controls, table_maps
from controllers.policy import ControllerPolicy, LoadOptions
from redax.errors import PersistError
from redax.files.persist import read_document
from redax.models.lander_cascade import flight_action, free_flight, side_cost
from redax.models.lander_model import powers_to_action
from redax.pipeline.cascade_file import KIND, SavedCascade, load_cascade
from redax.synthesis.controller_files import load_controller


class CascadeModel(TypedDict):
    """How one model's cascade meets its environment (see `CASCADE_MODELS`)."""

    slow: tuple[int, ...]
    fast: tuple[int, ...]
    action_of: ActionOf
    idle_action: np.ndarray
    cost: InputCost
    free_flight: FreeFlight


CASCADE_MODELS: dict[str, CascadeModel] = {
    "lunar_lander": {
        "slow": (0, 2, 1, 3),  # px, vx, py, vy of the observation (px, py, vx, vy, theta, omega)
        "fast": (4, 5),
        "action_of": flight_action,
        "idle_action": powers_to_action(0.0, 0.0),
        "cost": side_cost,
        "free_flight": free_flight,
    },
}
"""How each model's cascade meets its environment: the observation columns of the outer
states (in the outer controller's order, without `r`) and of the fast states, the action of an
(outer, inner) input pair, the idle action, the inner cost, and the free-flight predictor."""


class SavedCascadePolicy(CascadePolicy):
    """A `CascadePolicy` read from a cascade file. It pickles as the file's bytes and the
    policy's memory (`__reduce__`), and a copy loads those bytes again: saving the controllers
    anew would cost as much as the file did (half a minute for the lander's 6-million-node
    outer controller), for the same result."""

    def __init__(self, saved: SavedCascade, model: CascadeModel, source: bytes) -> None:
        super().__init__(saved.outer, saved.inner, saved.references, saved.initial,
                         saved.period, model["slow"], model["fast"], model["action_of"],
                         model["idle_action"], model["cost"], saved.start_box,
                         model["free_flight"])
        self.meta = saved.extra
        self.source = source

    def __reduce__(self) -> tuple[object, ...]:
        return (policy_of_bytes, (self.source,), {"_state": self._state,
                                                  "last_info": self.last_info})

    def __deepcopy__(self, memo: dict[int, object]) -> SavedCascadePolicy:
        """A deep copy of every attribute, as of any `CascadePolicy` (not a reload)."""
        new = object.__new__(type(self))
        new.__dict__.update(copy.deepcopy(self.__dict__, memo))
        return new


def policy_of_bytes(source: bytes) -> CascadePolicy | ControllerPolicy:
    """`load_policy` of a saved file's bytes."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "policy.redax")
        with open(path, "wb") as fh:
            fh.write(source)
        return load_policy(path)


def load_policy(path: str | os.PathLike, **options: Unpack[LoadOptions]
                ) -> CascadePolicy | ControllerPolicy:
    """The frame-rate policy of a saved cascade, or the policy of a saved controller
    (`options` go to `ControllerPolicy`: for a controller whose states are not the
    observation's columns, its `obs_map`; for a `Discrete` action space, `action_space`)."""
    kind = read_document(path).get("kind")
    if kind == KIND:
        saved = load_cascade(path)
        model = str(saved.extra.get("model", ""))
        if model not in CASCADE_MODELS:
            raise PersistError(f"{os.fspath(path)!r} is a cascade for the model {model!r}, "
                               f"which this redax cannot fly (known: {list(CASCADE_MODELS)})")
        with open(path, "rb") as fh:
            return SavedCascadePolicy(saved, CASCADE_MODELS[model], fh.read())
    if kind != "controller":
        raise PersistError(f"{os.fspath(path)!r} holds a {kind!r}; load_policy reads "
                           "controllers and cascades")
    controller = load_controller(path)
    meta = controller.meta
    if not meta.get("actions"):
        return ControllerPolicy(controller, **options)
    action_of, cost = table_maps(os.fspath(path), controller, meta["actions"])
    idle = idle_controls(os.fspath(path), meta.get("idle"))
    fallback = action_of(dict(idle)) if idle else None
    kwargs: LoadOptions = {"choice": cheapest(cost),
                             "on_outside": "fallback" if idle else "raise",
                             "fallback_action": fallback}
    kwargs.update(options)
    return ControllerPolicy(controller, action_map=action_of, **kwargs)
