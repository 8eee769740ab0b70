"""Distributed sampling: Dask (LocalCluster), Ray and local pools give the serial interface (BDD
equality, same seed); a worker that dies has its batch re-run, nothing lost or counted twice;
checkpointed sampling resumes with only the missing tasks."""

from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

from envs import DubinsSimulator
from redax import Manager
from redax.abstraction.build import build, sample
from redax.abstraction.overapprox import Empirical, SoundBox
from redax.abstraction.parallel import LocalPool, open_executor, run_tasks
from redax.abstraction.samplers import RandomBoxes
from redax.files.checkpoint import SamplingCheckpoint
from redax.models.dubins import dubins_box, dubins_specs
from tests.scale.helpers import Counting, KillsItsWorkerOnce

EMP = {"k": 4, "relative": 0.1}
CHUNK = 1200  # boxes per task: 3000 samples, each simulated for 3 hidden ω values: 8 tasks


def _args(overapprox=None):
    return (dubins_specs(5)[0], DubinsSimulator(), RandomBoxes(3000, 0.1, seed=3),
            overapprox or Empirical(**EMP))


def _same_samples(a, b) -> None:
    for f in ("in_lo", "in_hi", "out_lo", "out_hi", "ok"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    assert a.meta == b.meta


@pytest.fixture(scope="module")
def serial():
    return sample(*_args(), executor="serial", chunk_size=CHUNK)


@pytest.fixture(scope="module")
def dask_cluster():
    pytest.importorskip("distributed", reason="the dask extra is not installed")
    with open_executor("dask", workers=2) as ex:
        yield ex


def test_dask_local_cluster_sampling_equals_serial(serial, dask_cluster) -> None:
    assert dask_cluster.workers == 2
    on_dask = sample(*_args(), executor=dask_cluster, chunk_size=CHUNK)
    _same_samples(on_dask, serial)
    mgr = Manager()
    a, b = build(mgr, serial, check=False), build(mgr, on_dask, check=False)
    assert a.pred == b.pred and a.count_nb() > 0 and a.meta["sound"] is False


def _malloc_setting(shared: object, k: int) -> str | None:
    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


def test_dask_local_workers_keep_adaptive_malloc_and_our_environment() -> None:
    pytest.importorskip("distributed", reason="the dask extra is not installed")
    before = dict(os.environ)
    with open_executor("dask", workers=1) as ex:
        assert os.environ == before  # the nanny's variables are not left in the caller
        assert run_tasks(_malloc_setting, [(0,)], None, ex) == [None]


def test_a_dead_dask_worker_has_its_batch_rerun(serial, dask_cluster, tmp_path) -> None:
    marker = tmp_path / "died"
    res = sample(*_args(KillsItsWorkerOnce(str(marker), **EMP)), executor=dask_cluster,
                 chunk_size=CHUNK)
    assert marker.exists()  # a worker did die
    _same_samples(res, serial)


@pytest.mark.parametrize("persistent", [False, True])
def test_a_dead_pool_worker_has_its_batch_rerun(serial, tmp_path, persistent) -> None:
    marker = tmp_path / "died"
    pool = LocalPool(2, persistent=persistent)
    try:
        res = sample(*_args(KillsItsWorkerOnce(str(marker), **EMP)), executor=pool,
                     chunk_size=CHUNK)
        assert marker.exists()
        _same_samples(res, serial)
        if persistent:  # the replaced pool serves the next call
            _same_samples(sample(*_args(), executor=pool, chunk_size=CHUNK), serial)
    finally:
        pool.close()


def test_results_come_once_per_task_in_task_order(dask_cluster) -> None:
    seen = []
    out = run_tasks(_square, [(k,) for k in range(30)], 1, dask_cluster,
                    on_result=lambda i, r: seen.append(i))
    assert out == [k * k + 1 for k in range(30)] and sorted(seen) == list(range(30))


@pytest.mark.parametrize("executor", ["serial", "pool"])
def test_results_not_kept_reach_on_result_once_each(executor) -> None:
    pool = LocalPool(2) if executor == "pool" else None
    seen: dict[int, int] = {}

    def once(i: int, r: int) -> None:
        assert i not in seen
        seen[i] = r

    out = run_tasks(_square, [(k,) for k in range(12)], 1, pool or "serial", on_result=once,
                    keep_results=False)
    assert out == [] and seen == {k: k * k + 1 for k in range(12)}


def _square(shared: int, k: int) -> int:
    return k * k + shared


@pytest.mark.skipif(importlib.util.find_spec("ray") is None,
                    reason="the ray extra is not installed (pip install 'redax[ray]')")
def test_ray_sampling_equals_serial(serial) -> None:
    with open_executor("ray", workers=2) as ex:
        on_ray = sample(*_args(), executor=ex, chunk_size=CHUNK)
    _same_samples(on_ray, serial)


def test_checkpointed_sampling_resumes_with_the_missing_tasks(serial, tmp_path) -> None:
    path = tmp_path / "samples.npz"
    stopped = Counting(stop_at=4, **EMP)
    with pytest.raises(KeyboardInterrupt):
        sample(*_args(stopped), executor="serial", chunk_size=CHUNK, checkpoint=str(path))
    assert len(SamplingCheckpoint(str(path))) == 3  # the three finished tasks were kept
    again = Counting(**EMP)
    res = sample(*_args(again), executor="serial", chunk_size=CHUNK, checkpoint=str(path))
    assert again.calls == 8 - 3
    _same_samples(res, serial)
    cached = Counting(**EMP)
    _same_samples(sample(*_args(cached), executor="serial", chunk_size=CHUNK,
                         checkpoint=str(path)), serial)
    assert cached.calls == 0
    other = Counting(**{**EMP, "k": 5})  # another over-approximator: nothing is reused
    sample(*_args(other), executor="serial", chunk_size=CHUNK, checkpoint=str(path))
    assert other.calls == 8


def test_partial_interfaces_built_by_workers_merge_to_the_parent_build() -> None:
    from redax.abstraction.distbuild import build_in_workers

    sound = sample(dubins_specs(5)[2], DubinsSimulator(), RandomBoxes(2000, 0.1, seed=4),
                   SoundBox(dubins_box), executor="serial")
    mgr = Manager()
    whole = build(mgr, sound)
    for parts, ex in ((5, LocalPool(2)), (3, "serial")):
        merged = build_in_workers(mgr, sound, ex, parts=parts)
        assert merged.pred == whole.pred and merged.meta["merge"] == f"workers x{parts}"
    assert whole.count_nb() > 0
