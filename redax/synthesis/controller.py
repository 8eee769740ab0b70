"""The discrete (BDD) memoryless controller a game returns.

It holds `allowed`, the BDD of the allowed state-input pairs, and `levels`, the basins
`B_0 ⊆ B_1 ⊆ ...` over the state bits. For a reach game `B_0` is the target and a state's level
is the first j with the state in `B_j`; a state at level j >= 1 allows exactly the inputs that
robustly lead into `B_{j-1}`, so every allowed input decreases the level. A target state allows
the inputs that robustly keep it in the basin known before the last step and, where there are
none, every non-blocking input. For a safety game `levels = [Z]` (every winning state has level 0)
and the allowed inputs are those that robustly keep the state in the invariant set Z.

Discrete states are cell indices (a tuple in state order, or `{x: index}`) or bit assignments
(`{bit: bool}`); points are concrete values, quantized through the state spaces. Inputs come
back as `{u: value}`: the grid point of an `EmbeddedGrid` control, the declared value of a
`DiscreteSet` with `values` (a `Control` of unevenly spaced values), the index of a plain one.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import SupportsInt, TypeVar

import numpy as np
import numpy.typing as npt

from redax.core.bdd import Manager, Node, bit_name
from redax.core.dense import grid_first, grid_tables
from redax.core.interface import Interface
from redax.core.spaces import DiscreteSet, EmbeddedGrid, Space
from redax.core.types import JSONObject
from redax.errors import ControllerError, OutOfDomainError

State = Sequence[SupportsInt] | Mapping[str, SupportsInt]
"""A discrete state: cell indices (in state order, or by name) or a {bit: bool} assignment."""

T = TypeVar("T")


def _decode(space: Space, idx: int) -> float:
    """The value of element `idx` of a control space: a grid point, a `DiscreteSet`'s declared
    value (the integer index when it has none), or a cell centre."""
    if isinstance(space, DiscreteSet):
        return int(idx) if space.values is None else float(space.values[idx])
    if isinstance(space, EmbeddedGrid):
        return float(space.points[idx])
    lo, hi = space.cell_bounds(np.array([idx]), None if space.dynamic else space.num_bits)
    return float((lo[0] + hi[0]) / 2)


class MemorylessController:
    """Allowed state-input pairs plus the level of each winning state.

    Parameters:
        mgr: the manager.
        states, controls: the state and control variables with their spaces.
        prec: the precision (bits) of every state and control variable.
        allowed: the BDD over (x, u) of the allowed pairs.
        levels: the basins `B_0 ⊆ B_1 ⊆ ...` (a state's level is the first basin holding it).
        kind: the game, "reach", "reach-avoid" or "safety".
        sound: False when an interrupted safety game stopped before its fixed point.

    `action_of`: the map `{u: value} -> environment action` of the problem the controller was
    synthesized for, where one was given (`synthesize_controller(..., action_of=...)`); a
    policy built on the controller uses it unless given another. Not kept in saved files.
    """

    meta: JSONObject
    """The `extra` metadata of a controller read from a file (set by `load_controller`)."""

    def __init__(self, mgr: Manager, states: Mapping[str, Space], controls: Mapping[str, Space],
                 prec: Mapping[str, int], allowed: Node, levels: Sequence[Node],
                 kind: str = "reach", sound: bool = True) -> None:
        self.mgr = mgr
        self.states = dict(states)
        self.controls = dict(controls)
        self.prec = {v: int(prec[v]) for v in (*self.states, *self.controls)}
        for v in self.controls:
            if self.controls[v].dynamic:
                self.controls[v].resolve_bits(self.prec[v])
        self.allowed = allowed
        self.levels = list(levels)
        self.kind = kind
        self.sound = sound
        self.action_of: Callable[[Mapping[str, float]], npt.ArrayLike] | None = None
        self.state_bits = [bit_name(x, k) for x in self.states for k in range(self.prec[x])]
        self.control_bits = [bit_name(u, k) for u in self.controls for k in range(self.prec[u])]
        self._bit_set = set(self.state_bits)
        self._inputs: list[dict[str, float]] | None = None
        self._input_cubes: list[Node] | None = None
        self._value_of: dict[str, dict[tuple[bool, ...], float]] = {}
        for u, space in self.controls.items():
            n = self.prec[u]
            table = {}
            for i in range(space.ncells(n)):
                code = int(space.code_of_index(i, n))
                table[tuple(bool((code >> (n - 1 - k)) & 1) for k in range(n))] = _decode(space, i)
            self._value_of[u] = table

    def __repr__(self) -> str:
        """The game, the grid, the inputs, the winning share, the basins and the BDD size."""
        grid = " x ".join(f"{x}:{n}" for x, n in zip(self.states, self.shape, strict=True))
        total = int(np.prod(self.shape, dtype=object))
        won = self.mgr.count(self.winning & self.winning_set.valid(), len(self.state_bits))
        return (f"MemorylessController(kind={self.kind!r}, grid={grid}, controls="
                f"{list(self.controls)} ({len(self.inputs())} inputs), winning={won:,} of "
                f"{total:,} cells, levels={len(self.levels)}, "
                f"nodes={self.mgr.dag_size(self.allowed):,}, sound={self.sound})")

    @property
    def nodes(self) -> int:
        """BDD nodes of the allowed state-input pairs (what a saved controller mostly holds)."""
        return self.mgr.dag_size(self.allowed)

    # ------------------------------------------------------------------ sets
    @property
    def winning(self) -> Node:
        """BDD over the state bits of the winning states (the last basin)."""
        return self.levels[-1] if self.levels else self.mgr.false

    @property
    def winning_set(self) -> Interface:
        """The winning states as a sink interface."""
        return Interface.from_checked(self.mgr, self.states, {}, self.winning,
                               {x: self.prec[x] for x in self.states})

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of cells of each state variable at the controller's precision."""
        return tuple(s.ncells(self.prec[x]) for x, s in self.states.items())

    # ------------------------------------------------------------------ discrete states
    def cell(self, point: Sequence[float] | Mapping[str, float]) -> tuple[int, ...]:
        """Cell indices of a concrete point (`OutOfDomainError` outside the state spaces)."""
        values = self._per_state(point, "point")
        return tuple(int(s.index(values[x], self.prec[x], x)) for x, s in self.states.items())

    def cells(self, points: np.ndarray) -> np.ndarray:
        """Cell indices of many points at once: `(N, n_states)` values -> `(N, n_states)` ints
        (columns in state order; `OutOfDomainError` if any point lies outside)."""
        pts = np.asarray(points, dtype=float).reshape(-1, len(self.states))
        return np.column_stack([s.index(pts[:, k], self.prec[x], x)
                                for k, (x, s) in enumerate(self.states.items())])

    def _per_state(self, state: Sequence[T] | Mapping[str, T], what: str) -> dict[str, T]:
        if isinstance(state, Mapping):
            missing = [x for x in self.states if x not in state]
            if missing:
                raise ControllerError(f"{what} {dict(state)} misses state variables {missing}")
            return {x: state[x] for x in self.states}
        state = list(state)
        if len(state) != len(self.states):
            raise ControllerError(f"{what} {state} has {len(state)} entries; the states are "
                                  f"{list(self.states)}")
        return dict(zip(self.states, state, strict=True))

    def state_cube(self, state: State) -> Node:
        """The BDD of one discrete state: cell indices (tuple or {x: index}) or {bit: bool}."""
        if isinstance(state, Mapping) and state and set(state) <= self._bit_set:
            if set(state) != self._bit_set:
                raise ControllerError(f"bit assignment misses {sorted(self._bit_set - set(state))}")
            return self.mgr.cube({b: bool(v) for b, v in state.items()})
        idx = self._per_state(state, "state")
        assignment: dict[str, bool] = {}
        for x, space in self.states.items():
            n = self.prec[x]
            i = int(idx[x])
            if not 0 <= i < space.ncells(n):
                raise OutOfDomainError(f"cell index {x} = {i} is outside 0..{space.ncells(n) - 1}")
            code = int(space.code_of_index(i, n))
            assignment.update({bit_name(x, k): bool((code >> (n - 1 - k)) & 1) for k in range(n)})
        return self.mgr.cube(assignment)

    def is_winning(self, state: State) -> bool:
        """Whether a discrete state is winning."""
        return (self.winning & self.state_cube(state)) != self.mgr.false

    def _level_of_cube(self, cube: Node, state: object) -> int:
        false = self.mgr.false
        if not self.levels or (self.levels[-1] & cube) == false:
            raise ControllerError(f"state {state} is outside the winning set")
        lo, hi = 0, len(self.levels) - 1
        while lo < hi:  # basins are nested: binary search for the first one holding the state
            mid = (lo + hi) // 2
            if (self.levels[mid] & cube) != false:
                hi = mid
            else:
                lo = mid + 1
        return lo

    def level(self, state: State) -> int:
        """The level of a winning discrete state (`ControllerError` outside the winning set)."""
        return self._level_of_cube(self.state_cube(state), state)

    def _inputs_of_cube(self, cube: Node, state: object) -> list[dict[str, float]]:
        if (self.winning & cube) == self.mgr.false:
            raise ControllerError(f"state {state} is outside the winning set")
        us = self.mgr.and_exists(self.allowed, cube, self.state_bits)
        out = []
        for a in self.mgr.pick_iter(us, self.control_bits):
            combo = {}
            for u in self.controls:
                key = tuple(a[bit_name(u, k)] for k in range(self.prec[u]))
                if key not in self._value_of[u]:
                    break
                combo[u] = self._value_of[u][key]
            else:
                out.append(combo)
        return sorted(out, key=lambda c: tuple(c[u] for u in self.controls))

    def allowed_inputs(self, state: State) -> list[dict[str, float]]:
        """The allowed inputs of a winning discrete state, as `{u: value}` dicts."""
        return self._inputs_of_cube(self.state_cube(state), state)

    # ------------------------------------------------------------------ concrete points
    def is_winning_point(self, point: Sequence[float] | Mapping[str, float]) -> bool:
        """Whether the cell of a concrete point is winning (`OutOfDomainError` outside)."""
        return self.is_winning(self.cell(point))

    def level_point(self, point: Sequence[float] | Mapping[str, float]) -> int:
        """The level of the cell of a concrete point."""
        return self.level(self.cell(point))

    def allowed_inputs_point(self, point: Sequence[float] | Mapping[str, float]
                             ) -> list[dict[str, float]]:
        """The allowed inputs of the cell of a concrete point."""
        return self.allowed_inputs(self.cell(point))

    # ------------------------------------------------------------------ whole-grid tables
    def inputs(self) -> list[dict[str, float]]:
        """Every control combination `{u: value}`, in the column order of `allowed_table`."""
        if self._inputs is None:
            per = [[(key, val) for key, val in self._value_of[u].items()] for u in self.controls]
            self._inputs, self._input_cubes = [], []
            for combo in itertools.product(*per):
                self._inputs.append({u: val for u, (_, val) in zip(self.controls, combo,
                                                                   strict=True)})
                assignment = {bit_name(u, k): key[k] for u, (key, _) in zip(self.controls, combo,
                                                                             strict=True)
                              for k in range(self.prec[u])}
                self._input_cubes.append(self.mgr.cube(assignment))
        return list(self._inputs)

    def input_cubes(self) -> list[Node]:
        """For each control combination of `inputs()`, its BDD over the control bits."""
        self.inputs()
        assert self._input_cubes is not None  # built by inputs()
        return list(self._input_cubes)

    def input_sets(self) -> list[Node]:
        """For each control combination of `inputs()`, the BDD of the states allowing it."""
        return [self.mgr.and_exists(self.allowed, c, self.control_bits)
                for c in self.input_cubes()]

    def allowed_table(self, max_cells: int = 4_000_000) -> np.ndarray:
        """Dense boolean array `table[*cell, j]`: is input `inputs()[j]` allowed in the cell."""
        return np.stack(self.dense_all(self.input_sets(), max_cells), axis=-1)

    def level_counts(self) -> list[int]:
        """The number of valid cells first won at each level, `|B_j minus B_(j-1)|`, by BDD
        counts: a summary of a basin of any size (no dense table)."""
        valid = self.winning_set.valid()
        n = len(self.state_bits)
        counts, before = [], 0
        for z in self.levels:
            total = self.mgr.count(z & valid, n)
            counts.append(total - before)
            before = total
        return counts

    def level_table(self, max_cells: int = 4_000_000) -> np.ndarray:
        """Dense int array of the level of every cell, -1 outside the winning set."""
        self._dense_size(max_cells)
        return grid_first(self.mgr, self.levels, self._variables())

    def dense(self, node: Node, max_cells: int = 4_000_000) -> np.ndarray:
        """A BDD over the state bits as a dense boolean array indexed by cell indices."""
        return self.dense_all([node], max_cells)[0]

    def dense_all(self, nodes: Sequence[Node], max_cells: int = 4_000_000) -> list[np.ndarray]:
        """`dense` of each of `nodes`, from one export of their shared nodes (`PrecisionError`
        where one reads other bits than the state bits)."""
        self._dense_size(max_cells)
        return grid_tables(self.mgr, nodes, self._variables())

    def _dense_size(self, max_cells: int) -> None:
        """Refuse dense tables of more than `max_cells` codes."""
        n = len(self.state_bits)
        if (1 << n) > max_cells:
            raise ControllerError(f"a dense table over {n} state bits ({1 << n} codes) exceeds "
                                  f"max_cells = {max_cells}; level_counts() and the BDD "
                                  "queries (is_winning, level, allowed_inputs) need none")

    def _variables(self) -> list[tuple[str, Space, int]]:
        """The states as `(name, space, bits)` at the controller's precision."""
        return [(x, s, self.prec[x]) for x, s in self.states.items()]


def with_stay(reach: MemorylessController, stay: MemorylessController) -> MemorylessController:
    """A reach controller into the invariant Z of a safety controller, continued by it: the
    safety inputs on Z, the reach inputs elsewhere (levels: the reach game's, level 0 is Z)."""
    z = stay.winning
    allowed = (stay.allowed & z) | (reach.allowed & ~z)
    prec = {v: max(reach.prec[v], stay.prec[v]) for v in reach.prec}
    return MemorylessController(reach.mgr, reach.states, reach.controls, prec, allowed,
                                reach.levels, reach.kind, reach.sound and stay.sound)
