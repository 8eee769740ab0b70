"""The inner loop of a cascade (`redax.pipeline.cascade`) on a double integrator's velocity loop.

The inner state is the velocity `v` on [-1, 1] at 6 bits (cells of width W = 1/32), the input
the acceleration `a` in {-1, -1/2, 0, 1/2, 1}, one frame `v+ = v + a DT` with DT = 1/16 (a
shift of 0, 1 or 2 cells, so every image meets 3 cells: the closed image touches two faces).
References -1/2, 0 and 1/2 have tubes `|v - r| <= 2 W` (4 cells). Every step of the inner loop
is checked against the brute-force solvers of `tests.synthesis.explicit` run on the abstraction
read back as explicit sets (`tests.synthesis.test_reachability.Explicit`): the invariants, the
switch controllers continued by the stay controllers, their least-cost rules, the forward sets
frame by frame, the switch times, the envelopes and input ranges; true trajectories flown with
the least-cost input stay in the envelopes; bad references and periods get clear errors.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from redax.abstraction.overapprox import SoundBox
from redax.abstraction.samplers import Exhaustive
from redax.core.interface import Interface
from redax.core.interval import Interval, stack
from redax.errors import SynthesisError
from redax.pipeline.cascade import INIT, InnerLoop, inner_loop, switch_region
from redax.pipeline.problem import Problem
from redax.pipeline.stages import abstract_problem
from redax.pipeline.system import Control, Safety, State, build_problem, signature
from tests.synthesis import explicit
from tests.synthesis.test_reachability import Cell, Explicit, Pair

BITS = 6
W = 2.0 / 2**BITS
DT = 1.0 / 16.0
ACCEL = (-1.0, -0.5, 0.0, 0.5, 1.0)
REFS = {"neg": -0.5, "zero": 0.0, "pos": 0.5}
HALF = 2 * W
PERIOD = 40
SLACK = {"v": 0.125}
LIMITS = {"v": (-0.875, 0.875)}
INITIAL = {"v": (-0.1, 0.1)}

Box = dict[str, tuple[float, float]]


def tube(r: float, half: float = HALF) -> Box:
    return {"v": (r - half, r + half)}


def cost(u: Mapping[str, Any]) -> float:
    return abs(float(u["a"]))


def accel_box(x: Interval, u: np.ndarray) -> Interval:
    return stack([x[:, 0] + Interval(u[:, 0] * DT)], axis=1)


@dataclass
class Velocity:
    problem: Problem
    components: dict[str, Interface]
    ex: Explicit
    system: explicit.System


@pytest.fixture(scope="module")
def velocity() -> Velocity:
    states, controls = [State("v", -1.0, 1.0, bits=BITS)], [Control("a", ACCEL)]
    problem = build_problem(states, controls, Safety({"v": (-1.0, 1.0)}), name="velocity")
    comps = abstract_problem(problem, signature(states, controls), Exhaustive(),
                             SoundBox(accel_box), executor="serial")
    ex = Explicit(problem, comps, controls)
    return Velocity(problem, comps, ex, ex.system())


@pytest.fixture(scope="module")
def loop(velocity: Velocity) -> InnerLoop:
    refs = {name: tube(r) for name, r in REFS.items()}
    return inner_loop(velocity.problem, velocity.components, refs, PERIOD, cost=cost,
                      initial=INITIAL, slack=SLACK, limits=LIMITS)


# ------------------------------------------------------------------------------ brute force
def inside(ex: Explicit, box: Box) -> set[Cell]:
    """The cells whose closed box lies inside `box`."""
    out = set()
    for c in ex.cells:
        lo, hi = ex.spaces["v"].cell_bounds(np.array([c[0]]), ex.bits["v"])
        if box["v"][0] <= lo[0] and hi[0] <= box["v"][1]:
            out.add(c)
    return out


def meeting(ex: Explicit, box: Box) -> set[Cell]:
    """The cells whose closed box meets `box` (where a cascade starts from its initial box)."""
    out = set()
    for c in ex.cells:
        lo, hi = ex.spaces["v"].cell_bounds(np.array([c[0]]), ex.bits["v"])
        if lo[0] <= box["v"][1] and box["v"][0] <= hi[0]:
            out.add(c)
    return out


def region(a: Box, b: Box, slack: Mapping[str, float], limits: Box) -> Box:
    lo = max(min(a["v"][0], b["v"][0]) - slack["v"], limits["v"][0])
    hi = min(max(a["v"][1], b["v"][1]) + slack["v"], limits["v"][1])
    return {"v": (lo, hi)}


def _cost_of(j: Cell) -> float:
    return abs(ACCEL[j[0]])


@dataclass
class BruteStep:
    rule: set[Pair]
    sets: list[set[Cell]]
    frames: int
    invariant: set[Cell]
    won: set[Cell]


def brute_step(v: Velocity, refs: Mapping[str, Box], source: str, start: set[Cell],
               target: str, period: int, slack: Mapping[str, float] = SLACK,
               limits: Box = LIMITS, source_box: Box | None = None) -> BruteStep:
    """One step by brute force: the stay game of the target (and, for a switch, the
    reach-avoid game into its invariant inside the switch region, continued by the stay inputs
    on the invariant), the least-cost rule, the forward sets and the switch time."""
    ex = v.ex
    stay = explicit.solve_safety(v.system, inside(ex, refs[target]))
    inv = stay.winning
    if source == target:
        allowed, won = stay.allowed, inv
    else:
        box = region(source_box or refs[source], refs[target], slack, limits)
        reach = explicit.solve_reach(v.system, inv, inside(ex, box))
        allowed = {c: (stay.allowed[c] if c in inv else reach.allowed[c]) for c in reach.winning}
        won = reach.winning
    rule = set()
    for c, inputs in allowed.items():
        if inputs:
            least = min(_cost_of(j) for j in inputs)
            rule |= {(c, j) for j in inputs if _cost_of(j) == least}
    sets = ex.forward(rule, start, period)
    frames = next((k for k, s in enumerate(sets) if s <= inv), period + 1)
    return BruteStep(rule, sets, frames, inv, won)


def _input_range(rule: set[Pair], cells: set[Cell]) -> dict[str, tuple[float, float]]:
    used = [ACCEL[j[0]] for c, j in rule if c in cells]
    return {"a": (min(used), max(used))} if used else {}


# ------------------------------------------------------------------------------ the loop
def test_every_tube_has_its_brute_force_invariant_inside_it(velocity: Velocity,
                                                            loop: InnerLoop) -> None:
    ex = velocity.ex
    assert set(loop.invariants) == set(REFS)
    for name, r in REFS.items():
        cells = ex.cells_of(loop.invariants[name])
        assert cells, name
        assert cells == explicit.solve_safety(velocity.system, inside(ex, tube(r))).winning
        box = ex.hull(cells)
        assert r - HALF <= box["v"][0] and box["v"][1] <= r + HALF
    # the tube of 0 is the 4 cells [-1/16, 1/16]: each holds by a = 0 or a push inwards
    assert sorted(ex.cells_of(loop.invariants["zero"])) == [(30,), (31,), (32,), (33,)]


def test_the_loop_offers_every_switch_and_every_start(velocity: Velocity, loop: InnerLoop) -> None:
    assert loop.period == PERIOD
    assert loop.initial == velocity.ex.hull(meeting(velocity.ex, INITIAL)) == {"v": (-0.125,
                                                                                     0.125)}
    assert set(loop.steps) == {(s, t) for s in (*REFS, INIT) for t in REFS}
    for s in (*REFS, INIT):
        assert loop.allowed(s) == list(REFS)
    for key, step in loop.steps.items():
        assert (step.source, step.target) == key
        assert len(step.boxes) == len(step.inputs) == PERIOD + 1
        if step.source == step.target:
            assert step.frames == 0


def test_switch_times_and_envelopes_match_the_brute_force(velocity: Velocity,
                                                          loop: InnerLoop) -> None:
    ex = velocity.ex
    refs = {name: tube(r) for name, r in REFS.items()}
    for (source, target), step in loop.steps.items():
        start = (meeting(ex, INITIAL) if source == INIT
                 else ex.cells_of(loop.invariants[source]))
        want = brute_step(velocity, refs, source, start, target, PERIOD,
                          source_box=INITIAL if source == INIT else None)
        key = (source, target)
        assert ex.pairs_of(step.rule) == want.rule, key
        assert step.frames == want.frames, key
        assert step.frames <= PERIOD, key
        assert want.sets[step.frames] <= want.invariant, key
        assert step.frames == 0 or not want.sets[step.frames - 1] <= want.invariant, key
        for k in range(step.frames, PERIOD + 1):  # once in the invariant, always there
            assert want.sets[k] <= want.invariant, (key, k)
        for k, cells in enumerate(want.sets):
            assert cells and cells <= want.won, (key, k)
            assert step.boxes[k] == ex.hull(cells), (key, k)
            assert step.inputs[k] == _input_range(want.rule, cells), (key, k)
    # the switches between the references: a = +-1 moves one cell a frame for sure
    frames = {key: s.frames for key, s in loop.steps.items() if INIT not in key}
    assert frames == {("neg", "neg"): 0, ("neg", "zero"): 16, ("neg", "pos"): 32,
                      ("zero", "neg"): 16, ("zero", "zero"): 0, ("zero", "pos"): 16,
                      ("pos", "neg"): 32, ("pos", "zero"): 16, ("pos", "pos"): 0}


def test_true_trajectories_stay_in_the_envelopes(velocity: Velocity, loop: InnerLoop) -> None:
    ex = velocity.ex
    rng = np.random.default_rng(0)
    flown = 0
    for (source, target), step in loop.steps.items():
        start = (meeting(ex, INITIAL) if source == INIT
                 else ex.cells_of(loop.invariants[source]))
        inv = ex.cells_of(loop.invariants[target])
        ctrl = step.controller
        for c in sorted(start):
            lo, hi = ex.spaces["v"].cell_bounds(np.array([c[0]]), BITS)
            for v in rng.uniform(lo[0], hi[0], 3):
                for k in range(PERIOD + 1):
                    box = step.boxes[k]["v"]
                    assert box[0] <= v <= box[1], (source, target, k, v)
                    if k >= step.frames:
                        assert ctrl.cell([v]) in inv, (source, target, k, v)
                    if k == PERIOD:
                        break
                    a = min(ctrl.allowed_inputs_point([v]), key=cost)["a"]
                    lo_a, hi_a = step.inputs[k]["a"]
                    assert lo_a <= a <= hi_a, (source, target, k, v, a)
                    v = v + a * DT
                flown += 1
    assert flown == 3 * sum(len(meeting(ex, INITIAL)) if s == INIT
                            else len(ex.cells_of(loop.invariants[s])) for s, _ in loop.steps)


def test_a_switch_finishing_exactly_at_the_period_is_accepted(velocity: Velocity,
                                                              loop: InnerLoop) -> None:
    refs = {"neg": tube(-0.5), "zero": tube(0.0)}
    n = loop.steps["neg", "zero"].frames
    short = inner_loop(velocity.problem, velocity.components, refs, n, cost=cost, slack=SLACK,
                       limits=LIMITS)
    assert short.steps["neg", "zero"].frames == n == 16
    assert len(short.steps["neg", "zero"].boxes) == n + 1
    assert short.steps["neg", "zero"].boxes == loop.steps["neg", "zero"].boxes[:n + 1]


def test_starts_whose_switch_is_too_slow_are_dropped(velocity: Velocity) -> None:
    ex = velocity.ex
    refs = {"zero": tube(0.0), "pos": tube(0.5)}
    initial = {"v": (-0.3, -0.2)}
    period = 18
    start = meeting(ex, initial)
    slow = brute_step(velocity, refs, INIT, start, "pos", period, source_box=initial)
    fast = brute_step(velocity, refs, INIT, start, "zero", period, source_box=initial)
    assert slow.frames > period >= fast.frames
    res = inner_loop(velocity.problem, velocity.components, refs, period, cost=cost,
                     initial=initial, slack=SLACK, limits=LIMITS)
    assert res.allowed(INIT) == ["zero"]
    assert (INIT, "pos") not in res.steps
    assert res.steps[INIT, "zero"].frames == fast.frames
    assert res.allowed("zero") == ["zero", "pos"] and res.allowed("pos") == ["zero", "pos"]


# ------------------------------------------------------------------------------ bad input
def test_a_tube_no_input_can_hold_is_refused_by_name(velocity: Velocity) -> None:
    ex = velocity.ex
    thin = tube(0.0, W)  # two cells: every image meets three
    assert len(inside(ex, thin)) == 2
    assert explicit.solve_safety(velocity.system, inside(ex, thin)).winning == set()
    refs = {"neg": tube(-0.5), "thin": thin}
    with pytest.raises(SynthesisError, match=r"the tube of reference 'thin' .* has no invariant"):
        inner_loop(velocity.problem, velocity.components, refs, PERIOD, cost=cost,
                   slack=SLACK, limits=LIMITS)


def test_a_period_too_short_for_a_switch_is_refused_naming_it(velocity: Velocity) -> None:
    refs = {"neg": tube(-0.5), "zero": tube(0.0)}
    start = velocity.ex.cells_of(inner_loop(velocity.problem, velocity.components,
                                            {"neg": tube(-0.5)}, 1, cost=cost
                                            ).invariants["neg"])
    assert brute_step(velocity, refs, "neg", start, "zero", 15).frames == 16
    with pytest.raises(SynthesisError, match=r"the switch neg -> zero takes more than the "
                                             r"outer period of 15 frames"):
        inner_loop(velocity.problem, velocity.components, refs, 15, cost=cost, slack=SLACK,
                   limits=LIMITS)


def test_an_initial_box_too_far_from_every_reference_is_refused(velocity: Velocity) -> None:
    refs = {"zero": tube(0.0), "pos": tube(0.5)}
    initial = {"v": (-0.85, -0.75)}
    with pytest.raises(SynthesisError, match=r"no reference can be reached from the initial "
                                             r"box \{'v': \(-0.85, -0.75\)\} within 18 frames"):
        inner_loop(velocity.problem, velocity.components, refs, 18, cost=cost,
                   initial=initial, slack=SLACK, limits=LIMITS)


def test_limits_cutting_an_invariant_are_refused_naming_the_switch(velocity: Velocity) -> None:
    refs = {"neg": tube(-0.5), "zero": tube(0.0)}
    with pytest.raises(SynthesisError, match=r"the switch neg -> zero cannot start from every "
                                             r"cell of neg's invariant"):
        inner_loop(velocity.problem, velocity.components, refs, PERIOD, cost=cost,
                   slack=SLACK, limits={"v": (-0.5, 0.875)})


def test_reference_names_are_checked(velocity: Velocity) -> None:
    with pytest.raises(SynthesisError, match="at least one reference"):
        inner_loop(velocity.problem, velocity.components, {}, PERIOD, cost=cost)
    with pytest.raises(SynthesisError, match="'init' names the initial box"):
        inner_loop(velocity.problem, velocity.components, {INIT: tube(0.0)}, PERIOD, cost=cost)


def test_switch_region_is_the_widened_hull_cut_to_the_limits() -> None:
    a, b = {"v": (-0.5625, -0.4375)}, {"v": (-0.0625, 0.0625)}
    assert switch_region(a, b, {"v": 0.125}, {}) == {"v": (-0.6875, 0.1875)}
    assert switch_region(a, b, {"v": 0.125}, {"v": (-0.6, 0.9)}) == {"v": (-0.6, 0.1875)}
    assert switch_region(b, a, {}, {}) == {"v": (-0.5625, 0.0625)}


def test_every_point_of_the_initial_box_starts_in_a_start_cell(velocity: Velocity,
                                                              loop: InnerLoop) -> None:
    """Faces of the initial box and their nextafter neighbours inside it: each point's cell is
    a start cell of the INIT steps, and the saved start box holds it."""
    ex = velocity.ex
    starts = meeting(ex, INITIAL)
    lo, hi = INITIAL["v"]
    points = [lo, hi, np.nextafter(lo, np.inf), np.nextafter(hi, -np.inf), 0.0]
    for step in (s for (src, _), s in loop.steps.items() if src == INIT):
        for v in points:
            assert step.controller.cell([v]) in starts, v
            assert step.controller.is_winning_point([v]), v
            assert loop.initial["v"][0] <= v <= loop.initial["v"][1]
