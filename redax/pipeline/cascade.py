"""The inner loop of a cascade: tracking a few references, with bounded switches and envelopes.

A fast subsystem with states `y` and inputs `s` (autonomous under `s`) is given references
`r_1 ... r_m`, each with a tube `T_r` (a box over y), and optionally an initial box `Y_0`
(covered by the cells whose closed boxes meet it, so that every point of it is a start).

- Stay at r: the safety game in `T_r`; its winning set is the invariant `Inv_r`.
- Switch from r to r' (and from `Y_0` to r'): the reach-avoid game with target `Inv_r'`
  inside the switch region (the hull of the two boxes, widened by `slack`, within `limits`).
  Its controller is combined with the stay controller of r' (the safety inputs on `Inv_r'`,
  the reach inputs elsewhere), so it is the one input rule for the whole outer step.
- Envelopes: forward reachability (`redax.synthesis.reachability`) from `Inv_r` (or `Y_0`) under the
  least-cost rule of that controller gives the cells `X_0 ... X_N` of every frame of an outer
  step of N frames, and their boxes. The switch time is the first k with `X_k ⊆ Inv_r'`.

A switch between references must finish within N frames (`SynthesisError` naming it
otherwise); a switch from `Y_0` that does not is not offered to the outer loop. Soundness is
assume-guarantee: with respect to the inner abstraction, a policy that starts an outer step in
`Inv_r` (or `Y_0`) and flies the least-cost rule of the step's controller stays in the step's
envelopes frame by frame, and ends it in `Inv_r'`. The outer loop may assume exactly that.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from redax.core.bdd import Node
from redax.core.interface import Interface
from redax.errors import SynthesisError
from redax.pipeline.problem import Problem
from redax.pipeline.stages import predecessor
from redax.synthesis.controller import MemorylessController, with_stay
from redax.synthesis.games import GameResult, ReachAvoidGame, SafetyGame
from redax.synthesis.reachability import Box, cell_box, forward_reach, least_cost_rule

INIT = "init"
"""The name of the initial box's pseudo-reference (where a cascade starts)."""


@dataclass(frozen=True)
class Step:
    """One kind of outer step: from reference `source` (or INIT) to `target` (equal: a stay).

    `controller` is flown for the step's N frames under its least-cost `rule`; `boxes[k]` bounds
    the fast state at frame k (k = 0..N), `inputs[k]` the inputs the rule may take there
    (`{s: (min, max)}`), and `frames` is the switch time (0 for a stay)."""

    source: str
    target: str
    controller: MemorylessController
    rule: Node
    boxes: list[Box]
    inputs: list[Box]
    frames: int


@dataclass
class InnerLoop:
    """The references, their invariants, and every step the outer loop may command."""

    references: dict[str, Box]
    invariants: dict[str, Node]
    steps: dict[tuple[str, str], Step]
    period: int
    initial: Box | None = None
    """The box of the cells meeting the initial box (None without one): where INIT starts."""
    seconds: dict[str, float] = field(default_factory=dict)

    def allowed(self, source: str) -> list[str]:
        """The references the outer loop may command from `source`."""
        return [t for (s, t) in self.steps if s == source]


def switch_region(a: Box, b: Box, slack: Mapping[str, float], limits: Box) -> Box:
    """The hull of boxes a and b, widened by `slack` per state and cut to `limits`."""
    out = {}
    for x in a:
        lo = min(a[x][0], b[x][0]) - slack.get(x, 0.0)
        hi = max(a[x][1], b[x][1]) + slack.get(x, 0.0)
        if x in limits:
            lo, hi = max(lo, limits[x][0]), min(hi, limits[x][1])
        out[x] = (lo, hi)
    return out


def _controller(game: GameResult) -> MemorylessController:
    """The game's controller (`SynthesisError` when it made none: the BDD memory cap)."""
    if game.controller is None:
        raise SynthesisError(f"no controller: {game.reason or 'the game made none'}")
    return game.controller


def inner_loop(problem: Problem, components: Mapping[str, Interface],
               references: Mapping[str, Box], period: int, *,
               cost: Callable[[Mapping[str, float]], float],
               initial: Box | None = None, slack: Mapping[str, float] | None = None,
               limits: Box | None = None, progress: bool = False) -> InnerLoop:
    """Synthesize the inner loop of a cascade (module docstring) for outer steps of `period`
    frames of `problem` (whose own period is one inner frame)."""
    if not references:
        raise SynthesisError("an inner loop needs at least one reference")
    if INIT in references:
        raise SynthesisError(f"{INIT!r} names the initial box; give the references other names")
    slack, limits = dict(slack or {}), dict(limits or {})
    pre = predecessor(problem, components, "decomposed")
    comps = list(components.values())
    states = list(problem.states)

    def inside(box: Box) -> Interface:
        return Interface.box_sink(problem.mgr, problem.states, box, problem.bits, inner=True)

    def meeting(box: Box) -> Node:
        """The cells whose closed box meets `box`: every point of it lies in one of them."""
        return Interface.box_sink(problem.mgr, problem.states, box, problem.bits,
                                  closed=True).pred

    stays: dict[str, MemorylessController] = {}
    invariants: dict[str, Node] = {}
    for name, tube in references.items():
        game = SafetyGame(pre, inside(tube)).run(progress=progress)
        if game.winning.count() == 0:
            raise SynthesisError(f"the tube of reference {name!r} ({tube}) has no invariant: no "
                                 "cell of it can be kept inside (widen the tube or refine the "
                                 "grid)")
        stays[name], invariants[name] = _controller(game), game.winning.pred

    def flown(source: str, start: Node, target: str, ctrl: MemorylessController) -> Step:
        rule = least_cost_rule(ctrl, cost)
        sets = forward_reach(comps, rule, start, period, states)
        boxes, inputs = [], []
        for k, xs in enumerate(sets):
            box = cell_box(problem.mgr, problem.states, problem.bits, xs)
            if box is None:
                raise SynthesisError(f"the step {source} -> {target} reaches no cell at frame {k}")
            boxes.append(box)
            inputs.append(_input_box(ctrl, rule & xs))
        inv = invariants[target]
        frames = next((k for k, xs in enumerate(sets) if (xs & ~inv) == problem.mgr.false),
                      period + 1)
        return Step(source, target, ctrl, rule, boxes, inputs, frames)

    steps: dict[tuple[str, str], Step] = {}
    sources = dict(references) if initial is None else {**references, INIT: initial}
    for source, sbox in sources.items():
        start = invariants[source] if source in invariants else meeting(sbox)
        for target, tbox in references.items():
            if source == target:
                steps[source, target] = flown(source, start, target, stays[target])
                continue
            region = inside(switch_region(sbox, tbox, slack, limits))
            game = ReachAvoidGame(pre, Interface.sink(problem.mgr, problem.states,
                                                      invariants[target], problem.bits),
                                  region).run(progress=progress)
            ctrl = with_stay(_controller(game), stays[target])
            won = game.winning.pred
            if (start & ~won) != problem.mgr.false:
                if source == INIT:
                    continue
                raise SynthesisError(f"the switch {source} -> {target} cannot start from every "
                                     f"cell of {source}'s invariant (widen the slack or the "
                                     "limits, or bring the references closer)")
            step = flown(source, start, target, ctrl)
            if step.frames > period:
                if source == INIT:
                    continue
                raise SynthesisError(
                    f"the switch {source} -> {target} takes more than the outer period of "
                    f"{period} frames (measured by forward reachability under the policy's "
                    "input rule): lengthen the period or bring the references closer")
            steps[source, target] = step
    if initial is not None and not any(s == INIT for s, _ in steps):
        raise SynthesisError(f"no reference can be reached from the initial box {initial} within "
                             f"{period} frames")
    start_box = None if initial is None else cell_box(problem.mgr, problem.states, problem.bits,
                                                       meeting(initial))
    return InnerLoop(dict(references), invariants, steps, period, start_box)


def _input_box(ctrl: MemorylessController, pairs: Node) -> Box:
    """Per control, the range of the values that some pair of `pairs` takes."""
    mgr = ctrl.mgr
    used = mgr.exist(ctrl.state_bits, pairs)
    taken = [u for u, c in zip(ctrl.inputs(), ctrl.input_cubes(), strict=True)
             if (used & c) != mgr.false]
    if not taken:
        return {}
    return {u: (min(float(t[u]) for t in taken), max(float(t[u]) for t in taken))
            for u in ctrl.controls}
