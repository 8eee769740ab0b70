"""Interrupted games (KeyboardInterrupt from the callback, a time budget, CUDD's memory cap)
return the last completed iterate: sound for reach games, flagged unsound for safety games."""

from __future__ import annotations

import random

import pytest

from redax import (
    ControlPre,
    DynamicCover,
    ReachGame,
    SafetyGame,
    SynthesisError,
    compose,
)
from redax.core.bdd import is_memory_error
from tests.synthesis.drift import CONTROL, STATES, box, drift


def _reach(nbits: int = 6):
    mgr, comps = drift(nbits)
    return mgr, ControlPre(compose(*comps), STATES, CONTROL), box(mgr, 0.45, 0.55, nbits)


def _stop_at(k: int):
    def callback(rec) -> None:
        if rec.step == k:
            raise KeyboardInterrupt

    return callback


def test_keyboard_interrupt_returns_the_partial_basin() -> None:
    mgr, pre, target = _reach()
    full = ReachGame(pre, target).run(progress=False)
    assert full.fixed_point and full.steps > 5
    part = ReachGame(pre, target).run(progress=False, callback=_stop_at(3))
    assert part.interrupted and part.reason == "KeyboardInterrupt"
    assert part.steps == 3 and not part.fixed_point and part.sound
    capped = ReachGame(pre, target).run(steps=3, progress=False)
    assert part.winning == capped.winning
    assert part.winning.count() == full.trace[2].states
    assert (part.winning.pred & ~full.winning.pred) == mgr.false
    assert 0 < part.winning.count() < full.winning.count()
    ctrl = part.controller
    assert ctrl is not None and ctrl.winning == part.winning.pred
    assert [lv == b for lv, b in zip(ctrl.levels, full.controller.levels, strict=False)] == \
        [True] * 3


def test_time_budget_stops_after_the_iteration_that_exhausts_it() -> None:
    _, pre, target = _reach()
    res = ReachGame(pre, target).run(progress=False, time_budget=0.0)
    assert res.interrupted and "time budget" in res.reason
    assert res.steps == 1 and res.winning == target and res.sound


def test_interrupted_safety_game_is_flagged_unsound() -> None:
    mgr, comps = drift(6)
    pre = ControlPre(compose(*comps), STATES, CONTROL)
    # a safe set the drift cannot stay in everywhere: an L shape
    safe = box(mgr, 0.0, 0.5, 6)
    full = SafetyGame(pre, safe).run(progress=False)
    assert full.fixed_point and full.sound
    part = SafetyGame(pre, safe).run(progress=False, steps=0)
    assert not part.sound and not part.fixed_point and part.steps == 0
    assert part.winning == safe and part.controller.sound is False
    with pytest.raises(SynthesisError):
        SafetyGame(pre, safe).run(steps=-1, progress=False)


class _ExplodingPre(ControlPre):
    """ControlPre whose `boom`-th step builds a BDD far beyond a small CUDD memory cap."""

    def __init__(self, *args, boom: int) -> None:
        super().__init__(*args)
        self.calls, self.boom, self.raised = 0, boom, None
        self.mgr.register("junk", DynamicCover(0.0, 1.0))
        self.junk = self.mgr.bits("junk", 60)

    def pairs_node(self, z):
        self.calls += 1
        if self.calls == self.boom:
            mgr, rng = self.mgr, random.Random(0)
            mgr.set_max_memory(mgr.memory_in_use() + (4 << 20))
            acc = mgr.false
            try:
                for _ in range(200_000):
                    acc |= mgr.cube({b: rng.random() < 0.5 for b in rng.sample(self.junk, 25)})
            except Exception as exc:  # noqa: BLE001 - re-raised below, after lifting the cap
                self.raised = exc
                mgr.set_max_memory(1 << 36)
                raise
        return super().pairs_node(z)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_memory_cap_returns_the_partial_result() -> None:
    mgr, comps = drift(6)
    target = box(mgr, 0.45, 0.55, 6)
    pre = _ExplodingPre(compose(*comps), STATES, CONTROL, boom=4)
    res = ReachGame(pre, target).run(progress=False)
    assert pre.raised is not None and is_memory_error(pre.raised)
    assert res.interrupted and "memory" in res.reason
    assert res.steps == 3 and res.sound
    exact = ReachGame(ControlPre(compose(*comps), STATES, CONTROL), target).run(
        steps=3, progress=False)
    assert res.winning == exact.winning
    assert res.controller is not None and res.controller.winning == exact.winning.pred


def test_other_errors_propagate() -> None:
    _, pre, target = _reach()

    def bad(rec) -> None:
        raise ValueError("not an interruption")

    with pytest.raises(ValueError, match="not an interruption"):
        ReachGame(pre, target).run(progress=False, callback=bad)


def test_progress_bar_does_not_change_the_result(capsys) -> None:
    _, pre, target = _reach(5)
    a = ReachGame(pre, target).run(progress=True)
    b = ReachGame(pre, target).run(progress=False)
    assert a.winning == b.winning and [r.states for r in a.trace] == [r.states for r in b.trace]
    assert "reach game" in capsys.readouterr().err
