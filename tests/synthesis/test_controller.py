"""MemorylessController: allowed inputs never leave the winning set (safety) and always decrease
the level (reach), checked exhaustively; discrete, bit-level and point queries; dense tables."""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    ControllerError,
    ControlPre,
    DynamicCover,
    EmbeddedGrid,
    Interface,
    Manager,
    MemorylessController,
    OutOfDomainError,
    ReachAvoidGame,
    ReachGame,
    SafetyGame,
    refine_all,
)
from tests.synthesis.explicit import random_subset, random_system

seeds = st.integers(min_value=0, max_value=2**32 - 1)


def _game(sys, kind: str, seed: int):
    rng = random.Random(seed)
    cells = sys.state_cells
    pre = ControlPre(sys.interface(), list(sys.nexts.items()), ["u"])
    safe = random_subset(rng, cells, 0.75)
    target = random_subset(rng, sorted(safe), 0.25)
    if kind == "reach":
        return ReachGame(pre, sys.sink(target)), target
    if kind == "reach-avoid":
        return ReachAvoidGame(pre, sys.sink(target), sys.sink(safe)), target
    return SafetyGame(pre, sys.sink(safe)), safe


@settings(max_examples=40)
@given(seeds, st.sampled_from(["reach", "reach-avoid", "safety"]))
def test_allowed_inputs_are_safe_and_make_progress(seed: int, kind: str) -> None:
    sys = random_system(seed, 0.2)
    game, goal = _game(sys, kind, seed)
    ctrl = game.run(progress=False).controller
    assert ctrl.kind == kind and ctrl.sound
    for s in sys.state_cells:
        if not ctrl.is_winning(s):
            with pytest.raises(ControllerError):
                ctrl.allowed_inputs(s)
            with pytest.raises(ControllerError):
                ctrl.level(s)
            continue
        lvl = ctrl.level(s)
        inputs = ctrl.allowed_inputs(s)
        if kind != "safety" and lvl == 0:
            assert s in goal
        for d in inputs:
            nxt = sys.succ[(s, (d["u"],))]
            assert nxt, "an allowed input never blocks"
            if kind == "safety":
                assert all(ctrl.is_winning(t) for t in nxt)
            elif lvl > 0:
                assert all(ctrl.is_winning(t) and ctrl.level(t) < lvl for t in nxt)
        if kind == "safety" or lvl > 0:
            assert inputs, "a winning state has an allowed input"


@settings(max_examples=20)
@given(seeds)
def test_dense_tables_agree_with_queries(seed: int) -> None:
    sys = random_system(seed, 0.2)
    game, _ = _game(sys, "reach", seed)
    ctrl = game.run(progress=False).controller
    table = ctrl.allowed_table()
    levels = ctrl.level_table()
    inputs = ctrl.inputs()
    assert inputs == [{"u": 0}, {"u": 1}, {"u": 2}]
    assert table.shape == (*ctrl.shape, 3) and ctrl.shape == (3, 4)
    for s in sys.state_cells:
        if ctrl.is_winning(s):
            assert levels[s] == ctrl.level(s)
            allowed = ctrl.allowed_inputs(s)
            assert [inputs[j] for j in np.flatnonzero(table[s])] == allowed
        else:
            assert levels[s] == -1 and not table[s].any()
    assert (ctrl.dense(ctrl.winning) == (levels >= 0)).all()


def test_bit_and_point_queries() -> None:
    sys = random_system(11, 0.1)
    game, _ = _game(sys, "safety", 11)
    ctrl = game.run(progress=False).controller
    won = [s for s in sys.state_cells if ctrl.is_winning(s)]
    assert won
    s = won[0]
    # the same state as a point (DiscreteSet value, a point inside the periodic cover cell)
    b_lo = s[1] / 4
    point = (float(s[0]), b_lo + 0.1)
    assert ctrl.cell(point) == s
    assert ctrl.cell({"a": point[0], "b": point[1] + 1.0}) == s  # periodic wrap
    many = ctrl.cells(np.array([point, (2.0, 0.99), (0.0, -0.2)]))
    assert many.tolist() == [list(s), [2, 3], [0, 3]]
    assert ctrl.is_winning_point(point)
    assert ctrl.allowed_inputs_point(point) == ctrl.allowed_inputs(s)
    assert ctrl.level_point(point) == 0
    # the same state as a bit assignment
    cube = ctrl.state_cube(s)
    bits = sys.mgr.pick(cube, ctrl.state_bits)
    assert ctrl.is_winning(bits) and ctrl.allowed_inputs(bits) == ctrl.allowed_inputs(s)
    assert ctrl.is_winning({"a": s[0], "b": s[1]})
    with pytest.raises(OutOfDomainError):
        ctrl.cell((3.0, 0.5))
    with pytest.raises(OutOfDomainError):
        ctrl.is_winning((5, 0))
    with pytest.raises(ControllerError, match="entries"):
        ctrl.is_winning((0,))
    lost = [s for s in sys.state_cells if not ctrl.is_winning(s)]
    if lost:
        p = (float(lost[0][0]), lost[0][1] / 4 + 0.1)
        with pytest.raises(ControllerError, match="outside the winning set"):
            ctrl.allowed_inputs_point(p)


def test_embedded_grid_controls_decode_to_points() -> None:
    """x+ = x + v on [0, 8) with v in {-2, -1, 0}: every state reaches [0, 1)."""
    mgr = Manager()
    X, V = DynamicCover(0.0, 8.0), EmbeddedGrid(3, -2.0, 0.0)
    for n, s in (("x", X), ("xn", X), ("v", V)):
        mgr.register(n, s)
    mgr.declare("x", "xn", bits=3)
    samples = [Interface.io_box(mgr, {"x": X, "v": V}, {"xn": X}, {"x": (i, i + 1), "v": (v, v)},
                                {"xn": (i + v + 0.25, i + v + 0.75)}, bits={"x": 3, "xn": 3})
               for i in range(8) for v in (-2.0, -1.0, 0.0) if i + v >= 0]
    pre = ControlPre(refine_all(samples), [("x", "xn")], ["v"])
    target = Interface.box_sink(mgr, {"x": X}, {"x": (0.0, 0.5)}, bits={"x": 3})
    res = ReachGame(pre, target).run(progress=False)
    ctrl = res.controller
    assert res.winning.count() == 8 and res.fixed_point
    assert ctrl.level_point([7.5]) == 4
    assert ctrl.allowed_inputs_point([7.5]) == [{"v": -2.0}, {"v": -1.0}]
    assert ctrl.allowed_inputs_point([1.2]) == [{"v": -1.0}]
    assert ctrl.allowed_inputs_point([2.2]) == [{"v": -2.0}]
    assert ctrl.allowed_inputs_point([3.3]) == [{"v": -2.0}, {"v": -1.0}]
    # target cell: inputs staying in the basin (all of them are non-blocking there)
    assert ctrl.allowed_inputs_point([0.3]) == [{"v": 0.0}]
    assert list(ctrl.level_table()) == [0, 1, 1, 2, 2, 3, 3, 4]
    with pytest.raises(OutOfDomainError):
        ctrl.cell([9.0])


def test_level_counts_summarize_the_basin_without_a_dense_table(mgr) -> None:
    """Cells first won per level add up to the winning set, and agree with the dense table."""
    space = DynamicCover(0.0, 1.0)
    levels = [Interface.box_sink(mgr, {"x": space}, {"x": (0.0, 0.25)}, {"x": 3},
                                 inner=True).pred,
              Interface.box_sink(mgr, {"x": space}, {"x": (0.0, 0.75)}, {"x": 3},
                                 inner=True).pred]
    c = MemorylessController(mgr, {"x": space}, {}, {"x": 3}, levels[-1], levels)
    assert c.level_counts() == [2, 4]
    table = c.level_table()
    assert [int((table == k).sum()) for k in range(2)] == c.level_counts()
    with pytest.raises(ControllerError, match="level_counts"):
        c.level_table(max_cells=4)
