"""Automaton objectives against the brute-force explicit product: random systems, random
deterministic automata over two random labels, reach / Büchi / co-Büchi acceptance. Winning
sets, levels and allowed inputs on the product, the projection to the system and the memory.
A one-state automaton leaves today's games unchanged; two- and three-state automata give them
back exactly."""

from __future__ import annotations

import random

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import ControlPre, DecompCPre, ReachAvoidGame, ReachGame, SafetyGame
from redax.synthesis.automaton import ACCEPTANCE, Automaton
from redax.synthesis.objectives import solve
from redax.synthesis.product import Product
from tests.synthesis.explicit import (
    product_system,
    random_subset,
    random_system,
    solve_buchi,
    solve_cobuchi,
    solve_reach,
    start_state,
)
from tests.synthesis.test_games_bruteforce import _check_controller

seeds = st.integers(min_value=0, max_value=2**32 - 1)
LABELS = ("A", "B")


def random_automaton(rng: random.Random, n: int, acceptance: str) -> Automaton:
    """Each state sends each valuation of A, B to a random state; the guards are the
    disjunctions of the minterms of each target (deterministic and complete by construction)."""
    states = [f"s{k}" for k in range(n)]
    transitions = []
    for q in states:
        to: dict[str, list[str]] = {}
        for code in range(4):
            lits = [lab if (code >> k) & 1 else f"!{lab}" for k, lab in enumerate(LABELS)]
            to.setdefault(rng.choice(states), []).append(" & ".join(lits))
        transitions += [(q, " | ".join(f"({m})" for m in ms), t) for t, ms in to.items()]
    accepting = [q for q in states if rng.random() < 0.5] or [rng.choice(states)]
    return Automaton(states, states[0], transitions, acceptance, accepting)


def _points(sys, cells) -> np.ndarray:
    """A concrete point in each cell (the integer of `a`, the centre of `b`'s cell)."""
    return np.array([[a, (b + 0.5) / sys.states["b"].ncells(sys.bits["b"])] for a, b in cells])


@settings(max_examples=300)
@given(seeds, st.floats(0.0, 0.4), st.integers(1, 3), st.sampled_from(ACCEPTANCE),
       st.booleans())
def test_product_games_match_the_explicit_product(seed: int, p_block: float, n: int,
                                                  acceptance: str, decomposed: bool) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 5)
    labels = {lab: random_subset(rng, sys.state_cells, 0.35) for lab in LABELS}
    aut = random_automaton(rng, n, acceptance)
    f = sys.interface()
    pre = DecompCPre([f], list(sys.nexts.items()), ["u"]) if decomposed else \
        ControlPre(f, list(sys.nexts.items()), ["u"])
    res = solve(pre, aut, {lab: sys.sink(c) for lab, c in labels.items()}, progress=False)
    prod = product_system(sys, aut, labels)
    accepting = {s for s in prod.state_cells if aut.states[s[-1]] in aut.accepting}
    solver = {"reach": solve_reach, "buchi": solve_buchi, "co-buchi": solve_cobuchi}[acceptance]
    sol = solver(prod, accepting)
    game = res.game
    assert game.fixed_point and game.sound and not game.interrupted
    assert game.winning.pred == prod.state_set(sol.winning)
    _check_controller(prod, game, sol)
    starts = {s: start_state(aut, labels, s) for s in sys.state_cells}
    from_start = {s for s in sys.state_cells if (*s, starts[s]) in sol.winning}
    assert res.winning.pred == sys.state_set(from_start)
    ctrl = res.controller
    assert ctrl.winning == res.winning.pred and ctrl.kind == acceptance
    assert ctrl.start(_points(sys, sys.state_cells)).tolist() == \
        [starts[s] for s in sys.state_cells]
    assert all(ctrl.is_winning(s) == (s in from_start) for s in sys.state_cells)


def _one_state() -> Automaton:
    return Automaton(["q"], "q", [("q", "true", "q")], "reach", ["q"])


@settings(max_examples=40)
@given(seeds, st.floats(0.0, 0.5))
def test_one_state_automaton_leaves_the_games_unchanged(seed: int, p_block: float) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 6)
    safe = random_subset(rng, sys.state_cells, 0.7)
    target = random_subset(rng, sorted(safe), 0.3)
    pre = ControlPre(sys.interface(), list(sys.nexts.items()), ["u"])
    prod = Product(pre, _one_state(), {}).pre
    t, s = sys.sink(target), sys.sink(safe)
    for make in (lambda p: ReachGame(p, t), lambda p: SafetyGame(p, s),
                 lambda p: ReachAvoidGame(p, t, s)):
        old, new = make(pre).run(progress=False), make(prod).run(progress=False)
        assert new.winning.pred == old.winning.pred
        assert [r.states for r in new.trace] == [r.states for r in old.trace]
        assert new.controller.allowed == old.controller.allowed
        assert new.controller.levels == old.controller.levels


def _go_done(safe: bool) -> list[tuple[str, str, str]]:
    """go --T--> done (absorbing); with `safe`, go --T & S--> done and go --!S--> bad."""
    if safe:
        return [("go", "T & S", "done"), ("done", "true", "done"), ("go", "S & !T", "go"),
                ("go", "!S", "bad"), ("bad", "true", "bad")]
    return [("go", "T", "done"), ("done", "true", "done"), ("go", "!T", "go")]


@settings(max_examples=40)
@given(seeds, st.floats(0.0, 0.5))
def test_small_automata_give_back_reach_safety_and_reach_avoid(seed: int, p_block: float
                                                               ) -> None:
    sys = random_system(seed, p_block)
    rng = random.Random(seed + 7)
    safe = random_subset(rng, sys.state_cells, 0.7)
    target = random_subset(rng, sorted(safe), 0.3)
    labels = {"T": sys.sink(target), "S": sys.sink(safe)}
    pre = ControlPre(sys.interface(), list(sys.nexts.items()), ["u"])
    reach = ReachGame(pre, labels["T"]).run(progress=False)
    got = solve(pre, Automaton(["go", "done"], "go", _go_done(False), "reach", ["done"]),
                labels, var="q2", progress=False)
    assert got.winning.pred == reach.winning.pred
    points = _points(sys, sys.state_cells)
    for s, q, x in zip(sys.state_cells, got.controller.start(points), points, strict=True):
        if reach.controller.is_winning(s):  # the same levels, read at the start state
            level = reach.controller.level(s)
            assert got.controller.product.level((*s, int(q))) == level
            if level > 0:
                assert got.controller.allowed_inputs(x, int(q)) == \
                    reach.controller.allowed_inputs(s)
    avoid = ReachAvoidGame(pre, labels["T"], labels["S"]).run(progress=False)
    got = solve(pre, Automaton(["go", "done", "bad"], "go", _go_done(True), "reach", ["done"]),
                labels, var="q3", progress=False)
    assert got.winning.pred == avoid.winning.pred
    safety = SafetyGame(pre, labels["S"]).run(progress=False)
    stay = [("ok", "S", "ok"), ("ok", "!S", "bad"), ("bad", "true", "bad")]
    for acceptance in ("buchi", "co-buchi"):
        got = solve(pre, Automaton(["ok", "bad"], "ok", stay, acceptance, ["ok"]), labels,
                    var="q2", progress=False)
        assert got.winning.pred == safety.winning.pred, acceptance
