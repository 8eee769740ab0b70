"""Controllers in files: a `MemorylessController` or an `AutomatonController` written as a
bundle of `redax.files.persist` (its BDD roots, spaces and payload), and read back.

`controller_parts` and `controller_from` are the one way a controller enters a file; game
checkpoints and cascades use them too.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from redax.core.bdd import Manager, Node
from redax.core.interface import Interface
from redax.core.types import JSON, JSONObject
from redax.errors import PersistError
from redax.files.json_fields import json_int, json_ints, json_object, json_str, json_strings
from redax.files.persist import Bundle, jsonable, read_bundle, write_bundle
from redax.synthesis.automaton import Automaton
from redax.synthesis.controller import MemorylessController
from redax.synthesis.memory import AutomatonController


# ------------------------------------------------------------------------------------ controllers
def save_controller(path: str | os.PathLike, controller: MemorylessController, **extra: object
                    ) -> None:
    """Save a `MemorylessController`: its allowed pairs, its basins, spaces and precisions, plus
    `extra` metadata (how the abstraction was made, the game, the environment it is for)."""
    roots, payload = controller_parts(controller)
    payload["extra"] = jsonable(extra)
    variables = {**controller.states, **controller.controls}
    write_bundle(path, controller.mgr, Bundle("controller", roots, variables, payload))


def controller_parts(controller: MemorylessController, prefix: str = ""
                     ) -> tuple[dict[str, Node], JSONObject]:
    """The BDD roots (`allowed`, `level_k`, each named after `prefix`) and the JSON payload of
    a `MemorylessController`; `controller_from` reads them back. Every file that holds a
    controller (controllers, automaton controllers, game checkpoints) writes it this way."""
    roots = {f"{prefix}allowed": controller.allowed}
    roots.update({f"{prefix}level_{k}": z for k, z in enumerate(controller.levels)})
    payload: JSONObject = {
        "states": [*controller.states],
        "controls": [*controller.controls],
        "prec": {**controller.prec},
        "levels": len(controller.levels),
        "kind": controller.kind,
        "sound": bool(controller.sound),
    }
    return roots, payload


def controller_from(mgr: Manager, bundle: Bundle, payload: Mapping[str, JSON], prefix: str = ""
                    ) -> MemorylessController:
    """The `MemorylessController` that `controller_parts` wrote into `bundle` (roots named
    after `prefix`, `payload` its part of the bundle's payload). Files written before the game
    kind was keyed `"kind"` keep it under `"game"`; a missing field raises `KeyError`."""
    p = payload
    states = {n: bundle.variables[n] for n in json_strings(p["states"], "states")}
    controls = {n: bundle.variables[n] for n in json_strings(p["controls"], "controls")}
    prec = json_ints(p["prec"], "prec")
    for n, bits in prec.items():  # a variable no root depends on is declared too
        mgr.ensure_bits(n, bits)
    levels = [bundle.roots[f"{prefix}level_{k}"] for k in range(json_int(p["levels"], "levels"))]
    kind = json_str(p["kind"] if "kind" in p or "game" not in p else p["game"], "kind")
    return MemorylessController(mgr, states, controls, prec, bundle.roots[f"{prefix}allowed"],
                                levels, kind, bool(p["sound"]))


def load_controller(path: str | os.PathLike, mgr: Manager | None = None
                    ) -> MemorylessController:
    """Load a controller saved by `save_controller`; its `extra` metadata is in `.meta`."""
    mgr, b = read_bundle(path, mgr, kind="controller")
    try:
        ctrl = controller_from(mgr, b, b.payload)
    except KeyError as exc:
        raise PersistError(f"{os.fspath(path)!r} lacks the controller field {exc}") from exc
    ctrl.meta = json_object(b.payload.get("extra", {}), "extra")
    return ctrl


# ------------------------------------------------------------------------------------ with memory
def save_automaton_controller(path: str | os.PathLike, controller: AutomatonController,
                              **extra: object) -> None:
    """Save an `AutomatonController`: its product controller (as `save_controller`), the
    automaton, the automaton variable and the labels (BDD roots), plus `extra` metadata."""
    product = controller.product
    roots, payload = controller_parts(product)
    roots.update({f"label_{n}": s.pred for n, s in controller.labels.items()})
    payload.update(automaton=controller.automaton.to_dict(), var=controller.var,
                   labels={n: {"inputs": [*s.inputs], "prec": {**s.prec}}
                           for n, s in controller.labels.items()}, extra=jsonable(extra))
    variables = {**product.states, **product.controls}
    write_bundle(path, product.mgr, Bundle("automaton-controller", roots, variables, payload))


def load_automaton_controller(path: str | os.PathLike, mgr: Manager | None = None
                              ) -> AutomatonController:
    """Load a controller saved by `save_automaton_controller` (its `extra` in `.meta`)."""
    mgr, b = read_bundle(path, mgr, kind="automaton-controller")
    p = b.payload
    try:
        saved = {n: json_object(d, f"label {n!r}")
                 for n, d in json_object(p["labels"], "labels").items()}
        labels = {n: Interface(mgr, {x: b.variables[x]
                                     for x in json_strings(d["inputs"], "inputs")},
                               {}, b.roots[f"label_{n}"], bits=json_ints(d["prec"], "prec"))
                  for n, d in saved.items()}
        ctrl = AutomatonController(controller_from(mgr, b, p),
                                   Automaton.from_dict(json_object(p["automaton"], "automaton")),
                                   labels, json_str(p["var"], "var"))
    except KeyError as exc:
        raise PersistError(f"{os.fspath(path)!r} lacks the controller field {exc}") from exc
    ctrl.meta = json_object(p.get("extra", {}), "extra")
    return ctrl
