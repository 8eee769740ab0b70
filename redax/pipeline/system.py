"""Your own system in a few lines: declare states, controls, dynamics and an objective, get a
controller.

    states    State(name, lb, ub, bits=n)        2^n equal cells of [lb, ub] (dynamic precision)
              State(name, lb, ub, eta=e)         SCOTS grid: cells centred on multiples of e
              periodic=True                       a circle [lb, ub)
    controls  Control(name, values)              a finite set; Control.grid(name, lb, ub, num)
    dynamics  ODE(f, tau, L=..., disturbance=w)  x' = f(x, u) + d, |d| <= w: growth bound
              Enclosure(fn)                      fn(X: Interval, u) -> Interval of one step
              BlackBox(simulator)                a batched simulator, empirical boxes
    objective Reach(target, avoid=[...]),  Safety(safe),  ReachAndStay(box)

`f`, `fn` and simulators see states as (N, d) arrays in the declared order and controls as
(N, m) arrays of the declared values. `components` splits the dynamics into interfaces that each
compute some states from the variables they `reads` (the rest range over their whole domain).
`synthesize_controller` samples every component (every cell, by default), merges the samples by
shared refinement, runs the game with the decomposed predecessor and returns a `Solution`: the
problem, the interfaces, the game result and a memoryless controller. `ReachAndStay(B)` first
solves the safety game in B (the invariant set Z of B), then the reach game with target Z; the
controller keeps the safety inputs inside Z and the reach inputs outside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeAlias, TypedDict, Unpack

import numpy as np

from redax.abstraction.build import InterfaceSpec, Sampler, Signature, System
from redax.abstraction.grids import grid_cover
from redax.abstraction.overapprox import (
    Disturbance,
    Empirical,
    GrowthBound,
    OverApproximator,
    SoundBox,
)
from redax.abstraction.parallel import ExecutorChoice
from redax.abstraction.samplers import Exhaustive
from redax.core.bdd import Manager
from redax.core.interface import Interface
from redax.core.interval import Interval
from redax.core.spaces import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, Space
from redax.core.timing import timed
from redax.errors import SpaceError, SynthesisError, UnknownVariableError
from redax.pipeline.diagnosis import why_empty
from redax.pipeline.problem import NEXT, Problem, declare_by_sharing
from redax.pipeline.stages import abstract_problem, predecessor, synthesize
from redax.synthesis.controller import MemorylessController, with_stay
from redax.synthesis.games import GameResult, ReachGame, SafetyGame

Box = Mapping[str, tuple[float, float]]


@dataclass(frozen=True)
class State:
    """A state variable on `[lb, ub]`: `bits` (2^bits equal cells) or `eta` (cells centred on
    the SCOTS grid points, see `redax.abstraction.grids`; `strict=False` accepts a rounded grid)."""

    name: str
    lb: float
    ub: float
    bits: int | None = None
    eta: float | None = None
    periodic: bool = False
    strict: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lb) and math.isfinite(self.ub)) or not self.lb < self.ub:
            raise SpaceError(f"state {self.name!r} needs finite bounds lb < ub, got "
                             f"[{self.lb}, {self.ub}]")
        if (self.bits is None) == (self.eta is None):
            raise SpaceError(f"state {self.name!r}: give exactly one of bits and eta")
        if self.bits is not None and (int(self.bits) != self.bits or not 0 < self.bits <= 62):
            raise SpaceError(f"state {self.name!r}: bits must be a whole number in 1..62, "
                             f"got {self.bits}")

    def cover(self) -> tuple[DynamicCover | FixedCover, int]:
        """The state's space and precision."""
        if self.eta is not None:
            space = grid_cover(self.lb, self.ub, self.eta, self.periodic, self.name, self.strict)
            return space, space.num_bits
        assert self.bits is not None  # exactly one of bits and eta (checked at construction)
        return DynamicCover(float(self.lb), float(self.ub), self.periodic), int(self.bits)


@dataclass(frozen=True)
class Control:
    """A control variable taking the finite set of `values` (evenly spaced ones live on an
    `EmbeddedGrid`, others on a `DiscreteSet` of their indices that carries the values, so a
    controller hands back the values themselves)."""

    name: str
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        vals = tuple(float(v) for v in np.atleast_1d(np.asarray(self.values, dtype=float)))
        object.__setattr__(self, "values", tuple(sorted(vals)))
        if not vals:
            raise SpaceError(f"control {self.name!r} has an empty set of values")
        if not all(math.isfinite(v) for v in vals) or len(set(vals)) != len(vals):
            raise SpaceError(f"control {self.name!r} needs distinct finite values, got "
                             f"{list(vals)}")

    @staticmethod
    def grid(name: str, lb: float, ub: float, num: int) -> Control:
        """`num` evenly spaced values of `[lb, ub]` (a quantized box of controls)."""
        if int(num) != num or num < 1 or (num > 1 and not lb < ub):
            raise SpaceError(f"control {name!r}: a grid needs num >= 1 and lb < ub, got "
                             f"[{lb}, {ub}] with num = {num}")
        return Control(name, tuple(np.linspace(lb, ub, int(num))))

    def space(self) -> EmbeddedGrid | DiscreteSet:
        v = np.array(self.values)
        even = len(v) == 1 or np.allclose(np.diff(v), (v[-1] - v[0]) / (len(v) - 1),
                                          rtol=1e-12, atol=0.0)
        if even:
            return EmbeddedGrid(len(v), float(v[0]), float(v[-1]))
        return DiscreteSet(len(v), self.values)

    def value(self, points: np.ndarray | float) -> np.ndarray:
        """The declared values of points of `space()` (grid points or indices)."""
        return np.asarray(self.values)[self.space().index(points, name=self.name)]

    def value_of_input(self, inputs: np.ndarray | float) -> np.ndarray:
        """The declared values of a controller's inputs of this control: its grid points (as
        `value`) or, for uneven values, the values themselves (checked to be declared)."""
        space = self.space()
        if isinstance(space, DiscreteSet):
            return np.asarray(self.values)[space.index_of_value(inputs, self.name)]
        return self.value(inputs)


@dataclass(frozen=True)
class Component:
    """One interface of a decomposed system: it computes the next value of `outputs` from the
    variables (states and controls) it `reads`; a read `(x, k)` sees state x at its first k
    bits only (the union of its finer cells below each prefix); `name` defaults to
    `F_<outputs>`."""

    outputs: tuple[str, ...]
    reads: tuple[str | tuple[str, int], ...]
    name: str | None = None

    def label(self) -> str:
        return self.name or "F_" + "_".join(self.outputs)

    def read_bits(self) -> dict[str, int | None]:
        """Each variable read, with the bits it is read at (None: all of them)."""
        pairs = ((r, None) if isinstance(r, str) else (r[0], int(r[1])) for r in self.reads)
        return dict(pairs)


@dataclass
class ODE:
    """`x' = f(x, u) + d`, `|d| <= disturbance`, sampled every `tau`, over-approximated by the
    growth bound `r' = L(u) r + w` (or `radius(r, u)`); `measurement`: the error of the states
    the controller sees (see `redax.abstraction.overapprox.GrowthBound`)."""

    f: Callable[[np.ndarray, np.ndarray], np.ndarray]
    tau: float
    L: Callable[[np.ndarray], np.ndarray] | np.ndarray | None = None
    disturbance: Disturbance = 0.0
    measurement: float | np.ndarray = 0.0
    radius: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    substeps: int = 4

    def overapprox(self) -> GrowthBound:
        return GrowthBound(self.f, self.L, self.tau, self.substeps, disturbance=self.disturbance,
                           measurement=self.measurement, radius=self.radius)


@dataclass
class Enclosure:
    """An interval function `fn(X: Interval (N, d), u: (N, m)) -> Interval (N, d)` enclosing
    one sampling step (sound when `fn` is)."""

    fn: Callable[[Interval, np.ndarray], Interval]
    measurement: float | np.ndarray = 0.0
    sound: bool = True

    def overapprox(self) -> SoundBox:
        return SoundBox(self.fn, self.sound, self.measurement)


@dataclass
class BlackBox:
    """A batched simulator (`step(states, controls, steps)`, with `state_names`,
    `control_names`, `state_bounds`, `control_bounds`, `periodic`), sampled empirically
    (`Empirical(k=4, axes=2)` unless another over-approximator is given)."""

    simulator: System
    method: OverApproximator | None = None

    def overapprox(self) -> OverApproximator:
        return self.method if self.method is not None else Empirical(k=4, axes=2)


@dataclass(frozen=True)
class Reach:
    """Reach the cells inside `target`, never meeting an `avoid` box, inside `safe` (if given)."""

    target: Box
    avoid: Sequence[Box] = ()
    safe: Box | None = None


@dataclass(frozen=True)
class Safety:
    """Stay in the cells inside `safe` forever."""

    safe: Box


@dataclass(frozen=True)
class ReachAndStay:
    """Reach the cells inside `box`, then stay there forever."""

    box: Box


Dynamics: TypeAlias = "ODE | Enclosure | BlackBox"
"""How the states move: a growth bound, an interval enclosure or a black-box simulator."""

Objective: TypeAlias = "Reach | Safety | ReachAndStay"
"""What the controller achieves."""


class ProblemOptions(TypedDict, total=False):
    """More `Problem` fields, passed through by `build_problem` (see `Problem`)."""

    action_of: Callable[[Mapping[str, float]], np.ndarray]
    env_id: str
    env_kwargs: dict[str, Any]
    idle: dict[str, float]
    cost: Callable[[Mapping[str, float]], float] | None
    reached_info: str | None


class BuildOptions(ProblemOptions, total=False):
    """The keyword options of `build_problem` that `synthesize_controller` passes on."""

    name: str
    mgr: Manager | None
    order: Sequence[str] | None
    to_system: Callable[[np.ndarray], np.ndarray] | None


@dataclass
class Solution:
    """What `synthesize_controller` returns: the problem, the component interfaces, the game
    result (the reach game for `ReachAndStay`, whose `stay` is the safety game), the controller,
    whether the abstraction is `sound`, and wall and CPU seconds per stage."""

    problem: Problem
    interfaces: dict[str, Interface]
    game: GameResult
    controller: MemorylessController | None
    sound: bool
    seconds: dict[str, float] = field(default_factory=dict)
    stay: GameResult | None = None

    def why_empty(self) -> str | None:
        """Where an empty winning set came from (`redax.pipeline.diagnosis.why_empty`): the
        game step it shrank to nothing, and the components that block; None if not empty."""
        return why_empty(self.game, self.interfaces, self.problem.controls)


def _declared(states: Sequence[State], controls: Sequence[Control]) -> None:
    names = [s.name for s in states] + [c.name for c in controls]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SpaceError(f"variables {dup} are declared twice")
    if not states:
        raise SpaceError("declare at least one state")


def _components(states: Sequence[State], controls: Sequence[Control],
                components: Sequence[Component] | None) -> list[Component]:
    snames = [s.name for s in states]
    known = set(snames) | {c.name for c in controls}
    if components is None:
        return [Component(tuple(snames), (*snames, *(c.name for c in controls)), "F")]
    outs = [x for c in components for x in c.outputs]
    for c in components:
        bad = sorted((set(c.read_bits()) | set(c.outputs)) - known)
        if bad:
            raise UnknownVariableError(f"component {c.label()} names {bad}, which are not "
                                       f"declared (states {snames}, controls "
                                       f"{[u.name for u in controls]})")
        if set(c.outputs) - set(snames):
            raise UnknownVariableError(f"component {c.label()} outputs controls "
                                       f"{sorted(set(c.outputs) - set(snames))}")
    if sorted(outs) != sorted(snames):
        raise SynthesisError(f"the components must output every state exactly once; they "
                             f"output {outs} for the states {snames}")
    return list(components)


def signature(states: Sequence[State], controls: Sequence[Control]) -> Signature:
    """The system the declarations describe (for dynamics that never simulate)."""
    covers = [s.cover()[0] for s in states]
    return Signature(tuple(s.name for s in states), tuple(c.name for c in controls),
                     np.array([(c.lb, c.ub) for c in covers], dtype=float),
                     np.array([(min(c.values), max(c.values)) for c in controls],
                              dtype=float).reshape(-1, 2),
                     tuple(bool(s.periodic) for s in states))


def _to_controls(controls: Sequence[Control], order: Sequence[str],
                 to_system: Callable[[np.ndarray], np.ndarray] | None = None
                 ) -> Callable[[Mapping[str, np.ndarray]], np.ndarray]:
    by_name = {c.name: c for c in controls}
    missing = [u for u in order if u not in by_name]
    if missing:
        raise UnknownVariableError(f"the system has controls {missing} that are not declared "
                                   f"({list(by_name)})")

    def to_controls(values: Mapping[str, np.ndarray]) -> np.ndarray:
        declared = np.stack([by_name[u].value(values[u]) for u in order], axis=1)
        return declared if to_system is None else np.asarray(to_system(declared))

    return to_controls


def _action_of(controls: Sequence[Control]) -> Callable[[Mapping[str, float]], np.ndarray]:
    def action_of(c: Mapping[str, float]) -> np.ndarray:
        return np.array([float(u.value_of_input(np.array([c[u.name]]))[0]) for u in controls])

    return action_of


def build_problem(states: Sequence[State], controls: Sequence[Control], objective: Objective, *,
                  components: Sequence[Component] | None = None, period: int = 1,
                  control_order: Sequence[str] | None = None, name: str = "system",
                  mgr: Manager | None = None, order: Sequence[str] | None = None,
                  to_system: Callable[[np.ndarray], np.ndarray] | None = None,
                  hold_frames: bool = True, **problem: Unpack[ProblemOptions]) -> Problem:
    """The `Problem` of the declarations: one `InterfaceSpec` per component (reading its
    `reads`, the other controls hidden over all their values), the variables declared most
    shared first (`declare_by_sharing`, or `order`), the objective's boxes. With a `period`
    above 1, a `Safety` box must hold on every frame of a held input, not only at its end:
    each spec's `hold_within` bounds its outputs by it (unless `hold_frames` is False, which
    checks the end frame alone). A `Reach`'s `safe` box is checked at the ends of steps: a
    frame may leave it where the step reaches the target (a lander touching down), which a
    box per component cannot tell apart; give `hold_within` in the specs for more. `control_order`:
    the simulator's control names (default: the declared ones); `to_system`: the simulator's
    controls `(N, m')` of the declared values `(N, m)` in that order, for a simulator that takes
    other controls (default: the values themselves); `problem`: more `Problem` fields
    (`env_id`, `idle`, `action_of`, ...)."""
    _declared(states, controls)
    comps = _components(states, controls, components)
    covers = {s.name: s.cover() for s in states}
    cspaces = {c.name: c.space() for c in controls}
    to_controls = _to_controls(controls, list(control_order or [c.name for c in controls]),
                               to_system)
    target, avoid, safe = _boxes(objective)
    held = objective.safe if isinstance(objective, Safety) else None
    hold = dict(held) if held is not None and period > 1 and hold_frames else {}
    specs = {}
    for comp in comps:
        reads = comp.read_bits()
        specs[comp.label()] = InterfaceSpec(
            inputs={**{x: _read(covers[x], k, comp, x) for x, k in reads.items() if x in covers},
                    **{u: cspaces[u] for u in reads if u in cspaces}},
            outputs={x + NEXT: covers[x] for x in comp.outputs},
            hidden_controls={u: tuple(np.asarray(sp.points).tolist())
                             for u, sp in cspaces.items() if u not in reads},
            to_controls=to_controls, period=period,
            hold_within={x: hold[x] for x in comp.outputs if x in hold})
    mgr = Manager() if mgr is None else mgr
    declare_by_sharing(mgr, list(specs.values()), order)
    options: ProblemOptions = {"action_of": _action_of(controls), **problem}
    return Problem(name=name, mgr=mgr, states={x: c[0] for x, c in covers.items()},
                   controls=dict(cspaces), bits={x: c[1] for x, c in covers.items()}, specs=specs,
                   target_box=dict(target), avoid_boxes=[dict(b) for b in avoid],
                   safe_box=None if safe is None else dict(safe), period=period, **options)


def _read(cover: tuple[Space, int], bits: int | None, comp: Component, x: str
          ) -> tuple[Space, int]:
    """A state's cover and the bits a component reads it at (at most its own)."""
    space, own = cover
    if bits is None:
        return cover
    if not 1 <= bits <= own or not isinstance(space, DynamicCover):
        raise SpaceError(f"component {comp.label()} reads {x} at {bits} bits; a read may take "
                         f"1..{own} bits of a state declared by bits (not eta)")
    return space, bits


def _boxes(objective: Objective) -> tuple[Box, Sequence[Box], Box | None]:
    if isinstance(objective, Reach):
        return objective.target, objective.avoid, objective.safe
    if isinstance(objective, Safety):
        return objective.safe, (), None
    if isinstance(objective, ReachAndStay):
        return objective.box, (), None
    raise SynthesisError(f"unknown objective {objective!r}: use Reach, Safety or ReachAndStay")


def synthesize_controller(states: Sequence[State], controls: Sequence[Control],
                          dynamics: Dynamics, objective: Objective, *,
                          components: Sequence[Component] | None = None, period: int = 1,
                          sampler: Sampler | None = None, executor: ExecutorChoice = "auto",
                          mode: str = "decomposed", steps: int | None = None,
                          progress: bool = True, seed: int = 0,
                          **problem: Unpack[BuildOptions]) -> Solution:
    """Abstract `dynamics` over the declared grid, solve `objective`, return a `Solution`.

    `period`: simulator steps per controller step (zero-order hold); `sampler`: which input
    boxes are sampled (default `Exhaustive()`, every cell); `executor`: where sampling runs
    (`redax.abstraction.parallel`); `mode`: the predecessor (`decomposed`, `monolithic`,
    `coarsening`); `steps`: a cap on game iterations; `problem`: see `build_problem`.
    """
    system = getattr(dynamics, "simulator", None)
    order = list(system.control_names) if system is not None else None
    prob = build_problem(states, controls, objective, components=components, period=period,
                         control_order=order, **problem)
    seconds: dict[str, float] = {}
    overapprox = dynamics.overapprox()
    comps = timed(seconds, "abstraction", lambda: abstract_problem(
        prob, system if system is not None else signature(states, controls),
        sampler or Exhaustive(), overapprox, executor=executor, seed=seed, progress=progress))
    stay = None
    controller: MemorylessController | None
    if isinstance(objective, ReachAndStay):
        game, stay, controller = timed(seconds, "synthesis", lambda: reach_and_stay(
            prob, comps, objective.box, mode=mode, steps=steps, progress=progress))
    elif isinstance(objective, Safety):
        game = timed(seconds, "synthesis", lambda: SafetyGame(
            predecessor(prob, comps, mode), _inside(prob, objective.safe)).run(
                steps=steps, progress=progress))
        controller = game.controller
    else:
        game = timed(seconds, "synthesis", lambda: synthesize(
            prob, comps, mode=mode, steps=steps, progress=progress))
        controller = game.controller
    sound = bool(overapprox.sound) and game.sound and (stay is None or stay.sound)
    if "action_of" in problem and controller is not None:  # its policy acts through the map
        controller.action_of = prob.action_of
    return Solution(prob, comps, game, controller, sound, seconds, stay)


def _inside(problem: Problem, box: Box) -> Interface:
    return Interface.box_sink(problem.mgr, problem.states, dict(box), problem.bits, inner=True)


def reach_and_stay(problem: Problem, components: Mapping[str, Interface], box: Box, *,
                   mode: str = "decomposed", steps: int | None = None, progress: bool = False
                   ) -> tuple[GameResult, GameResult, MemorylessController]:
    """The safety game in `box` (its invariant set Z), then the reach game with target Z;
    returns both results and the controller allowing the safety inputs on Z and the reach
    inputs elsewhere (level 0 is Z)."""
    pre = predecessor(problem, components, mode)
    stay = SafetyGame(pre, _inside(problem, box)).run(progress=progress)
    if stay.winning.count() == 0:
        raise SynthesisError(f"no cell inside {dict(box)} can stay there: the invariant set is "
                             "empty (a finer grid or more controls may help)")
    reach = ReachGame(pre, stay.winning).run(steps=steps, progress=progress)
    if reach.controller is None or stay.controller is None:  # the games ran out of BDD memory
        raise SynthesisError("no controller: "
                             f"{reach.reason or stay.reason or 'the games made none'}")
    return reach, stay, with_stay(reach.controller, stay.controller)
