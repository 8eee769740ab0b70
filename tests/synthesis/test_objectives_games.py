"""Büchi and co-Büchi games on the drift system: interruptions (KeyboardInterrupt, time budget,
step cap) give a clear result (Büchi: flagged unsound, no controller; co-Büchi: the last sound
iterate and its controller), and the product refuses what it cannot build."""

from __future__ import annotations

import pytest

from redax import (
    DecompCPre,
    Interface,
    SynthesisError,
    UnknownVariableError,
    greedy_quantization,
    patrol,
    persistence,
    solve,
)
from redax.synthesis.coarsening import CoarseningPre
from redax.synthesis.product import Product
from tests.synthesis.drift import CONTROL, STATES, box, drift
from tests.synthesis.test_interrupt import _stop_at

NBITS = 5


def _setup():
    mgr, comps = drift(NBITS)
    pre = DecompCPre(comps, STATES, CONTROL)
    labels = {"A": box(mgr, 0.0, 0.2, NBITS), "B": box(mgr, 0.8, 1.0, NBITS),
              "O": box(mgr, 0.4, 0.6, NBITS, inner=False)}
    return mgr, pre, labels


def test_buchi_patrol_wins_and_an_interrupted_one_is_flagged_unsound() -> None:
    mgr, pre, labels = _setup()
    full = solve(pre, patrol(["A", "B"], "O"), labels, progress=False)
    assert full.game.fixed_point and full.game.sound and full.controller is not None
    assert 0 < full.winning.count() < (1 << 2 * NBITS)
    assert (full.winning.pred & labels["O"].pred) == mgr.false
    part = solve(pre, patrol(["A", "B"], "O"), labels, progress=False, callback=_stop_at(1))
    assert part.game.interrupted and part.game.reason == "KeyboardInterrupt"
    assert not part.game.sound and part.controller is None and part.game.steps == 1
    assert (full.game.winning.pred & ~part.game.winning.pred) == mgr.false  # over-approximates
    budget = solve(pre, patrol(["A", "B"], "O"), labels, progress=False, time_budget=0.0)
    assert budget.game.interrupted and "inner reach game" in budget.game.reason
    assert budget.controller is None and budget.game.steps == 0


def test_interrupted_cobuchi_game_keeps_the_last_sound_iterate() -> None:
    mgr, pre, labels = _setup()
    aut = persistence("B", "O")
    full = solve(pre, aut, labels, progress=False)
    assert full.game.fixed_point and full.game.steps > 3
    part = solve(pre, aut, labels, progress=False, callback=_stop_at(2))
    assert part.game.interrupted and part.game.sound and part.game.steps == 2
    capped = solve(pre, aut, labels, progress=False, steps=2)
    assert capped.game.winning == part.game.winning and not capped.game.fixed_point
    assert (part.game.winning.pred & ~full.game.winning.pred) == mgr.false
    assert 0 < part.winning.count() < full.winning.count()
    ctrl = part.controller
    assert ctrl is not None and ctrl.product.winning == part.game.winning.pred
    assert [r.states for r in part.game.trace] == [r.states for r in full.game.trace[:2]]


def test_the_product_refuses_what_it_cannot_build() -> None:
    mgr, pre, labels = _setup()
    aut = patrol(["A", "B"], "O")
    coarse = CoarseningPre(pre, greedy_quantization(), max_nodes=10)
    with pytest.raises(SynthesisError, match="exact predecessor"):
        Product(coarse, aut, labels)
    with pytest.raises(UnknownVariableError, match=r"labels \['O'\]"):
        Product(pre, aut, {"A": labels["A"], "B": labels["B"]})
    with pytest.raises(SynthesisError, match="already a state"):
        Product(pre, aut, labels, var="px")
    with pytest.raises(UnknownVariableError, match="boxes \\['z'\\]"):
        Product(pre, aut, {**labels, "A": {"z": (0, 1)}})
    f = pre.components[0]
    with pytest.raises(SynthesisError, match="must be a sink"):
        Product(pre, aut, {**labels, "A": f})
    other = Interface.sink(mgr, {"px_next": f.outputs["px_next"]})
    with pytest.raises(UnknownVariableError, match="not states"):
        Product(pre, aut, {**labels, "A": other})


def test_box_labels_are_the_cells_inside() -> None:
    _, pre, labels = _setup()
    prod = Product(pre, patrol(["A", "B"]), {"A": {"px": (0.0, 0.2), "py": (0.0, 0.2)},
                                              "B": labels["B"]})
    assert prod.labels["A"].pred == labels["A"].pred
