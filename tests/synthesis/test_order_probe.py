"""The variable order a game chooses by measurement (`redax.core.order_probe`): the two layouts, the
bits' places, that the choice never changes a result, and when no choice is made."""

from __future__ import annotations

import pytest

from redax import DecompCPre, Manager, ReachAvoidGame
from redax.abstraction.build import declare_by_sharing
from redax.core.order_probe import MIN_NODES, layouts, levels_of, order_probe
from redax.models.scots_vehicle import abstract_vehicle, vehicle_problem


def _vehicle(order=None):
    mgr = Manager()
    problem = vehicle_problem(mgr, order)
    declare_by_sharing(mgr, list(problem.specs.values()), order)
    return mgr, problem


def _game(mgr, problem, steps=None):
    comps = abstract_vehicle(problem)
    pre = DecompCPre(list(comps.values()), problem.state_pairs, list(problem.controls))
    return ReachAvoidGame(pre, problem.target(), problem.safe()).run(steps=steps,
                                                                     progress=False)


def test_the_two_layouts_are_shared_on_top_and_controls_at_the_bottom() -> None:
    mgr, _ = _vehicle()
    assert mgr.layout is not None and not mgr.layout.explicit
    assert mgr.layout.controls == {"u1", "u2"}
    assert layouts(mgr) == (["x3", "u1", "u2", "x2", "x1"], ["x1", "x2", "x3", "u1", "u2"])


def test_moving_groups_keeps_each_group_interleaved_and_every_bit_placed() -> None:
    mgr, _ = _vehicle()
    before = {b: mgr.level_of(b) for n in mgr.variables for b in mgr.bits(n)}
    levels = levels_of(mgr, mgr.layout, ["x1", "x2", "x3", "u1", "u2"])
    assert sorted(levels) == sorted(before) and sorted(levels.values()) == list(range(len(before)))
    mgr.reorder(levels)
    assert mgr.group_order() == ["x1", "x2", "x3", "u1", "u2"]
    for group in mgr.layout.groups.values():  # the group's own interleaving stays
        bits = [b for n in group for b in mgr.bits(n)]
        assert sorted(bits, key=mgr.level_of) == sorted(bits, key=before.__getitem__)
        span = [mgr.level_of(b) for b in bits]
        assert max(span) - min(span) == len(bits) - 1  # contiguous


def test_the_probe_picks_the_layout_with_fewer_nodes_the_same_way_every_run() -> None:
    chosen = []
    for _ in range(2):
        mgr, problem = _vehicle()
        _game(mgr, problem, steps=12)
        c = mgr.layout.chosen
        assert c is not None
        assert c["after_steps"] == 10 or c["nodes"][0] >= MIN_NODES
        assert c["order"] == (c["candidates"][1] if c["nodes"][1] <= 0.9 * c["nodes"][0]
                              else c["candidates"][0])
        assert mgr.group_order() == c["order"]
        chosen.append((c["order"], c["nodes"], c["after_steps"]))
    assert chosen[0] == chosen[1]
    assert chosen[0][0] == ["x1", "x2", "x3", "u1", "u2"]


@pytest.mark.parametrize("steps", [3, 30])
def test_the_winning_set_does_not_depend_on_the_probe(steps: int) -> None:
    probed_mgr, probed = _vehicle()
    fixed_mgr, fixed = _vehicle(["x3", "u1", "u2", "x2", "x1"])
    a, b = _game(probed_mgr, probed, steps), _game(fixed_mgr, fixed, steps)
    assert fixed_mgr.layout.explicit and fixed_mgr.layout.chosen is None  # a given order stays
    assert a.winning.count() == b.winning.count()
    assert [r.states for r in a.trace] == [r.states for r in b.trace]


def test_no_probe_without_a_layout_or_once_chosen() -> None:
    assert order_probe(Manager()) is None
    mgr, problem = _vehicle()
    _game(mgr, problem, steps=12)
    assert mgr.layout.chosen is not None and order_probe(mgr) is None
