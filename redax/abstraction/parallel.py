"""Where sampling runs: in-process, a local process pool, Dask, Ray, or any `Executor`.

Tasks are plain functions of picklable arguments returning numpy arrays (CUDD managers and
their nodes never cross processes: the parent builds the BDDs). A `shared` object (the
simulator and the over-approximator) is handed to every task as its first argument, and each
worker keeps one copy of it, so a simulator's caches (e.g. a physics world of bodies) survive
from task to task: in-process it is the caller's own object; a pool made per call sends it once
to each worker; a pool from `open_executor` lives across calls and sends its pickle with each
task, unpickled once per worker while the same objects are shared; Dask scatters it to every
worker once per shared object; Ray puts its pickle in the object store once; any other
executor sends it with each task. Shared objects are recognised by identity: do not mutate
them while an executor is open. Results come back in task order whatever the executor, so the
same tasks give the same arrays serially and in parallel.

Workers that die: a local pool whose worker dies (`BrokenProcessPool`) is replaced and every
task without a result is submitted again; Dask's nanny restarts a dead worker and its scheduler
re-runs the lost tasks; Ray retries tasks of dead workers (`max_retries`). Each task's result is
kept once, under its index, so nothing is lost or counted twice.

    with open_executor("dask", scheduler="tcp://head:8786") as ex:   # or workers=2: LocalCluster
        f = abstract(mgr, spec, system, sampler, overapprox, executor=ex)
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Protocol, TypeAlias, TypeVar, cast

from redax.core.progress import progress_bar
from redax.errors import RedaxError

if TYPE_CHECKING:  # imported where used: concurrent.futures pulls multiprocessing and logging
    from concurrent.futures import Executor, Future, ProcessPoolExecutor

R = TypeVar("R")
"""What a task returns."""

ExecutorChoice: TypeAlias = "Executor | LocalPool | DaskExecutor | RayExecutor | str | None"
"""An `Executor`, a `LocalPool`, a `DaskExecutor` / `RayExecutor`, or "serial" (in-process),
"process" (a local pool, one worker per core), "auto" / None (a pool for large jobs,
in-process otherwise)."""


class DaskClient(Protocol):
    """What `DaskExecutor` calls on its client (a `distributed.Client`)."""

    def get_executor(self, *, pure: bool) -> Executor: ...

    def scatter(self, data: object, *, broadcast: bool, hash: bool) -> object: ...

    def scheduler_info(self, *, n_workers: int) -> Mapping[str, Mapping[str, object]]: ...

    def close(self) -> object: ...


class Closable(Protocol):
    """A cluster (`distributed.LocalCluster`): what `DaskExecutor.close` shuts down."""

    def close(self) -> object: ...

KINDS = ("auto", "serial", "process", "thread", "dask", "ray")
"""The executor kinds `open_executor` knows."""

POOL_RESTARTS = 3
"""How many times a local pool whose worker died is replaced before giving up."""

_WORKER_SHARED: list[object] = []


def _init_worker(shared: object) -> None:
    _WORKER_SHARED[:] = [shared]


def _call_in_worker(fn: Callable[..., R], *args: object) -> R:
    return fn(_WORKER_SHARED[0], *args)


def _apply(fn: Callable[..., R], *args: object) -> R:
    return fn(*args)


_WORKER_CACHE: dict[str, object] = {}


def _call_cached(token: str, blob: bytes, fn: Callable[..., R], *args: object) -> R:
    shared = _WORKER_CACHE.get(token)
    if shared is None:  # keep the latest shared object only
        _WORKER_CACHE.clear()
        shared = _WORKER_CACHE[token] = pickle.loads(blob)
    return fn(shared, *args)


def _identity(obj: object) -> tuple[int, ...]:
    return tuple(map(id, obj)) if isinstance(obj, tuple) else (id(obj),)


class LocalPool:
    """A local process pool of `workers` processes (None: one per core). By default a pool is
    made per call; `persistent=True` keeps one pool until `close` (`open_executor` does)."""

    def __init__(self, workers: int | None = None, persistent: bool = False) -> None:
        self.workers, self.persistent = workers, persistent
        self._pool: ProcessPoolExecutor | None = None
        self._shared: dict[tuple[int, ...], tuple[object, str, bytes]] = {}

    def __repr__(self) -> str:
        return f"LocalPool(workers={self.workers}, persistent={self.persistent})"

    def pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(max_workers=self.workers or os.cpu_count() or 1)
        return self._pool

    def token(self, shared: object) -> tuple[str, bytes]:
        """A token and the pickle of `shared`, the same while the same objects are shared."""
        key = _identity(shared)
        if key not in self._shared:  # the objects are kept, so their ids are not reused
            self._shared[key] = (shared, f"{os.getpid()}-{len(self._shared)}-{key}",
                                 pickle.dumps(shared))
        return self._shared[key][1:]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
        self._pool, self._shared = None, {}


class DaskExecutor:
    """Tasks on a Dask cluster: `client` (a `distributed.Client`); `share` scatters an object
    to every worker once. `close` shuts down a cluster this object started."""

    def __init__(self, client: DaskClient, cluster: Closable | None = None) -> None:
        self.client, self.cluster = client, cluster
        self._executor = client.get_executor(pure=False)
        self._shared: dict[tuple[int, ...], tuple[object, object]] = {}

    def share(self, obj: object) -> object:
        """A future of `obj` on every worker, scattered once while the same objects are
        shared (the workers keep one deserialized copy, with its caches)."""
        key = _identity(obj)
        if key not in self._shared:
            self._shared[key] = (obj, self.client.scatter(obj, broadcast=True, hash=False))
        return self._shared[key][1]

    def submit(self, fn: Callable[..., R], *args: object) -> Future[R]:
        return self._executor.submit(fn, *args)

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info(n_workers=-1)["workers"])

    def close(self) -> None:
        self._shared = {}
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


@dataclass(frozen=True)
class _RayShared:
    token: str
    ref: object  # ray.ObjectRef of the pickle of the shared object


class RayExecutor:
    """Tasks on Ray (`ray.init` must have run); a task whose worker dies is retried up to
    `max_retries` times; `share` puts the pickle of an object in the object store once, and
    each worker process unpickles it once (so its caches survive from task to task)."""

    def __init__(self, max_retries: int = 3) -> None:
        ray = _require("ray", "ray")
        self._ray = ray
        self._remote = ray.remote(max_retries=max_retries)(_apply)
        self._shared: dict[tuple[int, ...], tuple[object, _RayShared]] = {}

    def share(self, obj: object) -> _RayShared:
        key = _identity(obj)
        if key not in self._shared:
            token = f"ray-{os.getpid()}-{len(self._shared)}-{key}"
            self._shared[key] = (obj, _RayShared(token, self._ray.put(pickle.dumps(obj))))
        return self._shared[key][1]

    def submit(self, fn: Callable[..., R], *args: object) -> Future[R]:
        if args and isinstance(args[0], _RayShared):
            h = args[0]
            return self._remote.remote(_call_cached, h.token, h.ref, fn, *args[1:]).future()
        return self._remote.remote(fn, *args).future()

    @property
    def workers(self) -> int:
        return int(self._ray.cluster_resources().get("CPU", 1))

    def close(self) -> None:
        self._shared = {}
        self._ray.shutdown()


def _require(module: str, extra: str) -> ModuleType:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise RedaxError(f"the {extra!r} executor needs {module}: pip install 'redax[{extra}]'"
                         ) from exc


@contextmanager
def open_executor(kind: str = "auto", *, scheduler: str | None = None,
                  workers: int | None = None) -> Iterator[ExecutorChoice]:
    """What `run_tasks` accepts for an executor kind of `KINDS`, closed on exit.

    "dask": a client of the scheduler at `scheduler`, or of a `LocalCluster` of `workers`
    single-threaded worker processes (default: one per core). "ray": Ray at address `scheduler`
    (None: a local Ray of `workers` CPUs). "process": a local pool of `workers` processes.
    "thread": a thread pool. "serial" / "auto": passed through.
    """
    if kind not in KINDS:
        raise RedaxError(f"unknown executor kind {kind!r}: use one of {KINDS}")
    if scheduler is not None and kind not in ("dask", "ray"):
        raise RedaxError(f"a scheduler address needs --executor dask or ray, not {kind!r}")
    if workers is not None and workers < 1:
        raise RedaxError(f"workers must be >= 1, got {workers}")
    if kind == "dask":
        distributed = _require("distributed", "dask")
        cluster = None
        if scheduler is None:
            import dask

            # Dask's nannies set MALLOC_TRIM_THRESHOLD_, which turns off glibc's adaptive mmap
            # threshold: every multi-megabyte numpy array of a sampling task is then mapped
            # and unmapped afresh (the lander sampled 1.4x slower than in a process pool).
            # They also write their variables into this process's environment, where later
            # process pools would inherit them: it is put back once the workers run.
            environ = dict(os.environ)
            with dask.config.set(
                    {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
                cluster = distributed.LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                                   threads_per_worker=1, processes=True,
                                                   dashboard_address=":0")
            for added in set(os.environ) - set(environ):
                del os.environ[added]
            os.environ.update(environ)
        client = distributed.Client(scheduler if cluster is None else cluster)
        if cluster is not None:  # `share` scatters to the workers connected at the time: all
            client.wait_for_workers(len(cluster.workers))
        dask_ex = DaskExecutor(client, cluster)
        try:
            yield dask_ex
        finally:
            dask_ex.close()
    elif kind == "ray":
        ray = _require("ray", "ray")
        ray.init(address=scheduler, num_cpus=None if scheduler else workers,
                 include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
        ray_ex = RayExecutor()
        try:
            yield ray_ex
        finally:
            ray_ex.close()
    elif kind == "thread":
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(workers or os.cpu_count() or 1) as threads:
            yield threads
    elif kind == "process":
        pool = LocalPool(workers, persistent=True)
        try:
            yield pool
        finally:
            pool.close()
    else:
        yield kind


def run_tasks(fn: Callable[..., R], tasks: Sequence[tuple[object, ...]], shared: object = None,
              executor: ExecutorChoice = "serial", *, large: bool = False,
              progress: bool = False, desc: str = "sampling",
              on_result: Callable[[int, R], None] | None = None,
              keep_results: bool = True) -> list[R]:
    """`[fn(shared, *t) for t in tasks]` on the chosen executor; `large` tells "auto" to use a
    local process pool (one worker per core). `on_result(i, r)` sees each result as it arrives
    (in completion order), e.g. to checkpoint finished tasks. With `keep_results=False` each
    result goes to `on_result` alone and `[]` is returned: none waits for the others."""
    pool = executor if isinstance(executor, LocalPool) else None
    kind = "auto" if executor is None else executor if isinstance(executor, str) else None
    if kind == "auto":
        kind = "process" if large and len(tasks) > 1 else "serial"
    if kind == "process":
        pool = LocalPool()
    if pool is None and kind != "serial" and not hasattr(executor, "submit"):
        raise RedaxError(f"unknown executor {executor!r}: use an Executor, 'serial', 'process' "
                         "or 'auto' (open_executor makes Dask and Ray ones)")
    bar = None
    if progress:
        bar = progress_bar(total=len(tasks), desc=desc, leave=False)
    out: dict[int, R | None] = {}

    def keep(i: int, r: R) -> None:
        out[i] = r if keep_results else None
        if bar is not None:
            bar.update()
        if on_result is not None:
            on_result(i, r)

    try:
        if pool is None and kind == "serial":
            for i, t in enumerate(tasks):
                keep(i, fn(shared, *t))
        elif pool is not None:
            _run_pool(fn, tasks, shared, pool, keep, out)
        else:
            # not a local pool nor "serial": an object with `submit` (checked above)
            remote = cast("Executor | DaskExecutor | RayExecutor", executor)
            handle = remote.share(shared) if hasattr(remote, "share") else shared
            futures = {remote.submit(fn, handle, *t): i for i, t in enumerate(tasks)}
            _collect(futures, keep)
    finally:
        if bar is not None:
            bar.close()
    return [cast(R, out[i]) for i in range(len(tasks))] if keep_results else []


def _run_pool(fn: Callable[..., R], tasks: Sequence[tuple[object, ...]], shared: object,
              pool: LocalPool, keep: Callable[[int, R], None], out: dict[int, R | None]
              ) -> None:
    """Local pool; a pool whose worker died is replaced and the unfinished tasks run again."""
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    for attempt in range(POOL_RESTARTS + 1):
        todo = [i for i in range(len(tasks)) if i not in out]
        if not todo:
            return
        try:
            if pool.persistent:
                token, blob = pool.token(shared)
                ex = pool.pool()
                _collect({ex.submit(_call_cached, token, blob, fn, *tasks[i]): i
                          for i in todo}, keep)
            else:
                n = min(pool.workers or os.cpu_count() or 1, len(todo))
                with ProcessPoolExecutor(max_workers=n, initializer=_init_worker,
                                         initargs=(shared,)) as ex:
                    _collect({ex.submit(_call_in_worker, fn, *tasks[i]): i for i in todo},
                             keep)
            return
        except BrokenProcessPool as exc:
            if pool.persistent:
                pool.close()
            if attempt == POOL_RESTARTS:
                raise RedaxError(f"sampling workers died {attempt + 1} times; "
                                 f"{len(tasks) - len(out)} of {len(tasks)} tasks unfinished"
                                 ) from exc


def _collect(futures: dict[Future[R], int], keep: Callable[[int, R], None]) -> None:
    """Hand each result to `keep` as it completes; the first failure is raised."""
    from concurrent.futures import FIRST_COMPLETED, wait

    pending = set(futures)
    try:
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in sorted(done, key=futures.__getitem__):
                keep(futures[f], f.result())
    finally:
        for f in pending:
            f.cancel()
