"""Game checkpoints: an interrupted run resumed from its checkpoint reaches the same winning set,
controller and trace as an uninterrupted run (BDD equality), in the same and in a fresh manager."""

from __future__ import annotations

import pytest

from redax import (
    CoarseningPre,
    ControlPre,
    DecompCPre,
    ReachGame,
    SafetyGame,
    SynthesisError,
    compose,
    downsample_with_progress,
)
from redax.errors import PersistError
from redax.files.checkpoint import Checkpoint
from redax.synthesis.game_checkpoint import load_game_checkpoint
from tests.synthesis.drift import CONTROL, STATES, box, drift


def _stop_at(k: int):
    def callback(rec) -> None:
        if rec.step == k:
            raise KeyboardInterrupt

    return callback


def _same(a, b) -> None:
    assert a.winning == b.winning and a.steps == b.steps and a.fixed_point == b.fixed_point
    assert a.controller.allowed == b.controller.allowed
    assert len(a.controller.levels) == len(b.controller.levels)
    assert all(x == y for x, y in zip(a.controller.levels, b.controller.levels, strict=True))
    assert [(r.step, r.states, r.nodes) for r in a.trace] == \
        [(r.step, r.states, r.nodes) for r in b.trace]


@pytest.mark.parametrize("stop", [1, 4, 7])
def test_resumed_reach_game_equals_the_uninterrupted_one(tmp_path, stop) -> None:
    mgr, comps = drift(6)
    target = box(mgr, 0.45, 0.55, 6)
    pre = DecompCPre(comps, STATES, CONTROL)
    full = ReachGame(pre, target).run(progress=False)
    assert full.fixed_point and full.steps > stop + 1
    path = tmp_path / "game.redax"
    part = ReachGame(pre, target).run(progress=False, callback=_stop_at(stop),
                                      checkpoint=Checkpoint(str(path), every=3))
    assert part.interrupted and part.steps == stop
    saved = load_game_checkpoint(path, mgr)
    assert saved.z == part.winning.pred and len(saved.trace) == stop and not saved.fixed_point
    assert saved.controller.allowed == part.controller.allowed
    again = ReachGame(pre, target).run(progress=False, resume=path, checkpoint=path)
    _same(again, full)
    done = load_game_checkpoint(path, mgr)
    assert done.fixed_point and done.z == full.winning.pred
    # resuming a finished run does no more work and changes nothing
    _same(ReachGame(pre, target).run(progress=False, resume=path), full)


def test_resume_in_a_fresh_manager_and_under_a_step_cap(tmp_path) -> None:
    mgr, comps = drift(6)
    target = box(mgr, 0.45, 0.55, 6)
    full = ReachGame(ControlPre(compose(*comps), STATES, CONTROL), target).run(progress=False)
    path = tmp_path / "g.redax"
    ReachGame(ControlPre(compose(*comps), STATES, CONTROL), target).run(
        progress=False, steps=2, checkpoint=Checkpoint(str(path), every=None, seconds=0.0))
    mgr2, comps2 = drift(6)
    target2 = box(mgr2, 0.45, 0.55, 6)
    game2 = ReachGame(ControlPre(compose(*comps2), STATES, CONTROL), target2)
    capped = game2.run(progress=False, steps=4, resume=path)
    assert capped.steps == 4 and [r.states for r in capped.trace] == \
        [r.states for r in full.trace[:4]]
    resumed = game2.run(progress=False, resume=path)
    assert resumed.fixed_point and resumed.steps == full.steps
    assert resumed.winning.count() == full.winning.count()
    assert [r.states for r in resumed.trace] == [r.states for r in full.trace]


def test_resumed_safety_game_and_wrong_kind(tmp_path) -> None:
    mgr, comps = drift(6)
    pre = ControlPre(compose(*comps), STATES, CONTROL)
    safe = box(mgr, 0.0, 0.5, 6)
    full = SafetyGame(pre, safe).run(progress=False)
    path = tmp_path / "s.redax"
    part = SafetyGame(pre, safe).run(progress=False, callback=_stop_at(1), checkpoint=path)
    assert part.interrupted and not part.sound
    again = SafetyGame(pre, safe).run(progress=False, resume=path)
    assert again.winning == full.winning and again.sound and again.steps == full.steps
    assert again.controller.allowed == full.controller.allowed
    with pytest.raises(SynthesisError, match="safety game"):
        ReachGame(pre, safe).run(progress=False, resume=path)
    path.write_bytes(path.read_bytes()[:-40])
    with pytest.raises(PersistError):
        SafetyGame(pre, safe).run(progress=False, resume=path)


def _downsampled(pre):
    return CoarseningPre(pre, downsample_with_progress([{"px": 3, "py": 3}, {"px": 4, "py": 5}]))


def test_resumed_downsampling_game_continues_at_its_level(tmp_path) -> None:
    # The heuristic's level is part of the game's progress: a run resumed with a fresh
    # heuristic must start at the saved level (and not go finer twice after a stall).
    mgr, comps = drift(6)
    target = box(mgr, 0.45, 0.55, 6)
    pre = DecompCPre(comps, STATES, CONTROL)
    heuristic_pre = _downsampled(pre)
    full = ReachGame(heuristic_pre, target).run(progress=False)
    exact = ReachGame(pre, target).run(progress=False)
    assert full.fixed_point and full.winning == exact.winning
    assert heuristic_pre.heuristic.exact and full.steps > exact.steps  # went through levels
    for stop in range(1, full.steps):
        path = tmp_path / f"d{stop}.redax"
        ReachGame(_downsampled(pre), target).run(progress=False, callback=_stop_at(stop),
                                                 checkpoint=path)
        assert load_game_checkpoint(path, mgr).payload["predecessor"]["levels"] == 2
        _same(ReachGame(_downsampled(pre), target).run(progress=False, resume=path), full)
    with pytest.raises(SynthesisError, match="keeps none"):
        ReachGame(pre, target).run(progress=False, resume=path)
    other = CoarseningPre(pre, downsample_with_progress([{"px": 3, "py": 3}]))
    with pytest.raises(SynthesisError, match="does not fit"):
        ReachGame(other, target).run(progress=False, resume=path)


def test_the_run_configuration_is_recorded_and_read_back(tmp_path) -> None:
    from redax.files.checkpoint import checkpoint_config

    mgr, comps = drift(5)
    path = tmp_path / "g.redax"
    ReachGame(DecompCPre(comps, STATES, CONTROL), box(mgr, 0.45, 0.55, 5)).run(
        progress=False, checkpoint=Checkpoint(str(path), config={"bits": 5, "seed": 1}))
    assert checkpoint_config(path) == {"bits": 5, "seed": 1}
    assert load_game_checkpoint(path, mgr).payload["config"] == {"bits": 5, "seed": 1}


def test_final_false_saves_only_an_interrupted_end(tmp_path) -> None:
    mgr, comps = drift(5)
    target = box(mgr, 0.45, 0.55, 5)
    pre = DecompCPre(comps, STATES, CONTROL)
    done = tmp_path / "done.redax"
    ReachGame(pre, target).run(progress=False,
                               checkpoint=Checkpoint(str(done), every=None, final=False))
    assert not done.exists()
    stopped = tmp_path / "stopped.redax"
    part = ReachGame(pre, target).run(progress=False, callback=_stop_at(2),
                                      checkpoint=Checkpoint(str(stopped), every=None,
                                                            final=False))
    assert part.interrupted and len(load_game_checkpoint(stopped, mgr).trace) == 2


def test_a_share_bounds_the_time_spent_saving() -> None:
    import time

    ck = Checkpoint("unused", every=1, share=0.1)
    now = time.monotonic()
    assert ck.due(1, now - 10.0, last_cost=1.0)  # 10 s since a 1 s save: 9 s are enough
    assert not ck.due(1, now - 5.0, last_cost=1.0)  # 5 s: saving now would pass 10%
    assert Checkpoint("unused", every=1).due(1, now, last_cost=100.0)  # no share: every time
