"""Random explicit finite transition systems, their BDD interfaces, and a brute-force solver.

A system has states = product of the cells of its state variables, controls = product of the
cells of its control variables, and `succ[(s, u)]`: a set of successor states (empty = the input
blocks). The solver uses plain Python sets only, so it checks the BDD games independently.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from redax import DiscreteSet, DynamicCover, Interface, Manager
from redax.core.bitvec import code_bdd
from redax.core.spaces import Space

State = tuple[int, ...]


def cell_cube(mgr: Manager, name: str, space: Space, nbits: int, idx: int):
    """The BDD of cell `idx` of `name` (through the space's own code: binary or Gray)."""
    lo, _ = space.cell_bounds(np.array([idx]), nbits)
    code = int(space.codes(lo, nbits, name).reshape(-1)[0])
    return code_bdd(mgr, mgr.bits(name, nbits), code)


@dataclass
class System:
    mgr: Manager
    states: dict[str, Space]  # x -> space
    nexts: dict[str, str]  # x -> x_next
    controls: dict[str, Space]
    bits: dict[str, int]
    succ: dict[tuple[State, State], frozenset[State]]

    @property
    def state_cells(self) -> list[State]:
        return list(itertools.product(*[range(s.ncells(self.bits[x]))
                                        for x, s in self.states.items()]))

    @property
    def control_cells(self) -> list[State]:
        return list(itertools.product(*[range(s.ncells(self.bits[u]))
                                        for u, s in self.controls.items()]))

    def cube(self, names: list[str], cell: State):
        out = self.mgr.true
        for n, i in zip(names, cell, strict=True):
            space = self.states.get(n) or self.controls.get(n) or self.states[self._cur(n)]
            out &= cell_cube(self.mgr, n, space, self.bits[self._cur(n)], i)
        return out

    def _cur(self, n: str) -> str:
        for x, xn in self.nexts.items():
            if xn == n:
                return x
        return n

    def state_set(self, cells) -> object:
        out = self.mgr.false
        for c in cells:
            out |= self.cube(list(self.states), c)
        return out

    def sink(self, cells) -> Interface:
        return Interface.sink(self.mgr, self.states, self.state_set(cells),
                              bits={x: self.bits[x] for x in self.states})

    def interface(self) -> Interface:
        mgr = self.mgr
        pred = mgr.false
        xs, us, xns = list(self.states), list(self.controls), list(self.nexts.values())
        for (s, u), nxt in self.succ.items():
            if not nxt:
                continue
            post = mgr.false
            for t in nxt:
                post |= self.cube(xns, t)
            pred |= self.cube(xs, s) & self.cube(us, u) & post
        ins = {**self.states, **self.controls}
        outs = {self.nexts[x]: s for x, s in self.states.items()}
        bits = {**self.bits, **{self.nexts[x]: self.bits[x] for x in self.states}}
        return Interface(mgr, ins, outs, pred, bits={k: v for k, v in bits.items()
                                                       if (ins | outs)[k].dynamic})


def random_system(seed: int, p_block: float = 0.2, max_succ: int = 3) -> System:
    """A random non-deterministic system over a DiscreteSet(3) x periodic 2-bit cover state and a
    DiscreteSet(3) control (unused codes in both kinds of spaces, Gray code on the cover)."""
    rng = random.Random(seed)
    mgr = Manager()
    states = {"a": DiscreteSet(3), "b": DynamicCover(0.0, 1.0, periodic=True)}
    nexts = {"a": "a_next", "b": "b_next"}
    controls = {"u": DiscreteSet(3)}
    bits = {"a": 2, "b": 2, "u": 2}
    for x, s in states.items():
        mgr.register(x, s)
        mgr.register(nexts[x], s)
        mgr.declare(x, nexts[x], bits=bits[x])
    mgr.register("u", controls["u"])
    mgr.declare("u", bits=2)
    sys = System(mgr, states, nexts, controls, bits, {})
    cells = sys.state_cells
    for s in cells:
        for u in sys.control_cells:
            if rng.random() < p_block:
                sys.succ[(s, u)] = frozenset()
            else:
                k = rng.randint(1, max_succ)
                sys.succ[(s, u)] = frozenset(rng.sample(cells, k))
    return sys


def random_subset(rng: random.Random, cells, p: float) -> set:
    """Each cell with probability p; one cell when none was drawn (games refuse empty
    targets)."""
    cells = list(cells)
    return {c for c in cells if rng.random() < p} or {rng.choice(cells)}


# ------------------------------------------------------------------------------ brute force
def _pairs(sys: System, win: set[State]) -> set[tuple[State, State]]:
    return {(s, u) for (s, u), nxt in sys.succ.items() if nxt and nxt <= win}


@dataclass
class Solution:
    winning: set[State]
    level: dict[State, int]
    allowed: dict[State, set[State]]
    basins: list[set[State]]


def solve_reach(sys: System, target: set[State], safe: set[State] | None = None,
                shrink: Callable[[set[State]], set[State]] | None = None) -> Solution:
    """Least fixed point of W -> W | (pre(shrink(W)) & S) | T with the controller rules of the
    BDD game (`shrink` models a coarsening predecessor; the identity by default)."""
    shrink = shrink or set
    win: set[State] = set()
    level: dict[State, int] = {}
    allowed: dict[State, set[State]] = {}
    basins: list[set[State]] = []
    while True:
        pairs = _pairs(sys, shrink(win))
        pre = {s for s, _ in pairs}
        new = win | ((pre & safe) if safe is not None else pre) | target
        for s in new - win:
            level[s] = len(basins)
            allowed[s] = {u for (s2, u) in pairs if s2 == s}
        basins.append(new)
        if new == win:
            break
        win = new
    for t in target:
        stay = {u for (s2, u) in pairs if s2 == t}
        allowed[t] = stay or {u for u in sys.control_cells if sys.succ[(t, u)]}
    return Solution(win, level, allowed, basins)


def solve_safety(sys: System, safe: set[State],
                 shrink: Callable[[set[State]], set[State]] | None = None) -> Solution:
    """Greatest fixed point of W -> W & pre(shrink(W)) & S; allowed inputs keep the state in
    shrink(W) (`shrink`: as for `solve_reach`)."""
    shrink = shrink or set
    win = set(safe)
    basins = [set(win)]
    while True:
        pairs = _pairs(sys, shrink(win))
        new = win & {s for s, _ in pairs} & safe
        basins.append(new)
        if new == win:
            break
        win = new
    allowed = {s: {u for (s2, u) in pairs if s2 == s} for s in win}
    return Solution(win, dict.fromkeys(win, 0), allowed, basins)


def coarsen_cover(sys: System, var: str, bits: int) -> Callable[[set[State]], set[State]]:
    """The explicit `A lsb. W` of cover variable `var` down to `bits` bits: a state stays when
    every state sharing its other coordinates and the first `bits` bits of its `var` code is in
    W (codes through the space's own code, Gray on periodic covers)."""
    names = list(sys.states)
    axis = names.index(var)
    space, full = sys.states[var], sys.bits[var]
    cells = np.arange(space.ncells(full))
    lo, _ = space.cell_bounds(cells, full)
    parent = (space.codes(lo, full, var).reshape(-1) >> (full - bits)).tolist()

    def shrink(win: set[State]) -> set[State]:
        def group(s: State) -> list[State]:
            return [s[:axis] + (c,) + s[axis + 1:] for c in cells.tolist()
                    if parent[c] == parent[s[axis]]]

        return {s for s in win if all(t in win for t in group(s))}

    return shrink


# ------------------------------------------------------------------------------ automata
def product_system(sys: System, automaton, labels: dict[str, set[State]], var: str = "q"
                   ) -> System:
    """The explicit product with a deterministic automaton: states `(s, q)` (q an index), and
    `succ((s, q), u) = {(t, δ(q, v(t))) : t in succ(s, u)}` (a blocking input still blocks)."""
    from redax.synthesis.product import automaton_space, declare_automaton

    declare_automaton(sys.mgr, automaton, var)
    space = automaton_space(automaton)

    def delta(q: int, t: State) -> int:
        val = {lab: t in labels[lab] for lab in automaton.labels}
        return automaton.index(automaton.step(automaton.states[q], val))

    succ = {}
    for (s, u), nxt in sys.succ.items():
        for q in range(len(automaton.states)):
            succ[((*s, q), u)] = frozenset((*t, delta(q, t)) for t in nxt)
    return System(sys.mgr, {**sys.states, var: space}, {**sys.nexts, var: var + "_next"},
                  sys.controls, {**sys.bits, var: space.num_bits}, succ)


def start_state(automaton, labels: dict[str, set[State]], s: State) -> int:
    """`δ(q_init, v(s))` as an index."""
    val = {lab: s in labels[lab] for lab in automaton.labels}
    return automaton.index(automaton.step(automaton.initial, val))


def solve_buchi(sys: System, accepting: set[State]) -> Solution:
    """`νZ. μY. (B & pre(Z)) | pre(Y)` with the reach game's controller of the last inner game,
    whose target states (level 0) allow the inputs that keep the state in Z."""
    win = set(sys.state_cells)
    while True:
        target = accepting & {s for s, _ in _pairs(sys, win)}
        sol = solve_reach(sys, target) if target else None
        new = win & sol.winning if sol else set()
        if new == win:
            break
        win = new
    if not win:
        return Solution(set(), {}, {}, [])
    keep = _pairs(sys, win)
    allowed = {s: ({u for (s2, u) in keep if s2 == s} if sol.level[s] == 0 else sol.allowed[s])
               for s in win}
    return Solution(win, {s: sol.level[s] for s in win}, allowed, sol.basins)


def solve_cobuchi(sys: System, stay: set[State]) -> Solution:
    """`μY. νZ. (C & pre(Z)) | pre(Y)`; a state of rank j allows the inputs into `Y_j` and, in
    C, those keeping it in the inner fixed point."""
    win: set[State] = set()
    level: dict[State, int] = {}
    allowed: dict[State, set[State]] = {}
    basins: list[set[State]] = []
    while True:
        down = _pairs(sys, win)
        exits = {s for s, _ in down}
        z = (stay | exits) & set(sys.state_cells)
        while True:
            nz = z & ((stay & {s for s, _ in _pairs(sys, z)}) | exits)
            if nz == z:
                break
            z = nz
        new = win | z
        if new == win:
            break
        keep = _pairs(sys, z)
        for s in new - win:
            level[s] = len(basins)
            allowed[s] = {u for (s2, u) in down if s2 == s}
            if s in stay:
                allowed[s] |= {u for (s2, u) in keep if s2 == s}
        basins.append(new)
        win = new
    return Solution(win, level, allowed, basins)
