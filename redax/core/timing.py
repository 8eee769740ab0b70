"""Wall and CPU seconds of a stage, the way every program of the project reports them."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def timed(seconds: dict[str, float], stage: str, fn: Callable[[], T]) -> T:
    """`fn()`, with its wall seconds in `seconds[stage]` and this process's CPU seconds in
    `seconds[stage + "_cpu"]`."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    seconds[stage] = time.perf_counter() - wall
    seconds[stage + "_cpu"] = time.process_time() - cpu
    return out
