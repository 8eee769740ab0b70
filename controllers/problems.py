"""Ready-made synthesis problems: the paper's Dubins vehicle and lunar lander, end to end.

A `Problem` holds what turns a simulator into a controller: the state and control variables, the
interface specs of the decomposed dynamics, the target (and safe) sets, the period of one
controller step in simulator steps, and the map between the environment's observation / action
layout and the controller's variables. `abstract` samples the simulator into the component
interfaces and `synthesize` runs the game with the chosen predecessor:

    monolithic:  cpre = ihide(u, ohide(x+, comp(comp(F_1, ..., F_n), Z)))
    decomposed:  the same, composing Z with one F_k at a time (never building comp(F_1..F_n))
    coarsening:  decomposed, with greedy quantization of Z above a BDD node budget

Nothing here imports the environments; the simulator and, for the lander, the map from the
paper's engine powers to env actions are passed in.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redax import Interface, Manager, compose
from redax.abstraction import InterfaceSpec, abstract
from redax.errors import SynthesisError
from redax.examples import dubins_box, dubins_specs
from redax.games import GameResult, ReachAvoidGame, ReachGame
from redax.overapprox import Empirical, SoundBox
from redax.predecessors import ControlPre, DecompCPre, Predecessor
from redax.spaces import DiscreteSet, DynamicCover, EmbeddedGrid, Space

NEXT = "_next"


@dataclass
class Problem:
    """A reach (or reach-avoid) problem over decomposed dynamics.

    `states` / `controls`: variable -> space, in the environment's observation / the
    controller's control order; `bits`: the precision of each state in the controller's grid;
    `specs`: one interface spec per component; `target_box` / `avoid_boxes`: boxes over states
    (missing states are free); `period`: simulator (environment) steps per controller step;
    `action_of`: controller control values `{u: value}` -> environment action; `env_id`,
    `env_kwargs`: how to make the environment the controller is for.
    """

    name: str
    mgr: Manager
    states: dict[str, Space]
    controls: dict[str, Space]
    bits: dict[str, int]
    specs: dict[str, InterfaceSpec]
    target_box: dict[str, tuple[float, float]]
    action_of: Callable[[Mapping[str, float]], np.ndarray]
    avoid_boxes: list[dict[str, tuple[float, float]]] = field(default_factory=list)
    period: int = 1
    env_id: str = ""
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def state_pairs(self) -> list[tuple[str, str]]:
        return [(x, x + NEXT) for x in self.states]

    @property
    def states_total(self) -> int:
        """Number of cells of the controller's state grid."""
        return int(np.prod([s.ncells(self.bits[x]) for x, s in self.states.items()]))

    def target(self) -> Interface:
        """The cells inside the target box (an under-approximation: reaching one is success)."""
        return Interface.box_sink(self.mgr, self.states, self.target_box, self.bits, inner=True)

    def safe(self) -> Interface | None:
        """The cells meeting no avoid box (None when there is nothing to avoid)."""
        if not self.avoid_boxes:
            return None
        mgr = self.mgr
        bad = mgr.false
        for box in self.avoid_boxes:
            bad |= Interface.box_pred(mgr, self.states, box, self.bits, clip=True)
        full = Interface.sink(mgr, self.states, mgr.true, self.bits)
        return Interface.sink(mgr, self.states, full.valid() & ~bad, self.bits)


def declare_by_sharing(mgr: Manager, specs: Sequence[InterfaceSpec]) -> list[str]:
    """Declare the bits of all variables of `specs`, most shared first.

    A variable read by many components (the Dubins heading, the lander's side engine) couples
    them: putting it at the top of the order keeps the intermediate sinks of the decomposed
    predecessor small (13x faster on the Dubins reach game than heading-last). Each state is
    interleaved with its next-state copy, most significant bit first. Returns the order of names.
    """
    reads: dict[str, int] = {}
    spaces: dict[str, tuple[Space, int]] = {}
    for spec in specs:
        for a in (*spec.axes("inputs"), *spec.axes("outputs")):
            spaces[a.name] = (a.space, max(a.bits, spaces.get(a.name, (a.space, 0))[1]))
        for a in spec.axes("inputs"):
            reads[a.name] = reads.get(a.name, 0) + 1
        for h in spec.hidden_controls:
            reads[h] = reads.get(h, 0) + 1
    names = sorted((n for n in spaces if not n.endswith(NEXT)), key=lambda n: -reads.get(n, 0))
    for n in names:
        group = [n] + ([n + NEXT] if n + NEXT in spaces else [])
        for g in group:
            mgr.register(g, spaces[g][0])
        if all(mgr.declared_bits(g) == 0 for g in group):
            mgr.declare(*group, bits=max(spaces[g][1] for g in group))
    return names


# ------------------------------------------------------------------------------- Dubins
def dubins_problem(bits: int = 7, obstacles: Sequence[Sequence[Sequence[float]]] = (),
                   target: Sequence[Sequence[float]] = ((-0.4, 0.4), (-0.4, 0.4)),
                   mgr: Manager | None = None) -> Problem:
    """The paper's Dubins vehicle: reach `target` (px, py box, any theta), avoiding the
    `obstacles` ((px, py) boxes), with `bits` bits per state; the environment is made with
    `physical_actions=True`, so an action is the control (v, omega) itself."""
    mgr = Manager() if mgr is None else mgr
    specs = dubins_specs(bits)
    declare_by_sharing(mgr, specs)
    pos = DynamicCover(-2.0, 2.0)
    ang = DynamicCover(-np.pi, np.pi, periodic=True)
    v, w = specs[0].inputs["v"], specs[2].inputs["omega"]
    avoid = [{"px": tuple(ob[0]), "py": tuple(ob[1])} for ob in obstacles]
    return Problem(
        name="dubins", mgr=mgr,
        states={"px": pos, "py": pos, "theta": ang},
        controls={"v": v, "omega": w},
        bits={"px": bits, "py": bits, "theta": bits},
        specs={"F_x": specs[0], "F_y": specs[1], "F_theta": specs[2]},
        target_box={"px": tuple(target[0]), "py": tuple(target[1])},
        avoid_boxes=avoid,
        action_of=dubins_action,
        env_id="redax/Dubins-v0",
        env_kwargs={"physical_actions": True, "target": [list(target[0]), list(target[1])],
                    "obstacles": [[list(a), list(b)] for a, b in obstacles]},
    )


def dubins_action(c: Mapping[str, float]) -> np.ndarray:
    """Dubins controls `{v, omega}` -> the action of the env made with physical actions."""
    return np.array([c["v"], c["omega"]], dtype=np.float64)


def dubins_sound() -> SoundBox:
    """The sound interval over-approximation of one Dubins step."""
    return SoundBox(dubins_box)


# ------------------------------------------------------------------------------- lander
LANDER_U1 = (0.0, 0.66, 0.83, 1.0)
LANDER_U2 = (-0.5, 0.0, 0.5)
LANDER_REGION = {"px": (-1.0, 1.0), "py": (0.0, 1.3), "vx": (-1.0, 1.0), "vy": (-1.0, 1.0),
                 "theta": (-np.pi / 5, np.pi / 5), "omega": (-0.6, 0.6)}
LANDER_TARGET = {"px": (-0.1, 0.1), "py": (0.05, 0.15), "theta": (-0.15, 0.15),
                 "vy": (-0.2, 0.3)}

LANDER_PRESETS: dict[str, dict[str, Any]] = {
    # (bits of the state in each interface), following the paper's table of heterogeneous grids
    "paper": {"px": 8, "py": 8, "v": 6, "theta": 5, "theta_pos": 3, "omega": 4},
    # Measured for LANDER_TARGET (shifted grids, lander_empirical(), 9 frames, 2 shared cores):
    # 2-4 min abstraction, 3 s synthesis; the basin grows 4.98e6 -> 7.63e6 -> 8.27e6 -> 8.32e6
    # states, then stalls (fixed point after 6 iterations); 100% of 200 closed-loop runs from it
    # reach the target. It stalls because a cell maps to ~3.7 py, ~2.5 vy, ~4 theta cells (two
    # shifted coarse grids lose the fine precision of coupled inputs), not by a bug. 5 py bits
    # leave the target's py range one cell wide (nothing is won); (6, 6, 5, 5, 3, 4) bits win one
    # ring of cells only; 7 px or vy bits or a 12-frame period cost more and stall as early;
    # 5 omega bits miss successors (the side-engine torque depends on the hidden theta).
    "small": {"px": 6, "py": 7, "v": 6, "theta": 5, "theta_pos": 3, "omega": 4},
    # The former "small" grid (seconds): enough for a large descent box such as
    # px (-.4, .4), py (.15, .6), vy (-.6, .4), not for LANDER_TARGET.
    "tiny": {"px": 5, "py": 5, "v": 4, "theta": 4, "theta_pos": 2, "omega": 3},
}


def lander_problem(to_action: Callable[[np.ndarray, np.ndarray], np.ndarray],
                   preset: str = "small", period: int = 9,
                   target: Mapping[str, tuple[float, float]] | None = None,
                   mgr: Manager | None = None) -> Problem:
    """The paper's lunar lander with its table of heterogeneous bits and a `period`-frame step.

    `to_action(u1, u2)` maps the paper's engine powers to environment actions (pass
    `envs.paper_to_action`). Controls: `u1` indexes LANDER_U1 (a `DiscreteSet(4)`), `u2` is a
    point of `EmbeddedGrid(3, -.5, .5)`.
    """
    if preset not in LANDER_PRESETS:
        raise SynthesisError(f"unknown lander preset {preset!r}; use one of {list(LANDER_PRESETS)}")
    b = LANDER_PRESETS[preset]
    mgr = Manager() if mgr is None else mgr
    sp = {n: DynamicCover(*LANDER_REGION[n]) for n in LANDER_REGION}
    u1, u2 = DiscreteSet(len(LANDER_U1)), EmbeddedGrid(3, LANDER_U2[0], LANDER_U2[-1])
    u1_values = np.asarray(LANDER_U1)

    def to_controls(c: Mapping[str, np.ndarray]) -> np.ndarray:
        return to_action(u1_values[np.asarray(c["u1"], dtype=np.int64)], np.asarray(c["u2"]))

    hidden_u1 = {"u1": tuple(range(len(LANDER_U1)))}

    def spec(inputs: dict[str, Any], out: str, bits: int, hidden: dict | None = None
             ) -> InterfaceSpec:
        return InterfaceSpec(inputs=inputs, outputs={out + NEXT: (sp[out], bits)}, period=period,
                             hidden_controls=hidden or {}, to_controls=to_controls)

    specs = {
        "F_px": spec({"px": (sp["px"], b["px"]), "vx": (sp["vx"], b["v"]),
                      "theta": (sp["theta"], b["theta_pos"]), "u1": u1, "u2": u2}, "px", b["px"]),
        "F_py": spec({"py": (sp["py"], b["py"]), "vy": (sp["vy"], b["v"]),
                      "theta": (sp["theta"], b["theta_pos"]), "u1": u1, "u2": u2}, "py", b["py"]),
        "F_vx": spec({"vx": (sp["vx"], b["v"]), "theta": (sp["theta"], b["theta"]),
                      "omega": (sp["omega"], b["omega"]), "u1": u1, "u2": u2}, "vx", b["v"]),
        "F_vy": spec({"vy": (sp["vy"], b["v"]), "theta": (sp["theta"], b["theta"]),
                      "omega": (sp["omega"], b["omega"]), "u1": u1, "u2": u2}, "vy", b["v"]),
        "F_theta": spec({"theta": (sp["theta"], b["theta"]), "omega": (sp["omega"], b["omega"]),
                         "u2": u2}, "theta", b["theta"], hidden_u1),
        "F_omega": spec({"omega": (sp["omega"], b["omega"]), "u2": u2}, "omega", b["omega"],
                        hidden_u1),
    }
    declare_by_sharing(mgr, list(specs.values()))
    bits = {"px": b["px"], "py": b["py"], "vx": b["v"], "vy": b["v"], "theta": b["theta"],
            "omega": b["omega"]}
    tgt = dict(LANDER_TARGET if target is None else target)

    return Problem(
        name="lunar_lander", mgr=mgr, states=sp, controls={"u1": u1, "u2": u2}, bits=bits,
        specs=specs, target_box=tgt, action_of=lander_action(to_action), period=period,
        env_id="redax/LunarLander-v0",
        env_kwargs={"target": [list(tgt.get(n, LANDER_REGION[n])) for n in LANDER_REGION]},
    )


def lander_action(to_action: Callable[[np.ndarray, np.ndarray], np.ndarray]
                  ) -> Callable[[Mapping[str, float]], np.ndarray]:
    """Lander controls `{u1: index into LANDER_U1, u2: power}` -> env action, via `to_action`
    (`envs.paper_to_action`)."""

    def action_of(c: Mapping[str, float]) -> np.ndarray:
        return np.asarray(to_action(LANDER_U1[int(c["u1"])], float(c["u2"])), dtype=np.float64)

    return action_of


def lander_empirical(k: int = 4, relative: float = 0.05) -> Empirical:
    """The empirical over-approximator used for the lander (corners, centre, k random points;
    the bounding box inflated by `relative` times its width)."""
    return Empirical(k=k, relative=relative)


# ------------------------------------------------------------------------------- pipeline


def abstract_problem(problem: Problem, system: Any, sampler: Any, overapprox: Any, *,
                     executor: Any = "auto", seed: int = 0, check: bool = True,
                     progress: bool = False, chunk_size: int = 4096,
                     checkpoint: Any = None) -> dict[str, Interface]:
    """Sample `system` into one interface per component spec of `problem`; `checkpoint` (a
    path or `redax.checkpoint.Checkpoint`) keeps the finished sampling tasks of all of them in
    one file, and a rerun samples only what it lacks."""
    store = None
    if checkpoint is not None:
        from redax.checkpoint import SamplingCheckpoint

        store = SamplingCheckpoint(checkpoint)
    out = {}
    for k, (name, spec) in enumerate(problem.specs.items()):
        out[name] = abstract(problem.mgr, spec, system, sampler, overapprox, executor=executor,
                             seed=seed + k, check=check, progress=progress,
                             chunk_size=chunk_size, checkpoint=store)
    return out


def predecessor(problem: Problem, components: Mapping[str, Interface],
                mode: str = "decomposed", max_nodes: int | None = None,
                memory_fraction: float | None = None) -> Predecessor:
    """The controlled predecessor: `monolithic`, `decomposed` or `coarsening` (greedy
    quantization of Z whenever it has more than `max_nodes` nodes, or, with `memory_fraction`,
    whenever CUDD uses more than that fraction of the manager's `max_memory`; the node budget is
    the predecessor's `max_nodes` attribute, which a schedule may raise between iterations)."""
    comps = list(components.values())
    pairs, control = problem.state_pairs, list(problem.controls)
    if mode == "monolithic":
        return ControlPre(compose(*comps), pairs, control)
    if mode == "decomposed":
        return DecompCPre(comps, pairs, control)
    if mode == "coarsening":
        from redax.coarsening import CoarseningPre, greedy_quantization

        budget = NodeBudget(max_nodes or 100_000, problem.mgr, memory_fraction)
        pre = CoarseningPre(DecompCPre(comps, pairs, control), greedy_quantization(),
                            max_nodes=budget.value, condition=budget.exceeded)
        pre.budget = budget
        return pre
    raise SynthesisError(f"unknown predecessor mode {mode!r}; use monolithic, decomposed or "
                         "coarsening")


class NodeBudget:
    """A node budget that a schedule can raise while a game runs; with `memory_fraction`, also
    exceeded when CUDD uses more than that fraction of `mgr.max_memory` (the memory cap)."""

    def __init__(self, value: int, mgr: Manager | None = None,
                 memory_fraction: float | None = None) -> None:
        self.value = int(value)
        self.mgr, self.memory_fraction = mgr, memory_fraction

    def exceeded(self, z: Interface) -> bool:
        if z.nodes > self.value:
            return True
        cap = getattr(self.mgr, "max_memory", None)
        return (self.memory_fraction is not None and cap is not None
                and self.mgr.memory_in_use() > self.memory_fraction * cap)


def node_schedule(start: int, stop: int, steps: int) -> list[int]:
    """Node budgets growing geometrically from `start` to `stop` over `steps` iterations, then
    staying at `stop` (the paper's lander: 10^5 up to 10^6)."""
    if steps <= 1:
        return [stop]
    ratio = (stop / start) ** (1.0 / (steps - 1))
    return [int(round(start * ratio**k)) for k in range(steps)]


def synthesize(problem: Problem, components: Mapping[str, Interface], *,
               mode: str = "decomposed", steps: int | None = None, max_nodes: int | None = None,
               budgets: Sequence[int] | None = None, progress: bool = False,
               time_budget: float | None = None,
               callback: Callable[[Any], None] | None = None, checkpoint: Any = None,
               resume: Any = None, memory_fraction: float | None = None) -> GameResult:
    """Run the reach (or, with avoid boxes, reach-avoid) game of `problem`.

    With `mode="coarsening"`, `budgets[k]` is the node budget of iteration k + 1 (the last one
    holds afterwards); otherwise the budget is `max_nodes` throughout. `checkpoint` / `resume`:
    see `redax.games` (a resumed run continues the budget schedule where it stopped);
    `memory_fraction`: see `predecessor`.
    """
    done = 0
    if resume is not None:
        from redax.checkpoint import load_game_checkpoint

        resume = load_game_checkpoint(resume, problem.mgr)
        done = len(resume.trace)
    pre = predecessor(problem, components, mode,
                      budgets[min(done, len(budgets) - 1)] if budgets else max_nodes,
                      memory_fraction)
    target, safe = problem.target(), problem.safe()
    game = ReachGame(pre, target) if safe is None else ReachAvoidGame(pre, target, safe)
    hook = callback
    if budgets and mode == "coarsening":
        plan = list(budgets)

        def hook(record: Any) -> None:
            pre.max_nodes = pre.budget.value = plan[min(record.step, len(plan) - 1)]
            if callback is not None:
                callback(record)

    return game.run(steps=steps, progress=progress, time_budget=time_budget, callback=hook,
                    checkpoint=checkpoint, resume=resume)
