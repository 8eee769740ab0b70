"""Checkpoints: resume a game or the sampling stage where an interruption left it.

Game checkpoints (`GameCheckpoint`) are redax bundles (`redax.persist`: atomic, checksummed)
holding the current iterate `Z_k`, the game's own state (for reach games the allowed pairs, the
basins `B_0 ⊆ ... ⊆ B_k` and the last pairs; for safety games the last pairs), the trace, and the
controller so far. `ReachGame.run(checkpoint=Checkpoint(path, every=k, seconds=t))` writes one
every k iterations or t seconds and when the run ends; `run(resume=path)` restores them, so the
resumed iteration computes exactly the iterates an uninterrupted run computes (BDDs are
canonical: the same `Z_k` gives the same `Z_{k+1}`). `load_game_checkpoint(path).controller` is
the sound controller of the last completed iterate, usable on its own.

Sampling checkpoints (`SamplingCheckpoint`) are `.npz` files of finished tasks: each task's
successor boxes under a SHA-256 key of everything that determines them (its boxes, controls,
period, seed, output columns and the over-approximator's repr), so one file serves every
interface of a system, and a task whose inputs changed is simply sampled again.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redax.bdd import Manager, Node
from redax.controller import MemorylessController
from redax.errors import PersistError
from redax.persist import (
    Bundle,
    atomic_write,
    controller_from,
    controller_parts,
    read_bundle,
    read_document,
    write_bundle,
)
from redax.spaces import Space

GAME_KIND = "game-checkpoint"


@dataclass(frozen=True)
class Checkpoint:
    """Where and how often a long computation saves itself: every `every` iterations (tasks)
    or `seconds` seconds, whichever comes first (None: not on that criterion), and at the end
    (with `final=False` only at an interrupted end).

    `share` bounds the time spent saving to that fraction of the run: a due save waits until
    `(1 - share) / share` times the last save's duration has passed since it. `config` (plain
    JSON data: the run's flags) is recorded in every game checkpoint, for a resume to check.
    """

    path: str
    every: int | None = 1
    seconds: float | None = None
    share: float | None = None
    final: bool = True
    config: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.every is not None and self.every < 1:
            raise PersistError(f"checkpoint every must be >= 1, got {self.every}")
        if self.seconds is not None and not 0 <= self.seconds < math.inf:
            raise PersistError(f"checkpoint seconds must be finite and >= 0, got {self.seconds}")
        if self.share is not None and not 0 < self.share <= 1:
            raise PersistError(f"checkpoint share must be in (0, 1], got {self.share}")

    def due(self, count: int, last_time: float, last_cost: float = 0.0) -> bool:
        """Whether `count` units since the last save (at `last_time`, which took `last_cost`
        seconds), or the time since it, call for a save now."""
        since = time.monotonic() - last_time
        if self.share is not None and since * self.share < last_cost * (1 - self.share):
            return False
        if self.every is not None and count >= self.every:
            return True
        return self.seconds is not None and since >= self.seconds


CheckpointLike = Checkpoint | str | os.PathLike[str]
"""Where to save: a `Checkpoint`, or a path (saved every iteration)."""


def as_checkpoint(spec: CheckpointLike | None) -> Checkpoint | None:
    """A `Checkpoint` from a path (saved every iteration) or a `Checkpoint`."""
    if spec is None or isinstance(spec, Checkpoint):
        return spec
    return Checkpoint(os.fspath(spec))


# ------------------------------------------------------------------------------------ games
@dataclass
class GameCheckpoint:
    """A saved game: `kind`, the iterate `z`, the named state roots, the trace (dicts of
    `IterationRecord` fields), whether the fixed point was reached, and the controller so far
    (None when the checkpoint was written without one)."""

    kind: str
    z: Node
    roots: dict[str, Node]
    trace: list[dict[str, Any]]
    fixed_point: bool = False
    controller: MemorylessController | None = None
    payload: dict[str, Any] = field(default_factory=dict)


ResumeLike = GameCheckpoint | str | os.PathLike[str]
"""What a game resumes from: a loaded `GameCheckpoint`, or the path of one."""


def save_game_checkpoint(path: str | os.PathLike, mgr: Manager, kind: str,
                         variables: Mapping[str, Space], z: Node, roots: Mapping[str, Node],
                         trace: list[dict[str, Any]], fixed_point: bool,
                         controller: MemorylessController | None = None, stalled: bool = False,
                         predecessor: Mapping[str, Any] | None = None,
                         config: Mapping[str, Any] | None = None) -> None:
    """Write a game checkpoint atomically (see the module docstring); `stalled`: the last
    iteration changed nothing (the run stopped before checking for the fixed point);
    `predecessor`: the predecessor's `progress_state()` (e.g. a coarsening level); `config`:
    the run's configuration (see `checkpoint_config`)."""
    all_roots = {"z": z, **{f"state:{k}": v for k, v in roots.items()}}
    ctrl = None
    if controller is not None:
        ctrl_roots, ctrl = controller_parts(controller, _CONTROLLER)
        all_roots.update(ctrl_roots)
    payload = {"game": kind, "state_roots": list(roots), "trace": trace,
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
        roots = {k: b.roots[f"state:{k}"] for k in p["state_roots"]}
        c = p.get("controller")
        controller = None if c is None else controller_from(mgr, b, c, _CONTROLLER)
        return GameCheckpoint(p["game"], b.roots["z"], roots, list(p["trace"]),
                              bool(p["fixed_point"]), controller, p)
    except KeyError as exc:
        raise PersistError(f"{os.fspath(path)!r} lacks the checkpoint field {exc}") from exc


def checkpoint_config(path: str | os.PathLike) -> dict[str, Any]:
    """The configuration recorded in a game checkpoint (checked, without loading its BDDs)."""
    return dict(read_document(path, GAME_KIND).get("payload", {}).get("config") or {})


# ------------------------------------------------------------------------------------ sampling
def task_key(arrays: tuple, extra: str) -> str:
    """SHA-256 of a task's arguments (arrays by dtype, shape and bytes; others by repr)."""
    import hashlib  # imported on use, like zipfile: `import redax` stays light

    h = hashlib.sha256(extra.encode())
    for a in arrays:
        if isinstance(a, np.ndarray):
            a = np.ascontiguousarray(a)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(repr(a).encode())
        h.update(b"|")
    return h.hexdigest()


class SamplingCheckpoint:
    """Finished sampling tasks, saved to `checkpoint.path` (an `.npz` file) every `every`
    tasks or `seconds` seconds and on `flush`; earlier results are read at construction."""

    def __init__(self, checkpoint: CheckpointLike) -> None:
        self.checkpoint = as_checkpoint(checkpoint)
        self.results: dict[str, tuple[np.ndarray, ...]] = {}
        self._unsaved, self._last, self._cost = 0, time.monotonic(), 0.0
        path = self.checkpoint.path
        if os.path.exists(path):
            import zipfile

            try:
                parts: dict[str, dict[int, np.ndarray]] = {}
                with np.load(path) as data:
                    for name in data.files:
                        key, j = name.rsplit(".", 1)
                        parts.setdefault(key, {})[int(j)] = data[name]
                self.results = {k: tuple(v[j] for j in sorted(v)) for k, v in parts.items()}
            except (OSError, ValueError, zipfile.BadZipFile) as exc:
                raise PersistError(f"{path!r} is not a readable sampling checkpoint ({exc})"
                                   ) from exc

    def __contains__(self, key: str) -> bool:
        return key in self.results

    def __len__(self) -> int:
        return len(self.results)

    def get(self, key: str) -> tuple[np.ndarray, ...]:
        return self.results[key]

    def add(self, key: str, result: tuple[np.ndarray, ...]) -> None:
        """Record a finished task; save when due."""
        self.results[key] = tuple(np.asarray(r) for r in result)
        self._unsaved += 1
        if self.checkpoint.due(self._unsaved, self._last, self._cost):
            self.flush()

    def flush(self) -> None:
        """Write every result so far atomically (`redax.persist.atomic_write`)."""
        t0 = time.monotonic()
        arrays = {f"{k}.{j}": r for k, parts in self.results.items()
                  for j, r in enumerate(parts)}
        atomic_write(self.checkpoint.path, lambda fh: np.savez(fh, **arrays), suffix=".npz")
        self._last = time.monotonic()
        self._unsaved, self._cost = 0, self._last - t0
