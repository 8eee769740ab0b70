"""Where sampling runs: in-process, a local process pool, or any `concurrent.futures.Executor`.

Tasks are plain functions of picklable arguments returning numpy arrays (CUDD managers and
their nodes never cross processes: the parent builds the BDDs). Results come back in task order
whatever the executor, so the same tasks give the same arrays serially and in parallel. Dask
(`client.get_executor()`) and Ray executors work the same way.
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


def run_tasks(fn: Callable[..., Any], tasks: Sequence[tuple], executor: ExecutorChoice = "serial",
              *, large: bool = False, progress: bool = False, desc: str = "sampling"
              ) -> list[Any]:
    """`[fn(*t) for t in tasks]`, on the chosen executor; `large` tells "auto" to use a pool."""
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
                out.append(fn(*t))
                bar.update()
            return out
        if kind == "process":
            workers = min(os.cpu_count() or 1, len(tasks))
            with ProcessPoolExecutor(max_workers=workers) as pool:
                return _gather(pool, fn, tasks, bar)
        return _gather(executor, fn, tasks, bar)
    finally:
        bar.close()


def _gather(pool: Executor, fn: Callable[..., Any], tasks: Sequence[tuple], bar: tqdm
            ) -> list[Any]:
    futures = [pool.submit(fn, *t) for t in tasks]
    out = []
    for f in futures:
        out.append(f.result())
        bar.update()
    return out
