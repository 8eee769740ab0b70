"""Checkpoints: when a long computation saves itself, and the sampling stage's saved tasks.

`Checkpoint` says where and how often; games write theirs with
`redax.synthesis.game_checkpoint`.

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
from dataclasses import dataclass
from typing import Any, overload

import numpy as np

from redax.core.types import JSON, JSONObject
from redax.errors import PersistError
from redax.files.json_fields import json_object
from redax.files.persist import atomic_write, read_document

GAME_KIND = "game-checkpoint"
"""The kind of bundle a game checkpoint is."""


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
    config: Mapping[str, JSON] | None = None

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


@overload
def as_checkpoint(spec: CheckpointLike) -> Checkpoint: ...


@overload
def as_checkpoint(spec: None) -> None: ...


def as_checkpoint(spec: CheckpointLike | None) -> Checkpoint | None:
    """A `Checkpoint` from a path (saved every iteration) or a `Checkpoint`."""
    if spec is None or isinstance(spec, Checkpoint):
        return spec
    return Checkpoint(os.fspath(spec))


def checkpoint_config(path: str | os.PathLike) -> JSONObject:
    """The configuration recorded in a game checkpoint (checked, without loading its BDDs)."""
    payload = json_object(read_document(path, GAME_KIND).get("payload", {}), "payload")
    return dict(json_object(payload.get("config") or {}, "config"))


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
        """Write every result so far atomically (`redax.files.persist.atomic_write`)."""
        t0 = time.monotonic()
        arrays = {f"{k}.{j}": r for k, parts in self.results.items()
                  for j, r in enumerate(parts)}
        # numpy's stubs type `savez`'s keywords as its own options (allow_pickle: bool)
        named: dict[str, Any] = arrays
        atomic_write(self.checkpoint.path, lambda fh: np.savez(fh, **named), suffix=".npz")
        self._last = time.monotonic()
        self._unsaved, self._cost = 0, self._last - t0
