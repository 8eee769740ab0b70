"""Büchi and co-Büchi games over a controlled predecessor (nested fixed points).

    Büchi (visit B infinitely often):      W = νZ. μY. (B ∩ cpre(Z)) ∪ cpre(Y)
    co-Büchi (eventually stay in C):       W = μY. νZ. (C ∩ cpre(Z)) ∪ cpre(Y)

Büchi: `Z_0` = every state, `Z_{j+1} = Z_j ∩ R_j` where `R_j` is the reach game to
`T_j = B ∩ cpre(Z_j)` (the inner least fixed point, run by `ReachGame`). At the fixed point
`Z* = R*`; the controller is the reach controller of `R*` (every input of a level-k state leads
into level k-1) except at level 0, `T*`, whose inputs robustly lead back into `Z*`. The outer
iterates over-approximate `W` until the fixed point: an interrupted Büchi game says `sound=False`
and gives no controller.

co-Büchi: `Y_0 = ∅`, `Y_{j+1} = Y_j ∪ Z_j` where `Z_j = νZ. Z ∩ ((C ∩ cpre(Z)) ∪ cpre(Y_j))`
(a safety game that may also exit into `Y_j`). A state first in `Y_{j+1}` has rank j; it allows
the inputs leading into `Y_j` (the rank drops) and, when in C, those keeping it in `Z_j`. The rank
never rises, so it settles, and from then on every state is in C. Every `Y_j` is sound: an
interrupted co-Büchi game returns the last completed one and its controller.

Both stop on KeyboardInterrupt, a time budget or CUDD's memory cap like the other games.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Generic, TypeVar

from redax.core.bdd import Node
from redax.core.interface import Interface
from redax.synthesis.controller import MemorylessController
from redax.synthesis.games import (
    GameResult,
    IterationRecord,
    ReachGame,
    SafetyGame,
    _Driver,
    _Game,
    _Sets,
)
from redax.synthesis.predecessors import Predecessor

T = TypeVar("T")


class _Nested(_Sets, Generic[T]):
    """The loop both nested games share: outer iterations, each running an inner game.

    A nested game defines its outer bookkeeping: `_start()`, `_iterate(state)` (the outer
    iterate), `_outer(state, progress, time_budget)` (one outer iteration: the new state and
    whether it stalled, or None when the inner game was interrupted) and
    `_final_controller(state, sound)`."""

    _inner_reason: str | None = None

    def _start(self) -> T:
        raise NotImplementedError

    def _iterate(self, state: T) -> Node:
        raise NotImplementedError

    def _outer(self, state: T, progress: bool, time_budget: float | None
               ) -> tuple[T, bool] | None:
        raise NotImplementedError

    def _final_controller(self, state: T, sound: bool) -> MemorylessController | None:
        raise NotImplementedError

    def run(self, steps: int | None = None, progress: bool = True,
            callback: Callable[[IterationRecord], None] | None = None,
            time_budget: float | None = None) -> GameResult:
        """Iterate the outer fixed point until it stalls, `steps` outer iterations, or an
        interruption; `callback(record)` sees each outer iteration, inner games run with the
        remaining time budget."""
        state = self._start()
        trace: list[IterationRecord] = []
        fixed = False
        with _Driver(self.kind, steps, progress, callback, time_budget) as drive:
            while steps is None or len(trace) < steps:
                t0 = time.perf_counter()
                got = self._outer(state, progress, drive.left())
                if got is None:  # the inner game was interrupted
                    drive.interrupt(self._inner_reason or "an inner game was interrupted")
                    break
                state, fixed = got
                rec = self._record(len(trace) + 1, self._iterate(state),
                                   time.perf_counter() - t0)
                trace.append(rec)
                drive.report(rec)
                if fixed or drive.out_of_time():
                    break
        sound = fixed or self.kind == "co-buchi"
        controller = drive.controller(lambda: self._final_controller(state, sound))
        return GameResult(self._sink(self._iterate(state)), len(trace), fixed, controller, trace,
                          drive.interrupted, drive.reason, sound)

    def _inner(self, game: _Game, progress: bool, time_budget: float | None) -> GameResult | None:
        res = game.run(progress=progress, time_budget=time_budget)
        if res.interrupted:
            self._inner_reason = f"{res.reason} (in an inner {game.kind} game)"
            return None
        return res

    def _as_sink(self, node: Node) -> Interface:
        return Interface.from_checked(self.mgr, self.states, {}, node,
                                      {x: self.prec[x] for x in self.states})


class BuchiGame(_Nested[tuple[Node, GameResult | None]]):
    """Visit `accepting` infinitely often: `νZ. μY. (B ∩ cpre(Z)) ∪ cpre(Y)` (see the module)."""

    kind = "buchi"

    def __init__(self, cpre: Predecessor, accepting: Interface) -> None:
        super().__init__(cpre, accepting=accepting)

    def _start(self) -> tuple[Node, GameResult | None]:
        return self._valid, None  # Z_0 and the last inner reach result

    def _iterate(self, state) -> Node:
        return state[0]

    def _outer(self, state, progress: bool, time_budget: float | None):
        z, _ = state
        target = self.sets["accepting"].pred & self.cpre.pre_node(z) & self._valid
        if target == self.mgr.false:
            return (self.mgr.false, None), z == self.mgr.false
        reach = self._inner(ReachGame(self.cpre, self._as_sink(target)), progress, time_budget)
        if reach is None:
            return None
        znew = z & reach.winning.pred
        return (znew, reach), znew == z

    def _final_controller(self, state, sound: bool) -> MemorylessController | None:
        z, reach = state
        if not sound:
            return None
        if reach is None:
            return self._controller_of(self.mgr.false, [], True)
        base = reach.controller
        target = base.levels[0]
        allowed = (base.allowed & ~target) | (target & self.cpre.pairs_node(z))
        return self._controller_of(allowed, base.levels, True)


class _StayOrExit(SafetyGame):
    """`νZ. Z ∩ ((C ∩ cpre(Z)) ∪ P)`, from `Z_0 = C ∪ P` (P: a fixed exit set)."""

    def __init__(self, cpre: Predecessor, stay: Interface, exit_node: Node) -> None:
        super().__init__(cpre, stay)
        self.exit = exit_node

    def _init(self) -> Node:
        return (self.sets["safe"].pred | self.exit) & self._valid

    def _update(self, z: Node, pre: Node) -> Node:
        return z & ((pre & self.sets["safe"].pred) | self.exit)


class CoBuchiGame(_Nested[tuple[Node, Node, list[Node]]]):
    """Eventually stay in `persistent`: `μY. νZ. (C ∩ cpre(Z)) ∪ cpre(Y)` (see the module)."""

    kind = "co-buchi"

    def __init__(self, cpre: Predecessor, persistent: Interface) -> None:
        super().__init__(cpre, persistent=persistent)

    def _start(self) -> tuple[Node, Node, list[Node]]:
        f = self.mgr.false
        return f, f, []  # Y_j, allowed pairs, ranks (cumulative)

    def _iterate(self, state) -> Node:
        return state[0]

    def _outer(self, state, progress: bool, time_budget: float | None):
        y, allowed, levels = state
        stay = self.sets["persistent"]
        down = self.cpre.pairs_node(y)
        inner = self._inner(_StayOrExit(self.cpre, stay, self.mgr.exist(self.cpre.control_bits,
                                                                        down)),
                            progress, time_budget)
        if inner is None:
            return None
        z = inner.winning.pred
        ynew = y | z
        if ynew == y:
            return state, True
        fresh = ynew & ~y
        allowed = allowed | (fresh & (down | (stay.pred & self.cpre.pairs_node(z))))
        return (ynew, allowed, [*levels, ynew]), False

    def _final_controller(self, state, sound: bool) -> MemorylessController:
        _, allowed, levels = state
        return self._controller_of(allowed, levels, sound)
