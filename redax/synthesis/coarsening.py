"""Coarsening predecessors and the two heuristics of section 5.2.

`CoarseningPre(pre, heuristic)` applies `pre` to a coarsened sink: before each step, when
`condition(Z)` holds (default: Z has more than `max_nodes` BDD nodes), the heuristic returns a
`Coarsening`: a sink `Zc ⊆ Z` (input coarsening of a sink keeps `A lsb. Z`, an
under-approximation) and optionally coarser dynamics (an abstraction of F, whose predecessor is a
subset of the exact one). Both only shrink the predecessor, so every winning set stays sound.

A heuristic is any callable `heuristic(z: Interface, ctx: CoarsenContext) -> Coarsening`; it may
also define `on_stall() -> bool` (switch to finer levels when a game stalls; True if it did) and,
if it has such progress, `progress_state() -> dict` / `restore_progress(dict)` so that game
checkpoints keep it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

from redax.core.bdd import Node
from redax.core.interface import Interface
from redax.core.ops import coarsen
from redax.core.types import JSON, JSONObject
from redax.errors import PrecisionError, SynthesisError
from redax.synthesis.predecessors import Predecessor


@dataclass(frozen=True)
class CoarsenContext:
    """What a heuristic sees: the exact predecessor and the node budget (None: no budget)."""

    pre: Predecessor
    max_nodes: int | None


@dataclass(frozen=True)
class Coarsening:
    """A heuristic's answer: the coarsened sink and the dynamics to use (None: the exact ones)."""

    z: Interface
    pre: Predecessor | None = None


class Heuristic(Protocol):
    def __call__(self, z: Interface, ctx: CoarsenContext) -> Coarsening: ...


class CoarseningPre(Predecessor):
    """`pre` applied to `heuristic(Z).z` (with `heuristic(Z).pre`) whenever `condition(Z)`.

    `condition` defaults to `Z.nodes > max_nodes` when `max_nodes` is given, else to always.
    `last_coarsened` tells whether the last step coarsened (games put it in their trace).
    """

    def __init__(self, pre: Predecessor, heuristic: Heuristic, max_nodes: int | None = None,
                 condition: Callable[[Interface], bool] | None = None) -> None:
        if max_nodes is not None and max_nodes < 1:
            raise SynthesisError(f"max_nodes must be positive, got {max_nodes}")
        self.inner = pre
        self.heuristic = heuristic
        self.max_nodes = max_nodes
        if condition is None:
            condition = (lambda z: True) if max_nodes is None else (
                lambda z: z.nodes > max_nodes)
        self.condition = condition
        self.mgr, self.states, self.control = pre.mgr, pre.states, pre.control
        self.state_spaces, self.control_spaces, self.prec = (
            pre.state_spaces, pre.control_spaces, pre.prec)
        self.last_coarsened = False

    def _sink(self, z: Node) -> Interface:
        prec = self.mgr.precision(z, self.prec)
        return Interface.from_checked(self.mgr, self.state_spaces, {}, z,
                               {x: prec[x] for x in self.state_spaces})

    def pairs_node(self, z: Node) -> Node:
        sink = self._sink(z)
        self.last_coarsened = bool(self.condition(sink))
        if not self.last_coarsened:
            return self.inner.pairs_node(z)
        step = self.heuristic(sink, CoarsenContext(self.inner, self.max_nodes))
        return (step.pre or self.inner).pairs_node(step.z.pred)

    def nonblocking_node(self) -> Node:
        return self.inner.nonblocking_node()

    def on_fixed_point(self) -> bool:
        stall = getattr(self.heuristic, "on_stall", None)
        return bool(stall()) if stall is not None else False

    def progress_state(self) -> JSONObject:
        get = getattr(self.heuristic, "progress_state", None)
        return dict(get()) if get is not None else {}

    def restore_progress(self, state: Mapping[str, JSON]) -> None:
        put = getattr(self.heuristic, "restore_progress", None)
        if put is not None:
            put(state)
        elif state:
            super().restore_progress(state)

    def coarsened(self, bits: Mapping[str, int]) -> CoarseningPre:
        return CoarseningPre(self.inner.coarsened(bits), self.heuristic, self.max_nodes,
                             self.condition)


def _shrink(z: Interface, bits: Mapping[str, int]) -> Interface:
    """Input coarsening of a sink, `A lsb. Z`, to at most `bits` per variable (never refines)."""
    req = {x: k for x, k in bits.items() if x in z.prec and k < z.prec[x]}
    return coarsen(z, req) if req else z


class GreedyQuantization:
    """Coarsen, one bit at a time, the state whose coarsening loses the fewest states of Z,
    until Z has at most `max_nodes` nodes (default: the predecessor's budget). Variables of
    fixed spaces and variables at `min_bits` are left alone."""

    def __init__(self, max_nodes: int | None = None, min_bits: int = 1) -> None:
        self.max_nodes = max_nodes
        self.min_bits = min_bits

    def __call__(self, z: Interface, ctx: CoarsenContext) -> Coarsening:
        budget = self.max_nodes if self.max_nodes is not None else ctx.max_nodes
        if budget is None:
            raise SynthesisError("greedy quantization needs a node budget (max_nodes)")
        mgr = z.mgr
        names = list(z.inputs)
        nvars = len(z.bits_of(names))
        valid = z.valid(names)
        size = mgr.count(z.pred & valid, nvars)
        while z.nodes > budget:
            best: tuple[int, Interface] | None = None
            for x in names:
                if not z.inputs[x].dynamic or z.prec[x] <= self.min_bits:
                    continue
                cand = coarsen(z, {x: z.prec[x] - 1})
                lost = size - mgr.count(cand.pred & valid, nvars)
                if best is None or lost < best[0]:
                    best = (lost, cand)
            if best is None:
                break
            size -= best[0]
            z = best[1]
        return Coarsening(z)


def greedy_quantization(max_nodes: int | None = None, min_bits: int = 1) -> GreedyQuantization:
    """The greedy quantization heuristic (see `GreedyQuantization`)."""
    return GreedyQuantization(max_nodes, min_bits)


class DownsampleWithProgress:
    """Coarse first, finer when the coarse iteration stalls (section 5.2, after Hsu et al.).

    `levels` lists state precisions from coarse to fine (`{x: bits}`; the exact dynamics come
    after the last level). At a level, Z is coarsened to its bits (`A lsb. Z`) and, with
    `coarsen_dynamics`, the dynamics are too. A game that reaches a fixed point calls `on_stall`,
    which moves one level finer; at the exact level it returns False and the game stops.
    """

    def __init__(self, levels: Sequence[Mapping[str, int]], coarsen_dynamics: bool = True
                 ) -> None:
        self.levels = [dict(b) for b in levels]
        for b in self.levels:
            if any(k < 0 for k in b.values()):
                raise PrecisionError(f"negative precision in level {b}")
        self.coarsen_dynamics = coarsen_dynamics
        self.level = 0
        self._cache: dict[int, Predecessor] = {}

    @property
    def exact(self) -> bool:
        return self.level >= len(self.levels)

    def __call__(self, z: Interface, ctx: CoarsenContext) -> Coarsening:
        if self.exact:
            return Coarsening(z)
        bits = self.levels[self.level]
        pre = None
        if self.coarsen_dynamics:
            pre = self._cache.get(self.level)
            if pre is None:
                pre = self._cache[self.level] = ctx.pre.coarsened(bits)
        return Coarsening(_shrink(z, bits), pre)

    def on_stall(self) -> bool:
        if self.exact:
            return False
        self.level += 1
        return True

    def progress_state(self) -> JSONObject:
        return {"level": self.level, "levels": len(self.levels)}

    def restore_progress(self, state: Mapping[str, JSON]) -> None:
        """Continue at the saved level (refused when the saved run had other levels)."""
        if not state:
            return
        level, count = state.get("level"), state.get("levels")
        if count != len(self.levels) or not isinstance(level, int) or not 0 <= level <= count:
            raise SynthesisError(f"the checkpoint's downsampling progress {dict(state)} does not "
                                 f"fit these {len(self.levels)} levels")
        self.level = level


def downsample_with_progress(levels: Sequence[Mapping[str, int]],
                             coarsen_dynamics: bool = True) -> DownsampleWithProgress:
    """The downsampling-with-progress heuristic (see `DownsampleWithProgress`)."""
    return DownsampleWithProgress(levels, coarsen_dynamics)
