"""Reach, safety and reach-avoid games over a controlled predecessor (paper, section 2).

    Reach:       Z_0 = false,  Z_{k+1} = Z_k | cpre(Z_k) | T
    Safety:      Z_0 = S,      Z_{k+1} = Z_k & cpre(Z_k) & S
    Reach-avoid: Z_0 = false,  Z_{k+1} = Z_k | (cpre(Z_k) & S) | T

With an exact predecessor (monotone in Z) keeping `Z_k` changes nothing: the plain iterates grow
(shrink, for safety) anyway. With one that under-approximates (`CoarseningPre` coarsens `Z_k`
first) the plain recurrence is not monotone and can cycle; keeping `Z_k` makes every game
monotone, so it stops at a fixed point of a finite lattice, and each iterate stays sound:
`cpre(coarsen(Z)) ⊆ cpre(Z)`. The winning set returned is exactly the set the controller wins.

`run` iterates to the fixed point or a step cap. Every reach (and reach-avoid) iterate is sound,
so an interrupted run (KeyboardInterrupt, e.g. from the callback; a time budget; CUDD's memory cap)
returns the last completed iterate and its controller. A safety iterate is an over-approximation
of the winning set until the fixed point: an interrupted safety result says `sound=False`.
`run(checkpoint=...)` saves the iterate, the game state and the trace as it goes, and
`run(resume=...)` continues from such a file to the same result (`redax.checkpoint`).
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from redax.bdd import Node, is_memory_error
from redax.controller import MemorylessController
from redax.errors import SignatureMismatchError, SynthesisError, UnknownVariableError
from redax.interface import Interface
from redax.predecessors import Predecessor


@dataclass(frozen=True)
class IterationRecord:
    """One completed iteration: its index (1-based), the iterate's size in states (counted in
    its own grid), its BDD nodes, the seconds it took, and whether the predecessor coarsened."""

    step: int
    states: int
    nodes: int
    seconds: float
    coarsened: bool = False


@dataclass
class GameResult:
    """What `run` returns. `winning` is the last completed iterate (a sink over the states)."""

    winning: Interface
    steps: int
    fixed_point: bool
    controller: MemorylessController | None
    trace: list[IterationRecord] = field(default_factory=list)
    interrupted: bool = False
    reason: str | None = None
    sound: bool = True


class _Game:
    kind = ""

    def __init__(self, cpre: Predecessor, **sets: Interface) -> None:
        self.cpre = cpre
        self.mgr = cpre.mgr
        self.sets = {k: self._check(k, s) for k, s in sets.items()}
        prec = {x: cpre.prec[x] for x in cpre.state_names}
        for s in sets.values():
            for x, n in s.prec.items():
                prec[x] = max(prec[x], n)
        self.prec = prec
        self.states = dict(cpre.state_spaces)
        self._nbits = sum(prec.values())
        self._valid = Interface._make(self.mgr, self.states, {}, self.mgr.true, prec).valid()

    def _check(self, role: str, s: Interface) -> Node:
        if s.mgr is not self.mgr:
            raise SignatureMismatchError(f"the {role} set lives in another manager")
        if not s.is_sink:
            raise SynthesisError(f"the {role} set {s} must be a sink over the states")
        extra = sorted(set(s.inputs) - set(self.cpre.state_names))
        if extra:
            raise UnknownVariableError(f"the {role} set reads {extra}, which are not states "
                                       f"{self.cpre.state_names}")
        for x, sp in s.inputs.items():
            if sp != self.cpre.state_spaces[x]:
                raise SignatureMismatchError(f"state {x!r} of the {role} set lives on {sp!r}, "
                                             f"not on {self.cpre.state_spaces[x]!r}")
        return s

    # ------------------------------------------------------------------ to specialise
    def _init(self) -> Node:
        raise NotImplementedError

    def _update(self, z: Node, pre: Node) -> Node:
        """The next iterate from the current one `z` and the predecessor `pre` of `z`."""
        raise NotImplementedError

    # ------------------------------------------------------------------ the loop
    def _sink(self, z: Node) -> Interface:
        return Interface._make(self.mgr, self.states, {}, z, self.mgr.precision(z, self.prec))

    def run(self, steps: int | None = None, progress: bool = True,
            callback: Callable[[IterationRecord], None] | None = None,
            time_budget: float | None = None, checkpoint: Any = None,
            resume: Any = None) -> GameResult:
        """Iterate until a fixed point, `steps` iterations, or an interruption.

        `callback(record)` sees each completed iteration (raising KeyboardInterrupt there stops
        the game with the partial result); `time_budget` (seconds) is checked between iterations.
        `checkpoint` (a path or `redax.checkpoint.Checkpoint(path, every, seconds)`) saves the
        iterate, the game state, the trace and the controller so far, also when the run ends
        (interrupted or not); `resume` (a path or a loaded `GameCheckpoint`) continues a saved
        run: it reaches the same iterates as an uninterrupted one (`steps` counts all).
        """
        from redax.checkpoint import as_checkpoint

        if steps is not None and steps < 0:
            raise SynthesisError(f"steps must be >= 0, got {steps}")
        mgr, cpre = self.mgr, self.cpre
        ubits = cpre.control_bits
        ck = as_checkpoint(checkpoint)
        z = self._init()
        state = self._start(z)
        trace: list[IterationRecord] = []
        fixed, interrupted, reason, stalled = False, False, None, False
        if resume is not None:
            z, state, trace, fixed, stalled = self._resume(resume)
            # interrupted between an iteration that stalled and the fixed-point check
            if stalled:
                stalled, fixed = False, fixed or not cpre.on_fixed_point()
        saved_at, saved_time, save_cost = len(trace), time.monotonic(), 0.0
        t_start = time.perf_counter()
        bar = _bar(progress, steps, self.kind)
        try:
            while not fixed and (steps is None or len(trace) < steps):
                t0 = time.perf_counter()
                pairs = cpre.pairs_node(z)
                znew = self._update(z, mgr.exist(ubits, pairs))
                new_state = self._advance(state, z, znew, pairs)
                rec = IterationRecord(len(trace) + 1, mgr.count(znew & self._valid, self._nbits),
                                      mgr.dag_size(znew), time.perf_counter() - t0,
                                      bool(getattr(cpre, "last_coarsened", False)))
                stalled = znew == z
                z, state = znew, new_state
                trace.append(rec)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(states=rec.states, nodes=rec.nodes)
                if callback is not None:
                    callback(rec)
                if stalled:  # handled now: finer levels, or the fixed point
                    stalled = False
                    if not cpre.on_fixed_point():
                        fixed = True
                        break
                if ck is not None and ck.due(len(trace) - saved_at, saved_time, save_cost):
                    t_save = time.monotonic()
                    self._save(ck, z, state, trace, fixed, stalled)
                    saved_at, saved_time = len(trace), time.monotonic()
                    save_cost = saved_time - t_save
                if time_budget is not None and time.perf_counter() - t_start > time_budget:
                    interrupted, reason = True, f"time budget of {time_budget} s exhausted"
                    break
        except (KeyboardInterrupt, Exception) as exc:
            reason = interruption(exc)
            if reason is None:
                raise
            interrupted = True
        finally:
            if bar is not None:
                bar.close()
        sound = fixed or self.kind != "safety"
        try:
            controller = self._controller(state, z, sound)
        except Exception as exc:
            if not is_memory_error(exc):
                raise
            controller = None
            reason = (reason or "") + "; no controller: BDD memory cap hit"
        if ck is not None and (ck.final or interrupted) and (
                len(trace) > saved_at or not os.path.exists(ck.path)):
            self._save(ck, z, state, trace, fixed, stalled, controller or False)
        return GameResult(self._sink(z), len(trace), fixed, controller, trace, interrupted,
                          reason, sound)

    # ------------------------------------------------------------------ checkpoints
    def _save(self, ck: Any, z: Node, state: Any, trace: list[IterationRecord], fixed: bool,
              stalled: bool, controller: Any = None) -> None:
        """Write the checkpoint `ck`; `controller=None` computes the controller so far (skipped
        when the memory cap is hit), `False` saves none."""
        from redax.checkpoint import save_game_checkpoint

        if controller is None:
            try:
                controller = self._controller(state, z, fixed or self.kind != "safety")
            except Exception as exc:
                if not is_memory_error(exc):
                    raise
                controller = False
        variables = {**self.states, **self.cpre.control_spaces}
        save_game_checkpoint(ck.path, self.mgr, self.kind, variables, z,
                             self._state_roots(state), [dataclasses.asdict(r) for r in trace],
                             fixed, controller or None, stalled=stalled,
                             predecessor=self.cpre.progress_state(), config=ck.config)

    def _resume(self, resume: Any) -> tuple[Node, Any, list[IterationRecord], bool, bool]:
        from redax.checkpoint import GameCheckpoint, load_game_checkpoint

        ck = resume if isinstance(resume, GameCheckpoint) else \
            load_game_checkpoint(resume, self.mgr)
        if ck.kind != self.kind:
            raise SynthesisError(f"the checkpoint is of a {ck.kind} game, not of a {self.kind} "
                                 "game")
        extra = self.mgr.support(ck.z) - set(self.mgr.bits_of(self.states))
        if extra:
            raise SynthesisError(f"the checkpoint's winning set reads {sorted(extra)}, which "
                                 f"are not state bits of this game")
        trace = [IterationRecord(**r) for r in ck.trace]
        self.cpre.restore_progress(ck.payload.get("predecessor", {}))
        return (ck.z, self._state_from(ck.roots, len(trace)), trace, ck.fixed_point,
                bool(ck.payload.get("stalled", False)))

    def _controller_of(self, allowed: Node, levels: list[Node], sound: bool
                       ) -> MemorylessController:
        prec = dict(self.prec)
        for node in (allowed, *levels):
            prec = self.mgr.precision(node, prec)
        prec.update({u: self.cpre.prec[u] for u in self.cpre.control})
        return MemorylessController(self.mgr, self.states, self.cpre.control_spaces, prec,
                                    allowed, levels, self.kind, sound)


class _ReachLike(_Game):
    """Reach and reach-avoid: basins grow; a state first won at step k+1 keeps pairs(Z_k)."""

    def __init__(self, cpre: Predecessor, **sets: Interface) -> None:
        super().__init__(cpre, **sets)
        if (self.sets["target"].pred & self._valid) == self.mgr.false:
            raise SynthesisError(f"the target set is empty: it holds no valid cell at the "
                                 f"game's precision {self.prec} (a target box narrower than "
                                 "one cell holds none: widen it or add bits)")

    def _start(self, z: Node) -> tuple[Node, list[Node], Node | None]:
        return self.mgr.false, [], None  # allowed pairs, cumulative basins, last pairs

    def _advance(self, state, z: Node, znew: Node, pairs: Node):
        allowed, basins, _ = state
        known = basins[-1] if basins else self.mgr.false
        fresh = znew & ~known
        return allowed | (pairs & fresh), [*basins, known | znew], pairs

    def _state_roots(self, state) -> dict[str, Node]:
        allowed, basins, last = state
        roots = {"allowed": allowed, **{f"basin_{k}": b for k, b in enumerate(basins)}}
        return roots if last is None else {**roots, "last": last}

    def _state_from(self, roots: dict[str, Node], steps: int):
        try:
            basins = [roots[f"basin_{k}"] for k in range(steps)]
            return roots["allowed"], basins, roots.get("last")
        except KeyError as exc:
            raise SynthesisError(f"the checkpoint lacks the game state {exc}") from exc

    def _controller(self, state, z: Node, sound: bool) -> MemorylessController:
        allowed, basins, last = state
        target = self.sets["target"].pred
        if basins:
            stay = last if last is not None else self.mgr.false
            nb = self.cpre.nonblocking_node()
            ubits = self.cpre.control_bits
            fallback = nb & ~self.mgr.exist(ubits, stay)
            allowed = allowed | (basins[0] & target & (stay | fallback))
        return self._controller_of(allowed, basins, sound)


class ReachGame(_ReachLike):
    """Reach `target`: `Z_0 = false`, `Z_{k+1} = Z_k | cpre(Z_k) | T`."""

    kind = "reach"

    def __init__(self, cpre: Predecessor, target: Interface) -> None:
        super().__init__(cpre, target=target)

    def _init(self) -> Node:
        return self.mgr.false

    def _update(self, z: Node, pre: Node) -> Node:
        return z | pre | self.sets["target"].pred


class ReachAvoidGame(_ReachLike):
    """Reach `target` while staying in `safe`: `Z_{k+1} = Z_k | (cpre(Z_k) & S) | T` (T ⊆ S)."""

    kind = "reach-avoid"

    def __init__(self, cpre: Predecessor, target: Interface, safe: Interface) -> None:
        super().__init__(cpre, target=target, safe=safe)
        if (target.pred & ~safe.pred) != self.mgr.false:
            raise SynthesisError("the target of a reach-avoid game must lie inside the safe set")

    def _init(self) -> Node:
        return self.mgr.false

    def _update(self, z: Node, pre: Node) -> Node:
        return z | (pre & self.sets["safe"].pred) | self.sets["target"].pred


class SafetyGame(_Game):
    """Stay in `safe`: `Z_0 = S`, `Z_{k+1} = Z_k & cpre(Z_k) & S`; inputs keep the state in Z."""

    kind = "safety"

    def __init__(self, cpre: Predecessor, safe: Interface) -> None:
        super().__init__(cpre, safe=safe)

    def _init(self) -> Node:
        return self.sets["safe"].pred

    def _update(self, z: Node, pre: Node) -> Node:
        return z & pre & self.sets["safe"].pred

    def _start(self, z: Node) -> Node | None:
        return None  # the pairs of the last iteration

    def _advance(self, state, z: Node, znew: Node, pairs: Node) -> Node:
        return pairs

    def _state_roots(self, state) -> dict[str, Node]:
        return {} if state is None else {"pairs": state}

    def _state_from(self, roots: dict[str, Node], steps: int) -> Node | None:
        return roots.get("pairs")

    def _controller(self, state, z: Node, sound: bool) -> MemorylessController:
        allowed = self.mgr.false if state is None else state & z
        return self._controller_of(allowed, [z], sound)


def interruption(exc: BaseException) -> str | None:
    """Why `exc` interrupts a game (KeyboardInterrupt, CUDD's memory cap); None when it is
    not an interruption (the caller raises it again)."""
    if isinstance(exc, KeyboardInterrupt):
        return "KeyboardInterrupt"
    return f"BDD memory cap hit: {exc}" if is_memory_error(exc) else None


def _bar(progress: bool, steps: int | None, kind: str):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=steps, desc=f"{kind} game", unit="step", leave=False)
