"""Games with a coarsening predecessor are monotone, stop at a fixed point, and return as
`winning` exactly what their controller wins (issue: the plain recurrence cycled forever).

Checked against the brute-force solver run on the explicitly coarsened iterate, and on the
Dubins abstraction at several node budgets."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    CoarseningPre,
    ControlPre,
    ReachAvoidGame,
    ReachGame,
    SafetyGame,
    greedy_quantization,
)
from tests.synthesis.explicit import (
    coarsen_cover,
    random_subset,
    random_system,
    solve_reach,
    solve_safety,
)

seeds = st.integers(min_value=0, max_value=2**32 - 1)


def _coarse_pre(sys):
    """Greedy quantization with a budget of one node: every iterate that is not constant loses
    the last bit of the periodic cover `b` (DiscreteSet `a` is never coarsened)."""
    exact = ControlPre(sys.interface(), list(sys.nexts.items()), ["u"])
    return CoarseningPre(exact, greedy_quantization(), max_nodes=1)


def _check_monotone(res, grow: bool) -> None:
    sizes = [r.states for r in res.trace]
    assert sizes == (sorted(sizes) if grow else sorted(sizes, reverse=True))
    assert res.fixed_point and not res.interrupted


def _check_robust(sys, res) -> None:
    """Every allowed input of a winning state outside the first basin leads, whatever the
    successor, into the basin one level down (enumerated on the explicit system)."""
    ctrl = res.controller
    for s in sys.state_cells:
        if not ctrl.is_winning(s) or ctrl.level(s) == 0:
            continue
        below = {t for t in sys.state_cells if ctrl.is_winning(t) and ctrl.level(t) < ctrl.level(s)}
        for d in ctrl.allowed_inputs(s):
            nxt = sys.succ[(s, (d["u"],))]
            assert nxt and nxt <= below, (s, d)


@settings(max_examples=40, deadline=None)
@given(seeds, st.floats(0.0, 0.4), st.booleans())
def test_coarsening_reach_games_match_the_coarsened_brute_force(seed: int, p_block: float,
                                                                  avoid: bool) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 1)
    safe = random_subset(rng, sys.state_cells, 0.8) if avoid else None
    target = random_subset(rng, sorted(safe) if avoid else sys.state_cells, 0.2)
    sol = solve_reach(sys, target, safe, shrink=coarsen_cover(sys, "b", 1))
    pre = _coarse_pre(sys)
    game = (ReachAvoidGame(pre, sys.sink(target), sys.sink(safe)) if avoid
            else ReachGame(pre, sys.sink(target)))
    res = game.run(progress=False, steps=200)
    _check_monotone(res, grow=True)
    assert res.winning.pred == sys.state_set(sol.winning)
    assert [r.states for r in res.trace] == [len(b) for b in sol.basins]
    assert res.controller.winning == res.winning.pred
    exact = solve_reach(sys, target, safe)
    assert sol.winning <= exact.winning
    for s in sys.state_cells:
        if s in sol.winning:
            assert res.controller.level(s) == sol.level[s], s
            assert {(d["u"],) for d in res.controller.allowed_inputs(s)} == sol.allowed[s], s
    _check_robust(sys, res)


@settings(max_examples=40, deadline=None)
@given(seeds, st.floats(0.0, 0.4))
def test_coarsening_safety_game_matches_the_coarsened_brute_force(seed: int,
                                                                  p_block: float) -> None:
    sys = random_system(seed, p_block)
    safe = random_subset(random.Random(seed + 1), sys.state_cells, 0.8)
    sol = solve_safety(sys, safe, shrink=coarsen_cover(sys, "b", 1))
    res = SafetyGame(_coarse_pre(sys), sys.sink(safe)).run(progress=False, steps=200)
    _check_monotone(res, grow=False)
    assert res.winning.pred == sys.state_set(sol.winning)
    assert res.winning.count() == len(sol.winning)
    assert sol.winning <= solve_safety(sys, safe).winning
    for s in sol.winning:  # every allowed input keeps the state in the invariant
        got = {(d["u"],) for d in res.controller.allowed_inputs(s)}
        assert got == sol.allowed[s] and got, s
        assert all(sys.succ[(s, u)] <= sol.winning for u in got)


@pytest.fixture(scope="module")
def dubins6():
    from envs import DubinsSimulator
    from redax.abstraction.samplers import Exhaustive
    from redax.models.dubins import dubins_problem, dubins_sound
    from redax.pipeline.stages import abstract_problem, synthesize

    pb = dubins_problem(6)
    comps = abstract_problem(pb, DubinsSimulator(), Exhaustive(), dubins_sound())
    return pb, comps, synthesize(pb, comps, mode="decomposed"), synthesize


@pytest.mark.parametrize("budget", [20, 50, 200, 1000, 100_000])
def test_dubins_coarsening_game_grows_to_a_fixed_point(dubins6, budget: int) -> None:
    pb, comps, exact, synthesize = dubins6
    res = synthesize(pb, comps, mode="coarsening", max_nodes=budget, steps=300)
    _check_monotone(res, grow=True)
    assert res.steps < 300
    assert res.controller.winning == res.winning.pred
    mgr = pb.mgr
    assert (res.winning.pred & ~exact.winning.pred) == mgr.false
    if budget >= max(r.nodes for r in exact.trace):  # never coarsened: the exact game
        assert not any(r.coarsened for r in res.trace)
        assert res.winning == exact.winning and res.steps == exact.steps
    else:
        assert any(r.coarsened for r in res.trace)


def test_an_empty_or_outside_target_is_refused_with_a_clear_error(dubins6) -> None:
    from redax import DecompCPre, Interface, OutOfDomainError, SynthesisError

    pb, comps, _, _ = dubins6
    pre = DecompCPre(list(comps.values()), pb.state_pairs, list(pb.controls))
    tiny = Interface.box_sink(pb.mgr, pb.states, {"px": (0.1, 0.12)}, pb.bits, inner=True)
    with pytest.raises(SynthesisError, match="target set is empty"):
        ReachGame(pre, tiny)
    with pytest.raises(SynthesisError, match="target set is empty"):
        ReachAvoidGame(pre, tiny, Interface.sink(pb.mgr, pb.states, bits=pb.bits))
    with pytest.raises(OutOfDomainError, match=r"px \[3.0, 4.0\] reaches outside"):
        Interface.box_sink(pb.mgr, pb.states, {"px": (3.0, 4.0)}, pb.bits, inner=True)
