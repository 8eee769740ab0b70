"""Forward reachability of a closed loop: an abstraction under a controller's input rule.

For component interfaces `F_1 ... F_m` over `(x, u) -> x+` (no two share an output), a rule
`R(x, u)` (the state-input pairs the closed loop may take) and a set `X_0(x)`,

    X_{k+1} = (E x u. X_k & R & F_1 & ... & F_m)[x+ := x]

is the set of cells the loop may occupy after k+1 steps: every true trajectory that starts in
`X_0` and picks its inputs from `R` stays in `X_k` at step k, since each `F_j` over-approximates
its outputs. Inputs that block in some `F_j` are never taken by a controller (its allowed pairs
are non-blocking), so they contribute nothing.

`least_cost_rule` turns a controller into the rule a policy flies when it takes the cheapest
allowed input: `R(x, u) = allowed(x, u) & cost(u) = min {cost(v) : allowed(x, v)}` (ties keep
every cheapest input, so any tie-break the policy uses stays inside `R`). `cell_box` bounds a
set of cells by the closed box of their union, variable by variable.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from redax.core.bdd import Manager, Node, bit_name
from redax.core.dense import grid_table
from redax.core.interface import NEXT, Interface
from redax.core.spaces import Space
from redax.errors import SynthesisError
from redax.synthesis.controller import MemorylessController

Box = dict[str, tuple[float, float]]


def least_cost_rule(controller: MemorylessController,
                    cost: Callable[[Mapping[str, float]], float]) -> Node:
    """BDD over (x, u) of the allowed pairs whose input has the least cost among the state's
    allowed inputs (all tied cheapest inputs are kept)."""
    mgr = controller.mgr
    inputs, sets = controller.inputs(), controller.input_sets()
    cubes = controller.input_cubes()
    by_cost: dict[float, list[int]] = {}
    for j, u in enumerate(inputs):
        by_cost.setdefault(float(cost(u)), []).append(j)
    rule, left = mgr.false, controller.winning
    for c in sorted(by_cost):
        here = mgr.false
        for j in by_cost[c]:
            states = sets[j] & left
            rule |= states & cubes[j]
            here |= states
        left &= ~here
    return rule


def forward_reach(components: Sequence[Interface], rule: Node, start: Node, steps: int,
                  states: Sequence[str]) -> list[Node]:
    """`[X_0, ..., X_steps]` of the closed loop (module docstring); `states` names the state
    variables x whose next copies `x_next` the components output."""
    if not components:
        raise SynthesisError("forward reachability needs at least one component interface")
    mgr = components[0].mgr
    outs = {o for f in components for o in f.outputs}
    missing = [x for x in states if x + NEXT not in outs]
    if missing:
        raise SynthesisError(f"no component outputs the next value of {missing}")
    rel = mgr.true
    for f in components:
        rel &= f.pred
    current = sorted({b for f in components for b in f.input_bits}
                     | set(mgr.support(rule)) | set(mgr.support(start)))
    back = {bit_name(x + NEXT, k): bit_name(x, k) for x in states
            for k in range(mgr.declared_bits(x + NEXT))}
    sets = [start]
    for _ in range(int(steps)):
        nxt = mgr.and_exists(sets[-1] & rule, rel, current)
        sets.append(mgr.let(back, nxt))
    return sets


def cell_box(mgr: Manager, spaces: Mapping[str, Space], bits: Mapping[str, int], node: Node
             ) -> Box | None:
    """The closed box `[min lo, max hi]` per variable of the cells in `node` (None: empty)."""
    node &= Interface.sink(mgr, spaces, None, dict(bits)).pred  # valid codes only
    if node == mgr.false:
        return None
    box: Box = {}
    names = list(spaces)
    for x in names:
        others = mgr.bits_of([y for y in names if y != x])
        proj = mgr.exist(others, node)
        cells = np.flatnonzero(grid_table(mgr, proj, [(x, spaces[x], bits[x])]))
        lo, hi = spaces[x].cell_bounds(cells[[0, -1]], bits[x])
        box[x] = (float(lo[0]), float(hi[1]))
    return box
