"""SCOTS v0.2's `examples/vehicle` benchmark (pure math: numpy), solved with redax's public API.

The kinematic car of Reissig, Weber and Rungger (2016), state (x1, x2, x3), controls (u1, u2)
(SCOTS's x[0..2], u[0..1]):

    x1' = u1 cos(a + x3) / cos(a),   x2' = u1 sin(a + x3) / cos(a),   x3' = u1 tan(u2),
    a = atan(tan(u2) / 2),

sampled every tau = 0.3 (RK4, 10 steps). The grids are SCOTS's (`redax.abstraction.grids`, llround
rounding): x in [0, 10] x [0, 10] x [-3.5, 3.5] with eta = 0.2 gives 51 x 51 x 35 cells; u in
[-1, 1]^2 with eta = 0.3 gives the 7 x 7 inputs -0.9, -0.6, ..., 0.9. The radius is SCOTS's
`radius_post`: from r = eta / 2,

    c = |u1| sqrt(tan(u2)^2 / 4 + 1),   r1 += c r3 tau,   r2 += c r3 tau,   r3 unchanged.

(SCOTS widens the radius by eta / 1e10 against rounding; redax pads the output boxes by 1e-9
cells instead: each interface holds exactly SCOTS's transitions of its state.)

Reach-avoid: a cell is avoided when its closed box meets one of the 15 obstacles (SCOTS tests
the centre against the obstacle widened by eta / 2 + 1e-10, so the obstacles are widened by
1e-10 here); the target is the cells inside [9, 9.5] x [0, 0.5] (any x3).

The decomposed interfaces F_x1, F_x2 read (x_i, x3, u1, u2) and F_x3 reads (x3, u1, u2): each
output depends on nothing else, so the decomposition loses nothing. redax wins 48,158 cells, the
140 target cells among them; SCOTS's `solve_reachability_game` marks target cells losing (value
0, no input), so its `WinningDomain::get_size` reports the other 48,018. `winning_cells` is
that count.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from redax.abstraction.build import abstract
from redax.abstraction.grids import scots_points
from redax.abstraction.overapprox import GrowthBound
from redax.abstraction.samplers import Exhaustive
from redax.core.bdd import Manager
from redax.core.interface import Interface
from redax.core.timing import timed
from redax.errors import UnknownVariableError
from redax.pipeline.problem import Problem
from redax.pipeline.system import Component, Control, Reach, State, build_problem, signature
from redax.synthesis.games import GameResult, ReachAvoidGame
from redax.synthesis.predecessors import DecompCPre

TAU = 0.3
"""Sampling time (seconds of the ODE per controller step)."""
SUBSTEPS = 10
"""RK4 steps per tau (SCOTS's `runge_kutta_fixed4(..., tau, 10)`)."""
STATE_ETA = 0.2
INPUT_ETA = 0.3
STATE_BOUNDS = ((0.0, 10.0), (0.0, 10.0), (-3.5, 3.5))
INPUT_BOUNDS = ((-1.0, 1.0), (-1.0, 1.0))
AVOID_SLACK = 1e-10
"""SCOTS widens the obstacles by this beyond eta / 2 in its `avoid` test."""
VEHICLE_OBSTACLES = (
    (1.0, 1.2, 0.0, 9.0), (2.2, 2.4, 0.0, 5.0), (2.2, 2.4, 6.0, 10.0), (3.4, 3.6, 0.0, 9.0),
    (4.6, 4.8, 1.0, 10.0), (5.8, 6.0, 0.0, 6.0), (5.8, 6.0, 7.0, 10.0), (7.0, 7.2, 1.0, 10.0),
    (8.2, 8.4, 0.0, 8.5), (8.4, 9.3, 8.3, 8.5), (9.3, 10.0, 7.1, 7.3), (8.4, 9.3, 5.9, 6.1),
    (9.3, 10.0, 4.7, 4.9), (8.4, 9.3, 3.5, 3.7), (9.3, 10.0, 2.3, 2.5))
"""The 15 obstacles `(x1_lo, x1_hi, x2_lo, x2_hi)` of SCOTS's vehicle.cc."""
VEHICLE_TARGET = ((9.0, 9.5), (0.0, 0.5))
"""The target box over (x1, x2); x3 is free."""
GROUPS = ("x1", "x2", "x3", "u1", "u2")
"""The variable groups an `order` may name (a state with its next copy, or a control)."""
SCOTS_VEHICLE = {"winning_cells": 48_018, "abstraction_seconds": 5.05,
                 "synthesis_seconds": 0.29, "whole_seconds": 5.34}
"""SCOTS v0.2's published figures for this benchmark (winning cells outside the target)."""


def scots_values(lb: float, ub: float, eta: float, name: str = "u") -> tuple[float, ...]:
    """SCOTS's grid points of `[lb, ub]`, computed as SCOTS computes them: `first + k eta`
    with `first = n_l eta` (`redax.abstraction.grids.scots_points`)."""
    n_l, n = scots_points(lb, ub, eta, name)
    first = n_l * eta
    return tuple(first + k * eta for k in range(n))


def vehicle_rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The vector field of the module docstring for (N, 3) states and (N, 2) controls."""
    a = np.arctan(np.tan(u[:, 1]) / 2.0)
    speed = u[:, 0] / np.cos(a)
    return np.column_stack([speed * np.cos(a + x[:, 2]), speed * np.sin(a + x[:, 2]),
                            u[:, 0] * np.tan(u[:, 1])])


def vehicle_radius(r: np.ndarray, u: np.ndarray, tau: float = TAU) -> np.ndarray:
    """SCOTS's `radius_post` over one tau: `r_i + c r3 tau` for i = 1, 2 with
    `c = |u1| sqrt(tan(u2)^2 / 4 + 1)`; r3 is unchanged (x3' does not depend on the state)."""
    c = np.abs(u[:, 0]) * np.sqrt(np.tan(u[:, 1]) ** 2 / 4.0 + 1.0)
    out = np.array(r, dtype=float)
    out[:, 0] += c * r[:, 2] * tau
    out[:, 1] += c * r[:, 2] * tau
    return out


def vehicle_growth_bound() -> GrowthBound:
    """The over-approximation: the RK4 centre (10 steps per tau) and SCOTS's radius."""
    return GrowthBound(vehicle_rhs, None, TAU, SUBSTEPS, radius=vehicle_radius)


def vehicle_declarations() -> tuple[list[State], list[Control], list[Component]]:
    """The vehicle in `redax.pipeline.system`'s terms: the SCOTS state grids, the SCOTS input values
    and the components F_x1: (x1, x3, u1, u2) -> x1+, F_x2: (x2, x3, u1, u2) -> x2+,
    F_x3: (x3, u1, u2) -> x3+."""
    states = [State(f"x{i + 1}", lb, ub, eta=STATE_ETA) for i, (lb, ub) in
              enumerate(STATE_BOUNDS)]
    controls = [Control(f"u{i + 1}", scots_values(lb, ub, INPUT_ETA, f"u{i + 1}"))
                for i, (lb, ub) in enumerate(INPUT_BOUNDS)]
    reads = ("x3", "u1", "u2")
    components = [Component(("x1",), ("x1", *reads), "F_x1"),
                  Component(("x2",), ("x2", *reads), "F_x2"),
                  Component(("x3",), reads, "F_x3")]
    return states, controls, components


def vehicle_problem(mgr: Manager | None = None, order: Sequence[str] | None = None
                    ) -> Problem:
    """The reach-avoid problem on `mgr` (a new `Manager()` by default); `order` (some of
    `GROUPS`) puts those groups on top of the variable order (`declare_by_sharing`)."""
    if order is not None:
        bad = [g for g in order if g not in GROUPS]
        if bad or len(set(order)) != len(order):
            raise UnknownVariableError(f"a variable order names each of {list(GROUPS)} at most "
                                       f"once, got {list(order)}")
    states, controls, components = vehicle_declarations()
    e = AVOID_SLACK
    objective = Reach(target={"x1": VEHICLE_TARGET[0], "x2": VEHICLE_TARGET[1]},
                      avoid=[{"x1": (a - e, b + e), "x2": (c - e, d + e)}
                             for a, b, c, d in VEHICLE_OBSTACLES])
    return build_problem(states, controls, objective, components=components,
                         name="scots-vehicle", mgr=mgr, order=order,
                         action_of=lambda c: np.array([c["u1"], c["u2"]], dtype=float))


def abstract_vehicle(problem: Problem, progress: bool = False) -> dict[str, Interface]:
    """F_x1, F_x2, F_x3 of `vehicle_problem`: every cell and input through the growth bound
    (SCOTS's `compute_gb`, one state at a time). The system is the declarations' signature, so
    the radius function sees the states in the order x1, x2, x3 in every component."""
    states, controls, _ = vehicle_declarations()
    system, overapprox = signature(states, controls), vehicle_growth_bound()
    return {name: abstract(problem.mgr, spec, system, Exhaustive(), overapprox,
                           executor="serial", progress=progress)
            for name, spec in problem.specs.items()}


@dataclass
class VehicleRun:
    """What `solve_vehicle` returns: the problem, the interfaces, the game, the group order
    (top first) the game ended with (`redax.core.order_probe` may have changed the declared one),
    the engine, the cell counts (`winning_cells` outside the target, SCOTS's
    count; `winning_with_target` all of them) and `seconds`: `abstraction`, `synthesis` (wall)
    and `abstraction_cpu`, `synthesis_cpu` (this process's CPU)."""

    problem: Problem
    interfaces: dict[str, Interface]
    game: GameResult
    order: list[str]
    engine: str
    target_cells: int
    avoid_cells: int
    winning_with_target: int
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def winning_cells(self) -> int:
        """Winning cells outside the target (the target lies inside the winning set)."""
        return self.winning_with_target - self.target_cells

    @property
    def steps(self) -> int:
        return self.game.steps


def solve_vehicle(mgr: Manager | None = None, order: Sequence[str] | None = None, *,
                  steps: int | None = None, progress: bool = False) -> VehicleRun:
    """Abstract every cell and input (`Exhaustive`, the growth bound) into F_x1, F_x2, F_x3,
    then solve the reach-avoid game `Z <- Z | (cpre(Z) & S) | T` with the decomposed
    predecessor; `steps` caps the game's iterations. The abstraction is timed apart from the
    synthesis (the target and safe sets, the predecessor, the game and its controller)."""
    problem = vehicle_problem(mgr, order)
    mgr = problem.mgr
    seconds: dict[str, float] = {}
    comps = timed(seconds, "abstraction", lambda: abstract_vehicle(problem, progress))

    def synthesis() -> tuple[GameResult, Interface]:
        target, safe = problem.target(), problem.safe()
        assert safe is not None  # vehicle_problem avoids the obstacles
        pre = DecompCPre(list(comps.values()), problem.state_pairs, list(problem.controls))
        return ReachAvoidGame(pre, target, safe).run(steps=steps, progress=progress), target

    game, target = timed(seconds, "synthesis", synthesis)
    return VehicleRun(problem, comps, game, mgr.group_order(), mgr.backend, target.count(),
                      problem.avoid().count(), game.winning.count(), seconds)
