"""A controller with memory: memoryless on the product, carrying the automaton state.

`product` is the `MemorylessController` over `(x, q)` a game on the product returns. On the
system the controller keeps `m`, the automaton state before the current observation; at the
first observation `m = q_init`. At a state `x` it reads the labels, moves to `q = δ(m, v(x))`,
plays an allowed input of `(x, q)` and keeps `m := q`. A system state wins from the start when
`(x, δ(q_init, v(x)))` wins on the product: `winning = E q. W(x, q) & q = δ(q_init, v(x))`.

Labels are looked up in dense tables over their own variables (a label reads a few states).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from redax.core.dense import grid_table
from redax.core.interface import Interface
from redax.core.types import JSONObject
from redax.errors import ControllerError
from redax.synthesis.automaton import Automaton
from redax.synthesis.controller import MemorylessController
from redax.synthesis.product import initial_node


class AutomatonController:
    """A `MemorylessController` on the product plus the automaton and its labels (see the
    module). Attributes mirror a memoryless controller on the system: `mgr`, `states`,
    `controls`, `prec`, `state_bits`, `winning` (from the start), `levels = [winning]`,
    `kind`, `sound`; `product`, `automaton`, `labels`, `var` hold the rest."""

    meta: JSONObject
    """The `extra` metadata of a controller read from a file (set by
    `load_automaton_controller`)."""

    def __init__(self, product: MemorylessController, automaton: Automaton,
                 labels: Mapping[str, Interface], var: str = "q") -> None:
        if var not in product.states:
            raise ControllerError(f"the product controller has no automaton variable {var!r} "
                                  f"(states {list(product.states)})")
        missing = sorted(set(automaton.labels) - set(labels))
        if missing:
            raise ControllerError(f"the automaton reads labels {missing}, which are not given")
        self.product, self.automaton, self.var = product, automaton, var
        self.labels = {n: labels[n] for n in automaton.labels}
        self.mgr = product.mgr
        self.states = {x: s for x, s in product.states.items() if x != var}
        self.controls = product.controls
        self.prec = {v: product.prec[v] for v in (*self.states, *self.controls)}
        self.state_bits = [b for b in product.state_bits if b not in self.mgr.bits(var)]
        self.kind, self.sound = product.kind, product.sound
        self.initial = initial_node(self.mgr, automaton,
                                    {n: s.pred for n, s in self.labels.items()}, var)
        self.winning = self.mgr.exist(self.mgr.bits(var), product.winning & self.initial)
        self.levels = [self.winning]
        self._tables = {n: (list(s.inputs), grid_table(self.mgr, s.pred, [
            (x, sp, s.prec[x]) for x, sp in s.inputs.items()])) for n, s in self.labels.items()}
        self._delta = np.array(automaton.table, dtype=np.int64)

    @property
    def winning_set(self) -> Interface:
        """The system states that win from the start, as a sink."""
        return Interface.from_checked(self.mgr, self.states, {}, self.winning,
                               {x: self.prec[x] for x in self.states})

    @property
    def initial_memory(self) -> int:
        """The memory at the start of an episode: the index of `q_init`."""
        return self.automaton.index(self.automaton.initial)

    # ------------------------------------------------------------------ memory
    def valuation_codes(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For `(N, n_states)` points: the code of the labels holding at each (bit k = label
        k of `automaton.labels`) and the mask of points inside the label spaces."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        names = list(self.states)
        codes = np.zeros(len(pts), dtype=np.int64)
        inside = np.ones(len(pts), dtype=bool)
        for k, lab in enumerate(self.automaton.labels):
            xs, table = self._tables[lab]
            idx = []
            for x in xs:
                i, ok = self.states[x].quantize(pts[:, names.index(x)], self.prec[x])
                idx.append(i)
                inside &= ok
            codes |= table[tuple(idx)].astype(np.int64) << k
        return codes, inside

    def advance(self, memory: np.ndarray | int, points: np.ndarray) -> np.ndarray:
        """`δ(m, v(x))` for each memory and point (memory kept for points outside the spaces)."""
        codes, inside = self.valuation_codes(points)
        mem = np.broadcast_to(np.asarray(memory, dtype=np.int64), codes.shape)
        return np.where(inside, self._delta[mem, codes], mem)

    def start(self, points: np.ndarray) -> np.ndarray:
        """The product automaton state of each start point: `δ(q_init, v(x_0))`."""
        return self.advance(self.initial_memory, points)

    # ------------------------------------------------------------------ queries
    def cell(self, point: Sequence[float] | Mapping[str, float]) -> tuple[int, ...]:
        """Cell indices of a concrete system point."""
        values = point if isinstance(point, Mapping) else dict(zip(self.states, point,
                                                                   strict=True))
        return tuple(int(s.index(values[x], self.prec[x], x)) for x, s in self.states.items())

    def is_winning(self, cell: Sequence[int]) -> bool:
        """Whether a system cell wins from the start."""
        cube = self.product.state_cube({**dict(zip(self.states, cell, strict=True)),
                                        self.var: 0})
        cube = self.mgr.exist(self.mgr.bits(self.var), cube)
        return (self.winning & cube) != self.mgr.false

    def allowed_inputs(self, point: Sequence[float], q: int) -> list[dict[str, float]]:
        """The inputs allowed at a system point when the automaton is in state `q` (index)."""
        return self.product.allowed_inputs({**dict(zip(self.states, self.cell(point),
                                                       strict=True)), self.var: int(q)})

    def __repr__(self) -> str:
        return (f"AutomatonController({self.automaton!r}, states={list(self.states)}, "
                f"kind={self.kind!r}, sound={self.sound})")
