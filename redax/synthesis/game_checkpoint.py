"""Game checkpoints: a game's iterate, its own state, its trace and its controller so far, in
one bundle (`redax.files.persist`: atomic, checksummed), and read back.

`ReachGame.run(checkpoint=Checkpoint(path, every=k, seconds=t))` writes one every k iterations
or t seconds and when the run ends; `run(resume=path)` restores it, so the resumed iteration
computes exactly the iterates an uninterrupted run computes (BDDs are canonical: the same `Z_k`
gives the same `Z_{k+1}`). `load_game_checkpoint(path).controller` is the sound controller of
the last completed iterate, usable on its own.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from redax.core.bdd import Manager, Node
from redax.core.spaces import Space
from redax.core.types import JSON, JSONObject
from redax.errors import PersistError
from redax.files.checkpoint import GAME_KIND
from redax.files.json_fields import json_list, json_object, json_str, json_strings
from redax.files.persist import Bundle, read_bundle, write_bundle
from redax.synthesis.controller import MemorylessController
from redax.synthesis.controller_files import controller_from, controller_parts


@dataclass
class GameCheckpoint:
    """A saved game: `kind`, the iterate `z`, the named state roots, the trace (dicts of
    `IterationRecord` fields), whether the fixed point was reached, and the controller so far
    (None when the checkpoint was written without one)."""

    kind: str
    z: Node
    roots: dict[str, Node]
    trace: list[JSONObject]
    fixed_point: bool = False
    controller: MemorylessController | None = None
    payload: JSONObject = field(default_factory=dict)


ResumeLike = GameCheckpoint | str | os.PathLike[str]
"""What a game resumes from: a loaded `GameCheckpoint`, or the path of one."""


def save_game_checkpoint(path: str | os.PathLike, mgr: Manager, kind: str,
                         variables: Mapping[str, Space], z: Node, roots: Mapping[str, Node],
                         trace: Sequence[Mapping[str, JSON]], fixed_point: bool,
                         controller: MemorylessController | None = None, stalled: bool = False,
                         predecessor: Mapping[str, JSON] | None = None,
                         config: Mapping[str, JSON] | None = None) -> None:
    """Write a game checkpoint atomically (see the module docstring); `stalled`: the last
    iteration changed nothing (the run stopped before checking for the fixed point);
    `predecessor`: the predecessor's `progress_state()` (e.g. a coarsening level); `config`:
    the run's configuration (see `checkpoint_config`)."""
    all_roots = {"z": z, **{f"state:{k}": v for k, v in roots.items()}}
    ctrl = None
    if controller is not None:
        ctrl_roots, ctrl = controller_parts(controller, _CONTROLLER)
        all_roots.update(ctrl_roots)
    payload: JSONObject = {"game": kind, "state_roots": [*roots], "trace": [dict(r) for r in trace],
               "fixed_point": bool(fixed_point), "stalled": bool(stalled), "controller": ctrl,
               "predecessor": dict(predecessor or {}), "config": dict(config or {})}
    write_bundle(path, mgr, Bundle(GAME_KIND, all_roots, dict(variables), payload))


_CONTROLLER = "controller:"
"""The prefix of the controller's roots in a game checkpoint."""


def load_game_checkpoint(path: str | os.PathLike, mgr: Manager | None = None) -> GameCheckpoint:
    """Read a game checkpoint (into `mgr`, or a fresh manager)."""
    mgr, b = read_bundle(path, mgr, kind=GAME_KIND)
    p = b.payload
    try:
        roots = {k: b.roots[f"state:{k}"] for k in json_strings(p["state_roots"], "state_roots")}
        c = p.get("controller")
        controller = None if c is None else controller_from(
            mgr, b, json_object(c, "controller"), _CONTROLLER)
        trace = [json_object(r, "a trace record") for r in json_list(p["trace"], "trace")]
        return GameCheckpoint(json_str(p["game"], "game"), b.roots["z"], roots, trace,
                              bool(p["fixed_point"]), controller, p)
    except KeyError as exc:
        raise PersistError(f"{os.fspath(path)!r} lacks the checkpoint field {exc}") from exc
