"""The benchmark problems of `bench_orders.py` and `bench_defaults.py`, one function each.

Each takes a fresh `Manager` and a variable order (group names, top first; None: the library's
default) and returns a `Run`: CPU and wall seconds of the abstraction and of the synthesis, the
game steps, the winning cells and the order of the groups that was declared.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from redax import Manager
from redax.pipeline.system import ODE, Control, Enclosure, Reach, State, synthesize_controller


@dataclass
class Run:
    """One measured run of a benchmark problem."""

    abstraction_cpu: float
    synthesis_cpu: float
    abstraction_wall: float
    synthesis_wall: float
    steps: int
    winning: int
    order: list[str]

    @property
    def cpu(self) -> float:
        return self.abstraction_cpu + self.synthesis_cpu


def groups_of(mgr: Manager) -> list[str]:
    """The declared groups of `mgr`, top first (a group: a variable and its `_next` copy)."""
    top = {n: mgr.level_of(mgr.bits(n)[0]) for n in mgr.variables if mgr.declared_bits(n)}
    seen: list[str] = []
    for name in sorted(top, key=top.get):
        group = name.removesuffix("_next")
        if group not in seen:
            seen.append(group)
    return seen


def _solution_run(mgr: Manager, sol) -> Run:
    s = sol.seconds
    return Run(s["abstraction_cpu"], s["synthesis_cpu"], s["abstraction"], s["synthesis"],
               sol.game.steps, int(sol.game.winning.count()), groups_of(mgr))


def dubins(sampler: str) -> Callable[[Manager, Sequence[str] | None], Run]:
    """The paper's Dubins problem at 7 bits, target [1, 1.5]^2, the decomposed reach game, on
    15,000 random boxes of width 4% (`random`) or every cell (`exhaustive`)."""
    def run(mgr: Manager, order: Sequence[str] | None) -> Run:
        from envs import DubinsSimulator
        from redax.abstraction.samplers import Exhaustive, RandomBoxes
        from redax.models.dubins import dubins_declarations, dubins_sound
        from redax.pipeline.stages import abstract_problem, synthesize
        from redax.pipeline.system import build_problem

        states, controls, components = dubins_declarations(7)
        problem = build_problem(states, controls, Reach({"px": (1.0, 1.5), "py": (1.0, 1.5)}),
                                components=components, mgr=mgr, order=order)
        boxes = RandomBoxes(15000, 0.04, 0) if sampler == "random" else Exhaustive()
        t0, c0 = time.perf_counter(), time.process_time()
        comps = abstract_problem(problem, DubinsSimulator(), boxes, dubins_sound(),
                                 executor="serial", seed=0)
        t1, c1 = time.perf_counter(), time.process_time()
        game = synthesize(problem, comps, progress=False)
        t2, c2 = time.perf_counter(), time.process_time()
        return Run(c1 - c0, c2 - c1, t1 - t0, t2 - t1, game.steps,
                   int(game.winning.count()), groups_of(mgr))
    return run


def classic(name: str) -> Callable[[Manager, Sequence[str] | None], Run]:
    """`redax pendulum` or `redax mountain-car` with its default flags, sound enclosure."""
    def run(mgr: Manager, order: Sequence[str] | None) -> Run:
        from redax_cli import mountain_car, pendulum

        program = {"pendulum": pendulum, "mountain_car": mountain_car}[name]
        task = program.task(program.parser().parse_args([]))
        sol = synthesize_controller(task.states, task.controls,
                                    Enclosure(task.box, measurement=task.measurement),
                                    task.objective, period=task.period, progress=False,
                                    executor="serial", mgr=mgr, order=order)
        return _solution_run(mgr, sol)
    return run


def double_integrator(mgr: Manager, order: Sequence[str] | None) -> Run:
    """The README's double integrator: p' = v, v' = u on 101 x 101 cells, reach a box."""
    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.column_stack([x[:, 1], u[:, 0]])

    states = [State("p", -1, 1, eta=0.02), State("v", -1, 1, eta=0.02)]
    controls = [Control.grid("u", -1, 1, 5)]
    dynamics = ODE(f, tau=0.4, L=np.array([[0, 1], [0, 0]]), disturbance=0.01)
    sol = synthesize_controller(states, controls, dynamics,
                                Reach({"p": (-0.2, 0.2), "v": (-0.2, 0.2)}), progress=False,
                                executor="serial", mgr=mgr, order=order)
    return _solution_run(mgr, sol)


def lander_tiny(mgr: Manager, order: Sequence[str] | None) -> Run:
    """The lander's `tiny` preset (2^32 cells), sound boxes of the paper's model."""
    from envs import paper_to_action
    from redax.models.lander import lander_model, lander_problem, lander_sound
    from redax.pipeline.stages import abstract_problem, synthesize

    problem = lander_problem(paper_to_action, "tiny", mgr=mgr, order=order)
    t0, c0 = time.perf_counter(), time.process_time()
    comps = abstract_problem(problem, lander_model(), _every_cell(), lander_sound(),
                             executor="serial", seed=0)
    t1, c1 = time.perf_counter(), time.process_time()
    game = synthesize(problem, comps, progress=False)
    t2, c2 = time.perf_counter(), time.process_time()
    return Run(c1 - c0, c2 - c1, t1 - t0, t2 - t1, game.steps, int(game.winning.count()),
               groups_of(mgr))


def scots_vehicle(mgr: Manager, order: Sequence[str] | None) -> Run:
    """SCOTS's vehicle example (`redax.models.scots_vehicle`): 51 x 51 x 35 cells, reach-avoid."""
    from redax.models.scots_vehicle import solve_vehicle

    r = solve_vehicle(mgr, order)
    s = r.seconds
    return Run(s["abstraction_cpu"], s["synthesis_cpu"], s["abstraction"], s["synthesis"],
               r.steps, r.winning_cells, groups_of(mgr))


def scots_dcdc(mgr: Manager, order: Sequence[str] | None) -> Run:
    """SCOTS's boost converter (`redax.models.scots_dcdc`): 800 x 799 cells, 2 modes, safety."""
    from redax.models.scots_dcdc import run_dcdc

    r = run_dcdc(mgr, order=order)
    s = r.seconds
    return Run(s["abstraction_cpu"], s["synthesis_cpu"], s["abstraction"], s["synthesis"],
               r.steps, r.winning, groups_of(mgr))


def _every_cell():
    from redax.abstraction.samplers import Exhaustive
    return Exhaustive()


PROBLEMS: dict[str, Callable[[Manager, Sequence[str] | None], Run]] = {
    "dubins_random": dubins("random"),
    "dubins_exhaustive": dubins("exhaustive"),
    "pendulum": classic("pendulum"),
    "mountain_car": classic("mountain_car"),
    "double_integrator": double_integrator,
    "lander_tiny": lander_tiny,
    "scots_vehicle": scots_vehicle,
    "scots_dcdc": scots_dcdc,
}
"""Every benchmark problem by name."""


def problem_name(name: str) -> str:
    """An argparse type: `name` if it is one of PROBLEMS."""
    if name not in PROBLEMS:
        raise argparse.ArgumentTypeError(f"unknown problems {[name]}; known: {list(PROBLEMS)}")
    return name
