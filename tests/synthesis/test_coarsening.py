"""Coarsening predecessors: winning sets stay inside the exact ones (soundness), greedy
quantization respects the node budget and picks the cheapest dimension, downsampling with
progress goes finer on stalls and ends at the exact basin."""

from __future__ import annotations

import math

import pytest

from redax import (
    CoarseningPre,
    DecompCPre,
    Interface,
    ReachGame,
    SafetyGame,
    SynthesisError,
    coarsen,
    downsample_with_progress,
    greedy_quantization,
)
from redax.synthesis.coarsening import CoarsenContext
from tests.synthesis.drift import CONTROL, STATES, P, drift

NB = 6


def disk(mgr, cx: float, cy: float, r: float, nbits: int = NB) -> Interface:
    """Cells inside a disk: a union of one box per column (not grid aligned: many nodes)."""
    w = 1.0 / (1 << nbits)
    pred = mgr.false
    for i in range(1 << nbits):
        x = (i + 0.5) * w
        if abs(x - cx) >= r:
            continue
        h = math.sqrt(r * r - (x - cx) ** 2)
        pred |= Interface.box_pred(mgr, {"px": P, "py": P},
                                   {"px": (i * w, (i + 1) * w), "py": (cy - h, cy + h)},
                                   bits={"px": nbits, "py": nbits}, inner=True, clip=True)
    return Interface.sink(mgr, {"px": P, "py": P}, pred, bits={"px": nbits, "py": nbits})


class Recorder:
    """Wraps a heuristic and records the sinks it hands to the predecessor."""

    def __init__(self, inner) -> None:
        self.inner, self.out, self.seen = inner, [], []

    def __call__(self, z, ctx):
        step = self.inner(z, ctx)
        self.seen.append(z)
        self.out.append(step.z)
        return step

    def __getattr__(self, name):
        return getattr(self.inner, name)


def _setup():
    mgr, comps = drift(NB)
    return mgr, DecompCPre(comps, STATES, CONTROL), disk(mgr, 0.5, 0.5, 0.23)


def _inside(mgr, a, b) -> bool:
    return (a & ~b) == mgr.false


def test_greedy_reach_is_sound_and_respects_the_budget() -> None:
    mgr, pre, target = _setup()
    exact = ReachGame(pre, target).run(progress=False)
    budget = 40
    heur = Recorder(greedy_quantization())
    coarse = ReachGame(CoarseningPre(pre, heur, max_nodes=budget), target).run(
        progress=False, steps=30, callback=lambda r: _check_iter(r))
    assert any(r.coarsened for r in coarse.trace) and heur.out
    for zin, zc in zip(heur.seen, heur.out, strict=True):
        assert zin.nodes > budget and zc.nodes <= budget
        assert _inside(mgr, zc.pred, zin.pred)
    assert _inside(mgr, coarse.winning.pred, exact.winning.pred)
    assert _inside(mgr, coarse.controller.winning, exact.winning.pred)
    # coarsening loses states along the way, never gains any
    pairs = list(zip(coarse.trace, exact.trace, strict=False))
    assert all(c.states <= e.states for c, e in pairs)
    assert any(c.states < e.states for c, e in pairs)
    # the coarse controller's inputs still lead down the exact levels' basins
    ctrl = coarse.controller
    for lv in range(1, len(ctrl.levels)):
        fresh = ctrl.levels[lv] & ~ctrl.levels[lv - 1]
        into = pre.pairs_node(ctrl.levels[lv - 1])
        assert _inside(mgr, ctrl.allowed & fresh, into)


def _check_iter(rec) -> None:
    assert rec.states >= 0 and rec.nodes >= 1


def test_greedy_step_picks_the_dimension_losing_fewest_states() -> None:
    mgr, pre, _ = _setup()
    z = disk(mgr, 0.5, 0.3, 0.2)
    z = Interface.sink(mgr, z.inputs, z.pred & Interface.box_pred(
        mgr, {"px": P, "py": P}, {"py": (0.0, 0.35)}, bits={"py": NB}), bits=z.prec)
    budget = z.nodes - 1
    out = greedy_quantization()(z, CoarsenContext(pre, budget)).z
    assert out.nodes <= budget and _inside(mgr, out.pred, z.pred)
    # one bit coarser along the dimension that kept more states
    kept = {x: coarsen(z, {x: NB - 1}).count() for x in ("px", "py")}
    best = max(kept, key=kept.get)
    assert kept["px"] != kept["py"]
    assert out.prec[best] <= NB - 1
    with pytest.raises(SynthesisError, match="budget"):
        greedy_quantization()(z, CoarsenContext(pre, None))


def test_greedy_safety_is_sound_and_invariant() -> None:
    mgr, pre, _ = _setup()
    safe = disk(mgr, 0.5, 0.5, 0.45)
    exact = SafetyGame(pre, safe).run(progress=False)
    res = SafetyGame(CoarseningPre(pre, greedy_quantization(), max_nodes=30), safe).run(
        progress=False, steps=40)
    assert _inside(mgr, res.winning.pred, exact.winning.pred)
    if res.fixed_point:
        z = res.winning.pred
        assert _inside(mgr, z, pre.pre_node(z) & safe.pred)  # a controlled invariant


@pytest.mark.parametrize("dynamics", [True, False])
def test_downsampling_goes_finer_on_stalls_and_ends_exact(dynamics: bool) -> None:
    mgr, pre, target = _setup()
    exact = ReachGame(pre, target).run(progress=False)
    heur = downsample_with_progress([{"px": 3, "py": 3}, {"px": 4, "py": 5}],
                                    coarsen_dynamics=dynamics)
    seen = []
    res = ReachGame(CoarseningPre(pre, heur), target).run(progress=False, callback=seen.append)
    assert heur.exact and res.fixed_point
    assert res.winning == exact.winning
    sizes = [r.states for r in res.trace]
    assert sizes == sorted(sizes)  # the basin only grows through the levels
    for lv in res.controller.levels:
        assert _inside(mgr, lv, exact.winning.pred)
    assert res.steps >= exact.steps


def test_coarsening_pre_validates_the_budget() -> None:
    _, pre, _ = _setup()
    with pytest.raises(SynthesisError, match="max_nodes"):
        CoarseningPre(pre, greedy_quantization(), max_nodes=0)
