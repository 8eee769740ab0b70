"""The BDD games against a brute-force explicit-state solver on random non-deterministic systems:
winning sets, levels and allowed inputs of all three games, monotone basins / safety sets."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from redax import ControlPre, ReachAvoidGame, ReachGame, SafetyGame
from tests.synthesis.explicit import random_subset, random_system, solve_reach, solve_safety

seeds = st.integers(min_value=0, max_value=2**32 - 1)


def _check_controller(sys, res, sol) -> None:
    ctrl = res.controller
    assert ctrl is not None
    for s in sys.state_cells:
        assert ctrl.is_winning(s) == (s in sol.winning), s
        if s in sol.winning:
            assert ctrl.level(s) == sol.level[s], s
            got = {(d["u"],) for d in ctrl.allowed_inputs(s)}
            assert got == sol.allowed[s], s


def _pre(sys):
    return ControlPre(sys.interface(), list(sys.nexts.items()), ["u"])


@settings(max_examples=40)
@given(seeds, st.floats(0.0, 0.5))
def test_reach_game_matches_brute_force(seed: int, p_block: float) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 1)
    target = random_subset(rng, sys.state_cells, 0.2)
    sol = solve_reach(sys, target)
    res = ReachGame(_pre(sys), sys.sink(target)).run(progress=False)
    assert res.fixed_point and not res.interrupted and res.sound
    assert res.winning.pred == sys.state_set(sol.winning)
    assert res.winning.count() == len(sol.winning)
    assert [r.states for r in res.trace] == [len(b) for b in sol.basins]
    _check_controller(sys, res, sol)
    # every intermediate basin lies in the final one, and the basins grow
    basins = res.controller.levels
    for small, big in zip(basins, basins[1:], strict=False):
        assert (small & ~big) == sys.mgr.false
    assert basins[-1] == res.winning.pred


@settings(max_examples=40)
@given(seeds, st.floats(0.0, 0.5))
def test_safety_game_matches_brute_force(seed: int, p_block: float) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 2)
    safe = random_subset(rng, sys.state_cells, 0.8)
    sol = solve_safety(sys, safe)
    game = SafetyGame(_pre(sys), sys.sink(safe))
    seen = []
    res = game.run(progress=False, callback=seen.append)
    assert res.fixed_point and res.sound
    assert res.winning.pred == sys.state_set(sol.winning)
    sizes = [r.states for r in res.trace]
    assert sizes == [len(b) for b in sol.basins[1:]]
    assert sizes == sorted(sizes, reverse=True)  # safety sets shrink monotonically
    assert seen == res.trace
    _check_controller(sys, res, sol)


@settings(max_examples=40)
@given(seeds, st.floats(0.0, 0.5))
def test_reach_avoid_game_matches_brute_force(seed: int, p_block: float) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 3)
    safe = random_subset(rng, sys.state_cells, 0.7)
    target = random_subset(rng, sorted(safe), 0.3)
    sol = solve_reach(sys, target, safe)
    res = ReachAvoidGame(_pre(sys), sys.sink(target), sys.sink(safe)).run(progress=False)
    assert res.fixed_point
    assert res.winning.pred == sys.state_set(sol.winning)
    assert (res.winning.pred & ~sys.state_set(safe)) == sys.mgr.false
    _check_controller(sys, res, sol)


def test_step_cap_returns_the_intermediate_basin() -> None:
    sys = random_system(7, 0.1, max_succ=1)
    target = {sys.state_cells[0]}
    sol = solve_reach(sys, target)
    full = ReachGame(_pre(sys), sys.sink(target)).run(progress=False)
    assert full.steps >= 3, "the seed should give a game of several steps"
    capped = ReachGame(_pre(sys), sys.sink(target)).run(steps=2, progress=False)
    assert capped.steps == 2 and not capped.fixed_point and capped.sound
    assert capped.winning.pred == sys.state_set(sol.basins[1])
