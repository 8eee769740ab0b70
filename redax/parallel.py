"""Where sampling runs: in-process, a local process pool, or any `concurrent.futures.Executor`.

Tasks are plain functions of picklable arguments returning numpy arrays (CUDD managers and
their nodes never cross processes: the parent builds the BDDs). A `shared` object (the
simulator and the over-approximator) is handed to every task as its first argument: in-process
it is the caller's own object, in a local pool it is sent once to each worker and kept there (so
a simulator's caches, e.g. a physics world of bodies, survive from task to task), and on another
executor it travels with each task. Results come back in task order whatever the executor, so
the same tasks give the same arrays serially and in parallel. Dask (`client.get_executor()`)
and Ray executors work the same way.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from typing import Any

from tqdm.auto import tqdm

from redax.errors import RedaxError

ExecutorChoice = Executor | str | None
"""An executor, or "serial" (in-process), "process" (a local pool), "auto" / None (a pool for
large jobs, in-process otherwise)."""

_WORKER_SHARED: list[Any] = []


def _init_worker(shared: Any) -> None:
    _WORKER_SHARED[:] = [shared]


def _call_in_worker(fn: Callable[..., Any], *args: Any) -> Any:
    return fn(_WORKER_SHARED[0], *args)


def run_tasks(fn: Callable[..., Any], tasks: Sequence[tuple], shared: Any = None,
              executor: ExecutorChoice = "serial", *, large: bool = False,
              progress: bool = False, desc: str = "sampling") -> list[Any]:
    """`[fn(shared, *t) for t in tasks]` on the chosen executor; `large` tells "auto" to use a
    local process pool (one worker per core)."""
    kind = executor if isinstance(executor, str) or executor is None else None
    if kind not in (None, "auto", "serial", "process") and not isinstance(executor, Executor):
        raise RedaxError(f"unknown executor {executor!r}: use an Executor, 'serial', 'process' "
                         "or 'auto'")
    if kind in (None, "auto"):
        kind = "process" if large and len(tasks) > 1 else "serial"
    bar = tqdm(total=len(tasks), desc=desc, disable=not progress, leave=False)
    try:
        if kind == "serial":
            out = []
            for t in tasks:
                out.append(fn(shared, *t))
                bar.update()
            return out
        if kind == "process":
            workers = min(os.cpu_count() or 1, len(tasks))
            with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker,
                                     initargs=(shared,)) as pool:
                return _gather([pool.submit(_call_in_worker, fn, *t) for t in tasks], bar)
        return _gather([executor.submit(fn, shared, *t) for t in tasks], bar)
    finally:
        bar.close()


def _gather(futures: list, bar: tqdm) -> list[Any]:
    out = []
    for f in futures:
        out.append(f.result())
        bar.update()
    return out
