"""Forward reachability of a closed loop (`redax.synthesis.reachability`) against explicit sets.

A random affine system `x+ = A x + B u + c` on [-1, 1] (1-2 states, each at 2 or 3 bits or on a
5-cell SCOTS grid whose 3-bit code has unused codes; a control of 2-3 values, evenly spaced or
not, and sometimes a second one of 2 values) is sampled cell by cell (`Exhaustive`) through its
interval enclosure; each state's component reads a random subset of the other variables.
`Explicit` reads the abstraction back one cube at a time (the cells, the inputs, the successor
cells of every cell-input pair), so the checks use plain Python sets: `forward_reach` step by
step, `least_cost_rule` against the cheapest of `allowed_inputs`, `cell_box` against the cells'
bounds, and true trajectories of the point dynamics under the rule against the reached cells.
Controllers come from the safety game (checked against the brute-force solver of
`tests.synthesis.explicit`) or are random allowed sets with a random winning set.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax.abstraction.overapprox import SoundBox
from redax.abstraction.samplers import Exhaustive
from redax.core.bdd import Node
from redax.core.bitvec import code_bdd
from redax.core.interface import Interface
from redax.core.interval import Interval, stack
from redax.core.spaces import DiscreteSet
from redax.errors import SynthesisError
from redax.pipeline.problem import NEXT, Problem
from redax.pipeline.stages import abstract_problem, predecessor
from redax.pipeline.system import Component, Control, Safety, State, build_problem, signature
from redax.synthesis.controller import MemorylessController
from redax.synthesis.games import SafetyGame
from redax.synthesis.reachability import cell_box, forward_reach, least_cost_rule
from tests.synthesis import explicit

Cell = tuple[int, ...]
Pair = tuple[Cell, Cell]  # (state cell, input index tuple)

STATE_NAMES = ("x", "y")
CONTROL_NAMES = ("u", "w")
COEFFS = (-0.5, -0.25, 0.0, 0.25, 0.5)
OFFSETS = (-0.25, 0.0, 0.25)
GAINS = (0.0, 0.5, 1.0)
GRIDS = (("bits", 2), ("bits", 3), ("eta", 0.4))
FIRST_VALUES = ((-0.5, 0.5), (-0.5, 0.0, 0.5), (0.0, 0.25, 0.5), (-0.5, 0.0, 0.25))
SECOND_VALUES = ((-0.25, 0.25),)
SAFE = ((-1.0, 1.0), (-0.5, 1.0), (-1.0, 0.5), (-0.75, 0.75))
STEPS = 4


# ------------------------------------------------------------------------------ random systems
@dataclass(frozen=True)
class SystemSpec:
    """A random affine system as plain data (built into a fresh manager by `build`)."""

    grids: tuple[tuple[str, float], ...]
    a: tuple[tuple[float, ...], ...]
    b: tuple[tuple[float, ...], ...]
    c: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]
    reads: tuple[tuple[str, ...], ...]

    @property
    def states(self) -> tuple[str, ...]:
        return STATE_NAMES[:len(self.grids)]

    @property
    def controls(self) -> tuple[str, ...]:
        return CONTROL_NAMES[:len(self.values)]

    def box(self, x: Interval, u: np.ndarray) -> Interval:
        """The enclosure of one step over the boxes `x` (N, d) under controls `u` (N, m)."""
        cols = []
        for i in range(len(self.grids)):
            acc = Interval(u @ np.array(self.b[i]) + self.c[i])
            for j, aij in enumerate(self.a[i]):
                if aij:
                    acc = acc + aij * x[:, j]
            cols.append(acc)
        return stack(cols, axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The point dynamics."""
        return np.array(self.a) @ x + np.array(self.b) @ u + np.array(self.c)


@st.composite
def systems(draw: st.DrawFn) -> SystemSpec:
    n = draw(st.integers(1, 2))
    grids = tuple(draw(st.sampled_from(GRIDS)) for _ in range(n))
    values = (draw(st.sampled_from(FIRST_VALUES)),)
    if draw(st.booleans()):
        values += (draw(st.sampled_from(SECOND_VALUES)),)
    a = tuple(tuple(draw(st.sampled_from(COEFFS)) for _ in range(n)) for _ in range(n))
    b = tuple(tuple(draw(st.sampled_from(GAINS)) for _ in values) for _ in range(n))
    c = tuple(draw(st.sampled_from(OFFSETS)) for _ in range(n))
    names = STATE_NAMES[:n] + CONTROL_NAMES[:len(values)]
    reads = [(x, *(v for v in names if v != x and draw(st.booleans())))
             for x in STATE_NAMES[:n]]
    unread = [u for u in CONTROL_NAMES[:len(values)] if not any(u in r for r in reads)]
    reads[0] += tuple(unread)  # every control is read somewhere (else it is not declared)
    return SystemSpec(grids, a, b, c, values, tuple(reads))


def _state(name: str, grid: tuple[str, float]) -> State:
    kind, arg = grid
    if kind == "bits":
        return State(name, -1.0, 1.0, bits=int(arg))
    return State(name, -1.0, 1.0, eta=arg, strict=False)


@dataclass
class Built:
    spec: SystemSpec
    problem: Problem
    components: dict[str, Interface]
    explicit: Explicit


def build(spec: SystemSpec) -> Built:
    states = [_state(x, g) for x, g in zip(spec.states, spec.grids, strict=True)]
    controls = [Control(u, v) for u, v in zip(spec.controls, spec.values, strict=True)]
    problem = build_problem(states, controls, Safety({x: (-1.0, 1.0) for x in spec.states}),
                            components=[Component((r[0],), r) for r in spec.reads])
    comps = abstract_problem(problem, signature(states, controls), Exhaustive(),
                             SoundBox(spec.box), executor="serial")
    return Built(spec, problem, comps, Explicit(problem, comps, controls))


# ------------------------------------------------------------------------------ explicit sets
class Explicit:
    """The abstraction as explicit sets, read from its BDDs one cube at a time.

    Cells are tuples of cell indices (state order), inputs tuples of control indices (control
    order); `succ[(cell, input)]` is the set of successor cells (empty: some component blocks).
    """

    def __init__(self, problem: Problem, components: Mapping[str, Interface],
                 controls: Sequence[Control]) -> None:
        mgr = self.mgr = problem.mgr
        self.problem = problem
        self.names = list(problem.states)
        self.spaces = dict(problem.states)
        self.bits = dict(problem.bits)
        self.control_spaces = dict(problem.controls)
        self.control_bits = {u: int(s.num_bits) for u, s in self.control_spaces.items()}
        self.values = {c.name: c.values for c in controls}
        self.cells: list[Cell] = list(itertools.product(
            *[range(self.spaces[x].ncells(self.bits[x])) for x in self.names]))
        self.inputs: list[Cell] = list(itertools.product(
            *[range(s.ncells(self.control_bits[u])) for u, s in self.control_spaces.items()]))
        self._cube = {c: self._code_cube(self.names, self.spaces, self.bits, c)
                      for c in self.cells}
        self._input_cube = {j: self._code_cube(list(self.control_spaces), self.control_spaces,
                                               self.control_bits, j) for j in self.inputs}
        self.succ: dict[Pair, frozenset[Cell]] = {}
        position = {x: k for k, x in enumerate(self.names)}
        for cell in self.cells:
            for j in self.inputs:
                here = self._cube[cell] & self._input_cube[j]
                parts: list[tuple[list[int], set[Cell]]] = []
                for f in components.values():
                    outs = [o[:-len(NEXT)] for o in f.outputs]
                    base = f.pred & here
                    found = set()
                    if base != mgr.false:
                        for t in itertools.product(*[range(self.spaces[x].ncells(self.bits[x]))
                                                     for x in outs]):
                            nxt = self._code_cube([x + NEXT for x in outs],
                                                  {x + NEXT: self.spaces[x] for x in outs},
                                                  {x + NEXT: self.bits[x] for x in outs}, t)
                            if (base & nxt) != mgr.false:
                                found.add(t)
                    parts.append(([position[x] for x in outs], found))
                succ = set()
                for combo in itertools.product(*[p[1] for p in parts]):
                    cell_next = [0] * len(self.names)
                    for (where, _), t in zip(parts, combo, strict=True):
                        for k, i in zip(where, t, strict=True):
                            cell_next[k] = i
                    succ.add(tuple(cell_next))
                self.succ[cell, j] = frozenset(succ)

    def _code_cube(self, names: Sequence[str], spaces: Mapping[str, Any],
                   bits: Mapping[str, int], idx: Cell) -> Node:
        out = self.mgr.true
        for name, i in zip(names, idx, strict=True):
            code = int(np.asarray(spaces[name].code_of_index(int(i), bits[name])))
            out &= code_bdd(self.mgr, self.mgr.bits(name, bits[name]), code)
        return out

    # -------------------------------------------------------------- sets <-> BDDs
    def cube(self, cell: Cell) -> Node:
        return self._cube[cell]

    def state_set(self, cells: set[Cell]) -> Node:
        out = self.mgr.false
        for c in cells:
            out |= self._cube[c]
        return out

    def pair_set(self, pairs: set[Pair]) -> Node:
        out = self.mgr.false
        for c, j in pairs:
            out |= self._cube[c] & self._input_cube[j]
        return out

    def cells_of(self, node: Node) -> set[Cell]:
        """The cells of a BDD over the state bits (which must hold no other code)."""
        out = {c for c in self.cells if (node & self._cube[c]) != self.mgr.false}
        assert node == self.state_set(out), "the set holds codes that are not cells"
        return out

    def pairs_of(self, rule: Node) -> set[Pair]:
        """The cell-input pairs of a BDD over (x, u) (which must hold no other code)."""
        out = {(c, j) for c in self.cells for j in self.inputs
               if (rule & self._cube[c] & self._input_cube[j]) != self.mgr.false}
        assert rule == self.pair_set(out), "the rule holds codes that are not cell-input pairs"
        return out

    # -------------------------------------------------------------- inputs
    def index_of(self, inp: Mapping[str, Any]) -> Cell:
        """The input index tuple of a controller's `{u: value}` (grid points, or the declared
        values of an uneven control's `DiscreteSet`)."""
        return tuple(int(np.asarray(s.index_of_value(np.array([inp[u]]), name=u)
                                    if isinstance(s, DiscreteSet)
                                    else s.index(np.array([inp[u]]), name=u))[0])
                     for u, s in self.control_spaces.items())

    def value_of(self, j: Cell) -> np.ndarray:
        """The declared control values of an input index tuple."""
        return np.array([self.values[u][i] for u, i in zip(self.control_spaces, j, strict=True)])

    def non_blocking(self) -> list[Pair]:
        return [p for p, nxt in self.succ.items() if nxt]

    # -------------------------------------------------------------- reachability
    def forward(self, pairs: set[Pair], start: set[Cell], steps: int) -> list[set[Cell]]:
        """`X_0 = start`, `X_{k+1}` = the successors of the pairs of `pairs` in `X_k`."""
        sets = [set(start)]
        for _ in range(steps):
            sets.append({t for (c, j) in pairs if c in sets[-1] for t in self.succ[c, j]})
        return sets

    def hull(self, cells: set[Cell]) -> dict[str, tuple[float, float]] | None:
        """Per state, `[min lo, max hi]` of the cells' bounds (None: no cell)."""
        if not cells:
            return None
        out = {}
        for k, x in enumerate(self.names):
            idx = np.array(sorted({c[k] for c in cells}))
            lo, hi = self.spaces[x].cell_bounds(idx, self.bits[x])
            out[x] = (float(np.min(lo)), float(np.max(hi)))
        return out

    def system(self) -> explicit.System:
        """The brute-force solver's explicit system (`tests.synthesis.explicit`)."""
        return explicit.System(self.mgr, self.spaces, {x: x + NEXT for x in self.names},
                               self.control_spaces, {**self.bits, **self.control_bits},
                               dict(self.succ))


# ------------------------------------------------------------------------------ controllers
def _controller(built: Built, rng: random.Random, from_game: bool) -> MemorylessController:
    """The safety game's controller in a random box (its winning set and allowed inputs checked
    against the brute-force solver), or a random one: random non-blocking allowed pairs, some
    on cells outside a random winning set."""
    problem, ex = built.problem, built.explicit
    if from_game:
        box = {x: rng.choice(SAFE) for x in problem.states}
        safe = Interface.box_sink(problem.mgr, problem.states, box, problem.bits, inner=True)
        res = SafetyGame(predecessor(problem, built.components), safe).run(progress=False)
        sol = explicit.solve_safety(ex.system(), ex.cells_of(safe.pred))
        ctrl = res.controller
        assert ex.cells_of(ctrl.winning) == sol.winning
        for c in sol.winning:
            assert {ex.index_of(d) for d in ctrl.allowed_inputs(c)} == sol.allowed[c], c
        return ctrl
    density = rng.choice([0.2, 0.5, 0.9])
    pairs = {p for p in ex.non_blocking() if rng.random() < density}
    winning = {c for c, _ in pairs if rng.random() < 0.8}
    prec = {**problem.bits, **ex.control_bits}
    ctrl = MemorylessController(problem.mgr, problem.states, problem.controls, prec,
                                ex.pair_set(pairs), [ex.state_set(winning)], kind="safety")
    for c in winning:
        assert {ex.index_of(d) for d in ctrl.allowed_inputs(c)} == {j for (s, j) in pairs
                                                                    if s == c}
    return ctrl


def _cost(ex: Explicit, rng: random.Random):
    """A random cost per control value (small integers: many ties), summed over controls."""
    table = {u: [rng.choice([0, 1, 2]) for _ in range(s.ncells(ex.control_bits[u]))]
             for u, s in ex.control_spaces.items()}

    def cost(inp: Mapping[str, Any]) -> float:
        j = ex.index_of(inp)
        return float(sum(table[u][i] for u, i in zip(ex.control_spaces, j, strict=True)))

    return cost


seeds = st.integers(0, 2**32 - 1)


# ------------------------------------------------------------------------------ forward_reach
@settings(max_examples=30)
@given(systems(), seeds, st.sampled_from([0.1, 0.4, 0.8, 1.0]))
def test_forward_reach_matches_the_explicit_sets_at_every_step(spec: SystemSpec, seed: int,
                                                               density: float) -> None:
    built = build(spec)
    ex, problem = built.explicit, built.problem
    rng = random.Random(seed)
    # any cell-input pairs, blocking ones included (they contribute nothing)
    pairs = {(c, j) for c in ex.cells for j in ex.inputs if rng.random() < density}
    start = {c for c in ex.cells if rng.random() < 0.3}
    got = forward_reach(list(built.components.values()), ex.pair_set(pairs),
                        ex.state_set(start), STEPS, list(problem.states))
    want = ex.forward(pairs, start, STEPS)
    assert len(got) == STEPS + 1
    assert got[0] == ex.state_set(start)
    for k, (node, cells) in enumerate(zip(got, want, strict=True)):
        assert ex.cells_of(node) == cells, k
        assert node == ex.state_set(cells), k


def test_forward_reach_of_a_fixed_system_moves_as_the_dynamics() -> None:
    """x+ = x / 2 + u on 3 bits of [-1, 1] (cell i is [-1 + i/4, -3/4 + i/4]), from the top
    cell 7 under u = 0: [0.75, 1] goes to [0.375, 0.5], which meets cells 5 and 6 (a closed
    box touching a face meets both cells); 5 and 6 go to [0.125, 0.25] and [0.25, 0.375]:
    cells 4 and 5; 4 goes to [0, 0.125], which touches cell 3."""
    spec = SystemSpec((("bits", 3),), ((0.5,),), ((1.0,),), (0.0,), ((-0.5, 0.0, 0.5),),
                      (("x", "u"),))
    built = build(spec)
    ex = built.explicit
    zero = (1,)  # u = 0 is the middle value
    pairs = {(c, zero) for c in ex.cells}
    sets = forward_reach(list(built.components.values()), ex.pair_set(pairs),
                         ex.state_set({(7,)}), 3, ["x"])
    got = [sorted(ex.cells_of(s)) for s in sets]
    assert got == [[(7,)], [(5,), (6,)], [(4,), (5,)], [(3,), (4,), (5,)]]
    assert got == [sorted(s) for s in ex.forward(pairs, {(7,)}, 3)]
    assert forward_reach(list(built.components.values()), ex.pair_set(pairs),
                         ex.state_set({(7,)}), 0, ["x"]) == [ex.state_set({(7,)})]


def test_forward_reach_refuses_missing_components() -> None:
    spec = SystemSpec((("bits", 2), ("bits", 2)), ((0.5, 0.0), (0.0, 0.5)),
                      ((0.5,), (0.5,)), (0.0, 0.0), ((-0.5, 0.5),), (("x", "u"), ("y", "u")))
    built = build(spec)
    mgr = built.problem.mgr
    with pytest.raises(SynthesisError, match="at least one component"):
        forward_reach([], mgr.true, mgr.true, 1, ["x", "y"])
    with pytest.raises(SynthesisError, match=r"next value of \['y'\]"):
        forward_reach([built.components["F_x"]], mgr.true, mgr.true, 1, ["x", "y"])


# ------------------------------------------------------------------------------ least_cost_rule
@settings(max_examples=30)
@given(systems(), seeds, st.booleans())
def test_least_cost_rule_keeps_exactly_the_cheapest_allowed_inputs(spec: SystemSpec, seed: int,
                                                                   from_game: bool) -> None:
    built = build(spec)
    ex = built.explicit
    rng = random.Random(seed)
    ctrl = _controller(built, rng, from_game)
    cost = _cost(ex, rng)
    rule = least_cost_rule(ctrl, cost)
    want: set[Pair] = set()
    for c in ex.cells:
        if not ctrl.is_winning(c):
            continue
        allowed = ctrl.allowed_inputs(c)
        if allowed:
            least = min(cost(d) for d in allowed)
            want |= {(c, ex.index_of(d)) for d in allowed if cost(d) == least}
    assert ex.pairs_of(rule) == want
    # every winning cell with an allowed input keeps one, and nothing outside the winning set
    won = ex.cells_of(ctrl.winning)
    assert {c for c, _ in want} == {c for c in won if ctrl.allowed_inputs(c)}
    assert (rule & ~ctrl.winning) == ex.mgr.false


def test_least_cost_rule_on_a_known_controller() -> None:
    """Cells 0..3 of x; inputs u in {-0.5, 0, 0.5} cost |u|: cell 0 allows {-0.5, 0.5} (tie:
    both kept), cell 1 {0, 0.5} (0), cell 2 nothing, cell 3 {0.5} but is not winning."""
    spec = SystemSpec((("bits", 2),), ((0.0,),), ((0.5,),), (0.0,), ((-0.5, 0.0, 0.5),),
                      (("x", "u"),))
    built = build(spec)
    ex, problem = built.explicit, built.problem
    allowed = {((0,), (0,)), ((0,), (2,)), ((1,), (1,)), ((1,), (2,)), ((3,), (2,))}
    ctrl = MemorylessController(problem.mgr, problem.states, problem.controls,
                                {**problem.bits, **ex.control_bits}, ex.pair_set(allowed),
                                [ex.state_set({(0,), (1,), (2,)})], kind="safety")
    rule = least_cost_rule(ctrl, lambda d: abs(d["u"]))
    assert ex.pairs_of(rule) == {((0,), (0,)), ((0,), (2,)), ((1,), (1,))}


# ------------------------------------------------------------------------------ cell_box
@settings(max_examples=30)
@given(systems(), seeds, st.sampled_from([0.0, 0.1, 0.5, 1.0]))
def test_cell_box_is_the_hull_of_the_cells(spec: SystemSpec, seed: int, p: float) -> None:
    built = build(spec)
    ex, problem = built.explicit, built.problem
    rng = random.Random(seed)
    cells = {c for c in ex.cells if rng.random() < p}
    box = cell_box(problem.mgr, problem.states, problem.bits, ex.state_set(cells))
    assert box == ex.hull(cells)
    if cells:
        assert set(box) == set(problem.states)
        one = rng.choice(sorted(cells))
        single = cell_box(problem.mgr, problem.states, problem.bits, ex.cube(one))
        for k, x in enumerate(problem.states):
            lo, hi = problem.states[x].cell_bounds(np.array([one[k]]), problem.bits[x])
            assert single[x] == (float(lo[0]), float(hi[0]))
    else:
        assert box is None


def test_cell_box_of_known_cells() -> None:
    spec = SystemSpec((("bits", 3), ("eta", 0.4)), ((0.0, 0.0), (0.0, 0.0)), ((0.0,), (0.0,)),
                      (0.0, 0.0), ((-0.5, 0.5),), (("x", "u"), ("y",)))
    built = build(spec)
    ex, problem = built.explicit, built.problem
    node = ex.state_set({(1, 0), (2, 3)})  # x cells [-0.75, -0.5], [-0.5, -0.25]; y 0 and 3
    assert cell_box(problem.mgr, problem.states, problem.bits, node) == {
        "x": (-0.75, -0.25), "y": (-1.0, pytest.approx(0.6, abs=1e-15))}
    assert cell_box(problem.mgr, problem.states, problem.bits, problem.mgr.false) is None


# ------------------------------------------------------------------------------ soundness
@settings(max_examples=30)
@given(systems(), seeds, st.booleans())
def test_true_trajectories_under_the_rule_stay_in_the_reached_cells(spec: SystemSpec, seed: int,
                                                                    from_game: bool) -> None:
    built = build(spec)
    ex, problem = built.explicit, built.problem
    rng = random.Random(seed)
    ctrl = _controller(built, rng, from_game)
    rule = least_cost_rule(ctrl, _cost(ex, rng))
    pairs = ex.pairs_of(rule)
    won = sorted(ex.cells_of(ctrl.winning))
    start = {c for c in won if rng.random() < 0.5} or set(won[:1])
    sets = forward_reach(list(built.components.values()), rule, ex.state_set(start), STEPS,
                         list(problem.states))
    reached = [ex.cells_of(s) for s in sets]
    assert reached == ex.forward(pairs, start, STEPS)
    np_rng = np.random.default_rng(seed)
    visited = 0
    for c0 in sorted(start):
        for _ in range(3):
            lo, hi = zip(*(problem.states[x].cell_bounds(np.array([c0[k]]), problem.bits[x])
                           for k, x in enumerate(problem.states)), strict=True)
            point = np_rng.uniform(np.concatenate(lo), np.concatenate(hi))
            for k in range(STEPS + 1):
                cell = ctrl.cell(point)  # OutOfDomainError if a true step left the domain
                assert cell in reached[k], (k, point.tolist(), cell)
                visited += 1
                if k == STEPS:
                    break
                moves = sorted(j for (c, j) in pairs if c == cell)
                if not moves:  # the rule takes no input here: the loop stops
                    break
                point = spec.step(point, ex.value_of(rng.choice(moves)))
    assert visited >= len(start)


def _cell_box_with_unused_codes(with_cell: bool) -> tuple[Any, Any, bool]:
    """cell_box of y's unused code 6 (x free), joined with the cell (2, 1) when `with_cell`, on
    x at 3 bits and y on a 5-cell SCOTS grid of [-1, 1] (codes 5, 6 and 7 of y are not cells):
    (the box or the exception's text, the hull of the node's cells, whether the node holds a
    code that is not a cell). Plain data only: a failing check must not keep the manager alive
    in its traceback."""
    built = build(SystemSpec((("bits", 3), ("eta", 0.4)), ((0.0, 0.0), (0.0, 0.0)),
                             ((0.0,), (0.0,)), (0.0, 0.0), ((-0.5, 0.5),), (("x", "u"), ("y",))))
    ex, problem = built.explicit, built.problem
    mgr = problem.mgr
    cells = {(2, 1)} if with_cell else set()
    node = code_bdd(mgr, mgr.bits("y", 3), 6) | ex.state_set(cells)
    assert {c for c in ex.cells if (node & ex.cube(c)) != mgr.false} == cells
    stray = node != ex.state_set(cells)
    got = cell_box(mgr, problem.states, problem.bits, node)
    return got, ex.hull(cells), stray


def test_cell_box_of_codes_that_are_not_cells_is_none() -> None:
    got, want, stray = _cell_box_with_unused_codes(False)
    assert stray and want is None
    assert got is None


def test_cell_box_ignores_codes_that_are_not_cells() -> None:
    got, want, stray = _cell_box_with_unused_codes(True)
    assert stray and want == {"x": (-0.5, -0.25), "y": (-0.6, pytest.approx(-0.2, abs=1e-15))}
    assert got == want
