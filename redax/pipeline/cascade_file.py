"""One file for a whole cascade: the outer controller and every inner step's controller.

A bundle of kind "cascade" (`redax.files.persist`) holds the outer controller's parts under the
prefix `outer/` and the controller of inner step number i under `inner/i/`. Its payload names
the references (in index order), the initial pseudo-reference, the outer period, the fast
states' start box, each step's source, target, switch time and per-frame envelope boxes, and
free-form metadata `extra` (the model the cascade flies, the environment it is for).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from redax.core.bdd import Manager
from redax.core.types import JSON, JSONObject
from redax.errors import PersistError
from redax.files.json_fields import json_float, json_int, json_list, json_object
from redax.files.persist import Bundle, jsonable, read_bundle, write_bundle
from redax.pipeline.cascade import INIT, InnerLoop
from redax.synthesis.controller import MemorylessController
from redax.synthesis.controller_files import controller_from, controller_parts

KIND = "cascade"


@dataclass
class SavedCascade:
    """A cascade as read back: the controllers and the payload they were saved with."""

    outer: MemorylessController
    inner: dict[tuple[str, str], MemorylessController]
    references: list[str]
    initial: str
    period: int
    start_box: dict[str, tuple[float, float]]
    frames: dict[tuple[str, str], int]
    extra: JSONObject


def save_cascade(path: str | os.PathLike, outer: MemorylessController, inner: InnerLoop,
                 **extra: object) -> None:
    """Write the outer controller and the inner loop (same manager) to one file."""
    if inner.initial is None:
        raise PersistError("a saved cascade needs the inner loop's initial box")
    roots, outer_payload = controller_parts(outer, "outer/")
    variables = {**outer.states, **outer.controls}
    steps = []
    for i, ((src, dst), step) in enumerate(inner.steps.items()):
        if step.controller.mgr is not outer.mgr:
            raise PersistError("the outer and inner controllers of a cascade must share one "
                               "manager to be saved together")
        r, p = controller_parts(step.controller, f"inner/{i}/")
        roots.update(r)
        variables.update({**step.controller.states, **step.controller.controls})
        steps.append({"source": src, "target": dst, "frames": step.frames,
                      "boxes": step.boxes, "inputs": step.inputs, "controller": p})
    payload = {"outer": outer_payload, "steps": steps, "references": list(inner.references),
               "initial": INIT, "period": inner.period, "start_box": dict(inner.initial),
               "extra": jsonable(extra)}
    write_bundle(path, outer.mgr, Bundle(KIND, roots, variables,
                                         json_object(jsonable(payload), "payload")))


def _interval(value: JSON) -> tuple[float, float]:
    """A saved `[lo, hi]`."""
    lo, hi = json_list(value, "an interval")
    return json_float(lo, "a bound"), json_float(hi, "a bound")


def load_cascade(path: str | os.PathLike, mgr: Manager | None = None) -> SavedCascade:
    """Read a file written by `save_cascade` (into `mgr`, or a fresh manager)."""
    mgr, b = read_bundle(path, mgr, kind=KIND)
    p = b.payload
    try:
        outer = controller_from(mgr, b, json_object(p["outer"], "outer"), "outer/")
        inner, frames = {}, {}
        for i, saved in enumerate(json_list(p["steps"], "steps")):
            s = json_object(saved, "a step")
            key = (str(s["source"]), str(s["target"]))
            inner[key] = controller_from(mgr, b, json_object(s["controller"], "a controller"),
                                         f"inner/{i}/")
            frames[key] = json_int(s["frames"], "frames")
        box = {x: _interval(v) for x, v in json_object(p["start_box"], "start_box").items()}
        refs = [str(r) for r in json_list(p["references"], "references")]
        return SavedCascade(outer, inner, refs, str(p["initial"]), json_int(p["period"], "period"),
                            box, frames, dict(json_object(p.get("extra", {}), "extra")))
    except (KeyError, TypeError, ValueError) as exc:
        raise PersistError(f"{os.fspath(path)!r} is not a complete cascade file: {exc!r}"
                           ) from exc

