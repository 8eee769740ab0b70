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
`run(resume=...)` continues from such a file to the same result (`redax.files.checkpoint`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING, Generic, NamedTuple, TypeVar

from redax.core.bdd import Node, balanced, is_memory_error
from redax.core.interface import Interface
from redax.core.order_probe import order_probe
from redax.core.progress import progress_bar
from redax.core.types import JSON
from redax.errors import PersistError, SignatureMismatchError, SynthesisError, UnknownVariableError
from redax.files.checkpoint import Checkpoint, CheckpointLike, as_checkpoint
from redax.files.json_fields import json_float, json_int, json_object
from redax.synthesis.controller import MemorylessController
from redax.synthesis.game_checkpoint import (
    GameCheckpoint,
    ResumeLike,
    load_game_checkpoint,
    save_game_checkpoint,
)
from redax.synthesis.predecessors import Predecessor

if TYPE_CHECKING:
    from tqdm import tqdm

S = TypeVar("S")
"""A game's own bookkeeping beside its iterate (e.g. the basins of a reach game)."""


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


class Iteration(NamedTuple):
    """One step of `_Game.iterates`: the new iterate `z = Z_{k+1}`, the pairs `pairs(Z_k)` it
    came from (on the states the game keeps them for, `_Game._kept`), its record, and whether
    it is the fixed point (the iteration then ends)."""

    z: Node
    pairs: Node
    record: IterationRecord
    fixed_point: bool


class _Sets:
    """What every game shares: the predecessor, its checked sets (sinks over the states), the
    game's precision (the finest of the predecessor's and the sets'), and its valid cells."""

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
        self._valid = Interface.from_checked(self.mgr, self.states, {}, self.mgr.true,
                                             prec).valid()

    def _check(self, role: str, s: Interface) -> Interface:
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

    def _deepest(self, nodes: tuple[Node, ...]) -> dict[str, int]:
        """The game's precision, raised to the deepest state bit any of `nodes` reads."""
        prec = dict(self.prec)
        for node in nodes:
            prec = self.mgr.precision(node, prec)
        return prec

    def _sink(self, z: Node) -> Interface:
        return Interface.from_checked(self.mgr, self.states, {}, z, self._deepest((z,)))

    def _record(self, step: int, z: Node, seconds: float, coarsened: bool = False
                ) -> IterationRecord:
        return IterationRecord(step, self.mgr.count(z & self._valid, self._nbits),
                               self.mgr.dag_size(z), seconds, coarsened)

    def _controller_of(self, allowed: Node, levels: list[Node], sound: bool
                       ) -> MemorylessController:
        prec = self._deepest((allowed, *levels))
        prec.update({u: self.cpre.prec[u] for u in self.cpre.control})
        return MemorylessController(self.mgr, self.states, self.cpre.control_spaces, prec,
                                    allowed, levels, self.kind, sound)


class _Game(_Sets, Generic[S]):
    """A one-level fixed point `Z_{k+1} = update(Z_k, cpre(Z_k))` from `Z_0 = init()`.

    A game defines the recurrence (`_init`, `_update`) and its controller's bookkeeping `S`:
    `_start` (before the first iteration), `_advance` (after each one), `_controller` (the
    controller of the iterates so far), and `_state_roots` / `_state_from` (S as named BDD
    roots in a checkpoint, and back). `iterates` is the algorithm alone; `run` drives it.
    """

    # ------------------------------------------------------------------ to specialise
    def _init(self) -> Node:
        """`Z_0`."""
        raise NotImplementedError

    def _update(self, z: Node, pre: Node) -> Node:
        """The next iterate from the current one `z` and the predecessor `pre` of `z`."""
        raise NotImplementedError

    def _kept(self, z: Node, pairs: Node) -> Node:
        """The part of `pairs(z)` that the update and the bookkeeping read: all of it."""
        return pairs

    def _start(self, z: Node) -> S:
        """The bookkeeping before the first iteration from `Z_0 = z`."""
        raise NotImplementedError

    def _advance(self, state: S, z: Node, znew: Node, pairs: Node) -> S:
        """The bookkeeping after the iteration `z -> znew` that used `pairs = pairs(z)`."""
        raise NotImplementedError

    def _controller(self, state: S, z: Node, sound: bool) -> MemorylessController:
        """The controller of the iterates so far (`z` the last one)."""
        raise NotImplementedError

    def _state_roots(self, state: S) -> dict[str, Node]:
        """The bookkeeping as named BDD roots, for a checkpoint."""
        raise NotImplementedError

    def _state_from(self, roots: dict[str, Node], steps: int) -> S:
        """Inverse of `_state_roots`, after `steps` iterations."""
        raise NotImplementedError

    # ------------------------------------------------------------------ the algorithm
    def iterates(self, z: Node | None = None, step: int = 0) -> Iterator[Iteration]:
        """The fixed-point iteration from iterate `z` (reached after `step` iterations; default
        `Z_0`), with no I/O: each `Iteration` holds `Z_{k+1}` and `pairs(Z_k)`. When an iterate
        repeats, the predecessor may go finer (`on_fixed_point`); otherwise it is the fixed
        point, the last one yielded."""
        mgr, cpre = self.mgr, self.cpre
        if z is None:
            z = self._init()
        ubits = cpre.control_bits
        probe = order_probe(mgr)
        while True:
            t0 = time.perf_counter()
            pairs = cpre.pairs_node(z)
            kept = self._kept(z, pairs)
            znew = self._update(z, mgr.exist(ubits, kept))
            fixed = znew == z and not cpre.on_fixed_point()
            step += 1
            if probe is not None and not probe.done:
                probe.measured(znew, pairs)
            del pairs
            yield Iteration(znew, kept, self._record(step, znew, time.perf_counter() - t0,
                                                      cpre.last_coarsened), fixed)
            if fixed:
                return
            z = znew

    # ------------------------------------------------------------------ the driver
    def run(self, steps: int | None = None, progress: bool = True,
            callback: Callable[[IterationRecord], None] | None = None,
            time_budget: float | None = None, checkpoint: CheckpointLike | None = None,
            resume: ResumeLike | None = None) -> GameResult:
        """Iterate until a fixed point, `steps` iterations, or an interruption.

        `callback(record)` sees each completed iteration (raising KeyboardInterrupt there stops
        the game with the partial result); `time_budget` (seconds) is checked between iterations.
        `checkpoint` (a path or `redax.files.checkpoint.Checkpoint(path, every, seconds)`) saves the
        iterate, the game state, the trace and the controller so far, also when the run ends
        (interrupted or not); `resume` (a path or a loaded `GameCheckpoint`) continues a saved
        run: it reaches the same iterates as an uninterrupted one (`steps` counts all).
        """
        if steps is not None and steps < 0:
            raise SynthesisError(f"steps must be >= 0, got {steps}")
        ck = as_checkpoint(checkpoint)
        z = self._init()
        state, fixed = self._start(z), False
        trace: list[IterationRecord] = []
        if resume is not None:
            z, state, trace, fixed = self._resume(resume)
        saves = _Saves(ck, len(trace))
        reached = False  # the last iteration was the fixed point, not yet reported
        with _Driver(self.kind, steps, progress, callback, time_budget) as drive:
            iteration = self.iterates(z, len(trace))
            while not fixed and (steps is None or len(trace) < steps):
                it = next(iteration)
                state = self._advance(state, z, it.z, it.pairs)
                z, reached = it.z, it.fixed_point
                trace.append(it.record)
                drive.report(it.record)
                fixed = reached
                if fixed:
                    break
                if ck is not None and saves.due(len(trace)):
                    with saves.timed(len(trace)):
                        self._save(ck, z, state, trace, fixed)
                if drive.out_of_time():
                    break
        sound = fixed or self.kind != "safety"
        controller = drive.controller(lambda: self._controller(state, z, sound))
        if ck is not None and saves.final(len(trace), drive.interrupted):
            self._save(ck, z, state, trace, fixed, controller or False,
                       stalled=reached and not fixed)
        return GameResult(self._sink(z), len(trace), fixed, controller, trace,
                          drive.interrupted, drive.reason, sound)

    # ------------------------------------------------------------------ checkpoints
    def _save(self, ck: Checkpoint, z: Node, state: S, trace: list[IterationRecord],
              fixed: bool, controller: MemorylessController | bool | None = None,
              stalled: bool = False) -> None:
        """Write the checkpoint `ck`; `controller=None` computes the controller so far (skipped
        when the memory cap is hit), `False` saves none; `stalled`: the run stopped after an
        iteration that repeated its iterate, before it was reported as the fixed point."""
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
                             fixed, controller if isinstance(controller, MemorylessController)
                             else None, stalled=stalled,
                             predecessor=self.cpre.progress_state(), config=ck.config)

    def _resume(self, resume: ResumeLike) -> tuple[Node, S, list[IterationRecord], bool]:
        ck = resume if isinstance(resume, GameCheckpoint) else \
            load_game_checkpoint(resume, self.mgr)
        if ck.kind != self.kind:
            raise SynthesisError(f"the checkpoint is of a {ck.kind} game, not of a {self.kind} "
                                 "game")
        extra = self.mgr.support(ck.z) - set(self.mgr.bits_of(self.states))
        if extra:
            raise SynthesisError(f"the checkpoint's winning set reads {sorted(extra)}, which "
                                 f"are not state bits of this game")
        trace = [_record(r) for r in ck.trace]
        self.cpre.restore_progress(json_object(ck.payload.get("predecessor", {}), "predecessor"))
        fixed = ck.fixed_point
        if ck.payload.get("stalled", False):  # stopped between a repeated iterate and its report
            fixed = fixed or not self.cpre.on_fixed_point()
        return ck.z, self._state_from(ck.roots, len(trace)), trace, fixed


def _record(r: Mapping[str, JSON]) -> IterationRecord:
    """An `IterationRecord` from its fields as a checkpoint's trace keeps them."""
    unknown = set(r) - {f.name for f in dataclasses.fields(IterationRecord)}
    if unknown:
        raise PersistError(f"a trace record has unknown fields {sorted(unknown)}")
    return IterationRecord(json_int(r["step"], "step"), json_int(r["states"], "states"),
                           json_int(r["nodes"], "nodes"), json_float(r["seconds"], "seconds"),
                           bool(r.get("coarsened", False)))


class _Saves:
    """When a run saves its checkpoint: `Checkpoint.due` after each iteration, bounded to a
    share of the run by the cost of the last save, and once more at the end when it is new."""

    def __init__(self, ck: Checkpoint | None, step: int) -> None:
        self.ck, self.at, self.time, self.cost = ck, step, time.monotonic(), 0.0

    def due(self, step: int) -> bool:
        return self.ck is not None and self.ck.due(step - self.at, self.time, self.cost)

    @contextlib.contextmanager
    def timed(self, step: int) -> Iterator[None]:
        """Around the save after iteration `step`: what it cost, for the next `due`."""
        t0 = time.monotonic()
        yield
        self.at, self.time = step, time.monotonic()
        self.cost = self.time - t0

    def final(self, step: int, interrupted: bool) -> bool:
        """Whether the end of the run saves: asked for, and unsaved iterations or no file."""
        ck = self.ck
        return ck is not None and (ck.final or interrupted) and (
            step > self.at or not os.path.exists(ck.path))


class _Driver:
    """The I/O around a game's iterations: progress bar, callback, time budget, and the
    interruptions (KeyboardInterrupt, CUDD's memory cap) that end a run with its last result.

    Used as `with _Driver(...) as drive:`; the block ends early on an interruption, which
    `drive.interrupted` and `drive.reason` then describe."""

    def __init__(self, kind: str, steps: int | None, progress: bool,
                 callback: Callable[[IterationRecord], None] | None,
                 time_budget: float | None) -> None:
        self.kind, self.steps, self.progress = kind, steps, progress
        self.callback, self.time_budget = callback, time_budget
        self.interrupted = False
        self.reason: str | None = None
        self.bar: tqdm | None = None
        self.last: int | None = None

    def __enter__(self) -> _Driver:
        self.t_start = time.perf_counter()
        if self.progress:
            self.bar = progress_bar(total=self.steps, desc=f"{self.kind} game", unit="step",
                                    leave=False)
        return self

    def left(self) -> float | None:
        """Seconds left of the time budget (None: no budget)."""
        if self.time_budget is None:
            return None
        return max(0.0, self.time_budget - (time.perf_counter() - self.t_start))

    def report(self, rec: IterationRecord) -> None:
        """Show and hand on a completed iteration."""
        if self.bar is not None:
            self.bar.update(1)
            # the change per step tells how far a long game is from its fixed point
            change = rec.states - self.last if self.last is not None else 0
            share = f" ({100 * change / self.last:+.2g}%)" if self.last else ""
            self.bar.set_postfix_str(f"states={rec.states:,}, change={change:+,}{share}, "
                                     f"nodes={rec.nodes:,}")
            self.last = rec.states
        if self.callback is not None:
            self.callback(rec)

    def out_of_time(self) -> bool:
        """Whether the time budget is exhausted (the run is then interrupted)."""
        if self.left() != 0.0:
            return False
        self.interrupt(f"time budget of {self.time_budget} s exhausted")
        return True

    def interrupt(self, reason: str) -> None:
        self.interrupted, self.reason = True, reason

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> bool:
        if self.bar is not None:
            self.bar.close()
        reason = None if exc is None else interruption(exc)
        if reason is not None:
            self.interrupt(reason)
        return reason is not None

    def controller(self, make: Callable[[], MemorylessController | None]
                   ) -> MemorylessController | None:
        """`make()`, or None (said in the reason) when it hits CUDD's memory cap."""
        try:
            return make()
        except Exception as exc:
            if not is_memory_error(exc):
                raise
            self.reason = "; ".join(filter(None, (self.reason, "no controller: BDD memory "
                                                             "cap hit")))
            return None


ReachState = tuple[list[Node], list[Node], Node | None]
"""A reach game's bookkeeping: the allowed pairs of each new layer `B_{k+1} \\ B_k` (disjoint
in the state; their union is the controller's), the basins B_0 ⊆ ... ⊆ B_k, the last pairs."""


class _ReachLike(_Game[ReachState]):
    """Reach and reach-avoid: basins grow; a state first won at step k+1 keeps pairs(Z_k)."""

    def __init__(self, cpre: Predecessor, **sets: Interface) -> None:
        super().__init__(cpre, **sets)
        if (self.sets["target"].pred & self._valid) == self.mgr.false:
            raise SynthesisError(f"the target set is empty: it holds no valid cell at the "
                                 f"game's precision {self.prec} (a target box narrower than "
                                 "one cell holds none: widen it or add bits)")

    def _start(self, z: Node) -> ReachState:
        return [], [], None

    def _kept(self, z: Node, pairs: Node) -> Node:
        """`pairs & (~z | T)`: a state won before keeps its earlier pairs, so only the states
        not yet won (whose pairs make the new layer) and the target (whose pairs the controller
        keeps as the last iteration's) are needed. The update is the same, `z` being in it."""
        return pairs & (~z | self.sets["target"].pred)

    def _advance(self, state: ReachState, z: Node, znew: Node, pairs: Node) -> ReachState:
        """Keep the new layer's pairs apart: or-ing each into one growing BDD costs that BDD's
        size on every step (a quarter of the lander's outer game); `_allowed` joins them once."""
        layers, basins, _ = state
        known = basins[-1] if basins else self.mgr.false
        fresh = znew & ~known
        return [*layers, pairs & fresh], [*basins, known | znew], pairs

    def _allowed(self, layers: list[Node]) -> Node:
        """The union of the layers' pairs, as a balanced tree of ors."""
        return balanced(layers, lambda a, b: a | b, self.mgr.false)

    def _state_roots(self, state: ReachState) -> dict[str, Node]:
        layers, basins, last = state
        roots = {"allowed": self._allowed(layers),
                 **{f"basin_{k}": b for k, b in enumerate(basins)}}
        return roots if last is None else {**roots, "last": last}

    def _state_from(self, roots: dict[str, Node], steps: int) -> ReachState:
        try:
            basins = [roots[f"basin_{k}"] for k in range(steps)]
            return [roots["allowed"]], basins, roots.get("last")
        except KeyError as exc:
            raise SynthesisError(f"the checkpoint lacks the game state {exc}") from exc

    def _controller(self, state: ReachState, z: Node, sound: bool) -> MemorylessController:
        layers, basins, last = state
        allowed = self._allowed(layers)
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


class SafetyGame(_Game[Node | None]):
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

    def _advance(self, state: Node | None, z: Node, znew: Node, pairs: Node) -> Node:
        return pairs

    def _state_roots(self, state: Node | None) -> dict[str, Node]:
        return {} if state is None else {"pairs": state}

    def _state_from(self, roots: dict[str, Node], steps: int) -> Node | None:
        return roots.get("pairs")

    def _controller(self, state: Node | None, z: Node, sound: bool) -> MemorylessController:
        allowed = self.mgr.false if state is None else state & z
        return self._controller_of(allowed, [z], sound)


def interruption(exc: BaseException) -> str | None:
    """Why `exc` interrupts a game (KeyboardInterrupt, CUDD's memory cap); None when it is
    not an interruption (the caller raises it again)."""
    if isinstance(exc, KeyboardInterrupt):
        return "KeyboardInterrupt"
    return f"BDD memory cap hit: {exc}" if is_memory_error(exc) else None
